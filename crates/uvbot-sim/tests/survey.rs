//! Perception in the loop on the built-in clinic: a simulated survey (the D435 model, the
//! simulated detector) perceives the room, and what it perceives is the truth within the
//! camera's noise.
#![allow(clippy::unwrap_used)]

use uvbot_perception::perceive::PerceiveSettings;
use uvbot_sim::survey::{check, survey, survey_poses, SurveySettings};

#[test]
fn the_clinic_surveyed_is_the_clinic() {
    let truth = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    // every 4th pixel of the 848 × 480, from a 0.6-m lattice of places at 8 headings
    let s = SurveySettings {
        stride_px: 4,
        spacing_m: 0.6,
        ..SurveySettings::default()
    };
    let poses = survey_poses(&truth, &s);
    assert_eq!(poses.len(), 40);
    let sv = survey(&truth, &s, &PerceiveSettings::default(), &|_, _| {}).unwrap();
    let p = &sv.perception;
    let points = uvbot_surface::sample_scene(&truth);
    let c = check(&truth, &points, p, poses.len());
    assert!(c.missed.is_empty() && c.invented.is_empty(), "{c:#?}");
    // σ = 5 mm at 1 m, growing with the square of range; 2-cm voxels, 1-cm cloud cells
    assert!(
        c.cloud_error_median_m < 0.01 && c.cloud_error_p95_m < 0.03,
        "{c:#?}"
    );
    assert!(c.hotspot_area_reconstructed > 0.6, "{c:#?}");
    assert!(
        p.floor_z_m.unwrap().abs() < 0.02,
        "floor at {:?}",
        p.floor_z_m
    );
    // the floor map is the truth's: free where it is free, occupied where it is
    // occupied (the perceived map's 5-cm cells read at the truth's cell centres)
    let t = uvbot_map::GridMap::from_scene(&truth, &uvbot_map::RasterSettings::for_scene(&truth))
        .unwrap();
    let (mut free, mut false_occupied, mut occupied, mut found) = (0, 0, 0, 0);
    for j in 0..t.height {
        for i in 0..t.width {
            let c = t.center(i, j);
            let Some((pi, pj)) = p.map.cell_of(c[0], c[1]) else {
                continue;
            };
            let seen = p.map.get(pi, pj) == uvbot_map::Occupancy::Occupied;
            match t.get(i, j) {
                uvbot_map::Occupancy::Free => {
                    free += 1;
                    false_occupied += usize::from(seen);
                }
                uvbot_map::Occupancy::Occupied => {
                    occupied += 1;
                    found += usize::from(seen);
                }
                uvbot_map::Occupancy::Unknown => {}
            }
        }
    }
    let (fo, fd) = (
        false_occupied as f64 / free as f64,
        found as f64 / occupied as f64,
    );
    println!("floor map: {fo:.3} of the free cells read occupied, {fd:.3} of the occupied found");
    assert!(fo < 0.2 && fd > 0.85, "{fo} {fd}");
    // both ways of placing a detection land on the object: by depth nearly always, by the
    // LiDAR only what reaches its scan plane at 0.25 m
    let pl = &sv.placement;
    println!("{pl:#?}");
    assert!(pl.by_depth as f64 >= 0.95 * pl.detections as f64, "{pl:#?}");
    assert!(pl.by_lidar > 0 && pl.by_lidar < pl.by_depth, "{pl:#?}");
    assert!(
        pl.depth_error_median_m < 0.02 && pl.lidar_error_median_m < 0.05,
        "{pl:#?}"
    );
    // every hotspot object of the truth is a hotspot instance, of its own class
    for o in truth.objects.iter().filter(|o| o.hotspot) {
        assert!(
            p.instances.iter().any(|i| i.hotspot && i.class == o.class),
            "no {} instance",
            o.class
        );
    }
}
