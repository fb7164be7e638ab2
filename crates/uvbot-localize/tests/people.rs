//! People found in the scans: no person where there is none (many seeded
//! poses, the estimate a few centimetres and tenths of a degree off), and a person standing in
//! view found within two scans, where they stand.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_core::Pose2;
use uvbot_localize::{DetectorSettings, PersonDetector};
use uvbot_sense::{normal, LidarSpec};
use uvbot_sim::{legs, lidar_map, Lidar, Section};

fn free_pose(
    map: &uvbot_map::GridMap,
    rng: &mut rand_chacha::ChaCha8Rng,
    clearance: f64,
) -> [f64; 3] {
    let field = uvbot_map::DistanceField::new(map);
    loop {
        let i = rng.random_range(0..map.width);
        let j = rng.random_range(0..map.height);
        if field.at(i, j) >= clearance {
            let c = map.center(i, j);
            return [c[0], c[1], rng.random_range(-3.1..3.1)];
        }
    }
}

#[test]
fn no_person_is_seen_where_there_is_none() {
    for name in ["clinic-room", "patient-ward"] {
        let scene = uvbot_scene::builtin(name).unwrap().unwrap();
        let spec = LidarSpec::default();
        let map = lidar_map(&Section::of(&scene, spec.mount_height_m), 0.05);
        let plan =
            uvbot_map::GridMap::from_scene(&scene, &uvbot_map::RasterSettings::for_scene(&scene))
                .unwrap();
        let mut lidar = Lidar::new(&scene, spec, 3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let mut false_alarms = 0;
        for _ in 0..300 {
            let truth = free_pose(&plan, &mut rng, 0.45);
            // the robot believes itself off by σ 3 cm and 0.6° (AMCL's error on
            // the missions: p95 6 cm and 0.6°)
            let est_chassis = [
                truth[0] + 0.03 * normal(&mut rng),
                truth[1] + 0.03 * normal(&mut rng),
                truth[2] + 0.6f64.to_radians() * normal(&mut rng),
            ];
            let sensor = lidar.sensor_pose(Pose2::from_array(est_chassis));
            let mut det = PersonDetector::new(&map, DetectorSettings::default());
            for _ in 0..5 {
                let scan = lidar.scan(Pose2::from_array(truth));
                false_alarms += usize::from(det.update(sensor, &scan));
            }
        }
        assert_eq!(
            false_alarms, 0,
            "{name}: {false_alarms} scans saw a person in an empty room"
        );
    }
}

#[test]
fn a_person_in_view_is_found_within_two_scans_where_they_stand() {
    let scene = uvbot_scene::builtin("patient-ward").unwrap().unwrap();
    let spec = LidarSpec::default();
    let map = lidar_map(&Section::of(&scene, spec.mount_height_m), 0.05);
    let plan =
        uvbot_map::GridMap::from_scene(&scene, &uvbot_map::RasterSettings::for_scene(&scene))
            .unwrap();
    let mut lidar = Lidar::new(&scene, spec, 4);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let (mut cases, mut found) = (0, 0);
    while cases < 300 {
        let robot = free_pose(&plan, &mut rng, 0.45);
        let person = free_pose(&plan, &mut rng, 0.25);
        let body = legs([person[0], person[1]], person[2]);
        // only people the scanner truly sees (≥ 3 beams on their legs, within 5 m)
        let bare = lidar.static_ranges(Pose2::from_array(robot));
        let seen = lidar.with_people(Pose2::from_array(robot), &bare, &body);
        let on_legs = bare.iter().zip(&seen).filter(|(a, b)| *b < *a).count();
        let d = (person[0] - robot[0]).hypot(person[1] - robot[1]);
        if on_legs < 3 || d > 5.0 {
            continue;
        }
        cases += 1;
        let sensor = lidar.sensor_pose(Pose2::from_array(robot));
        let mut det = PersonDetector::new(&map, DetectorSettings::default());
        let mut seen_now = false;
        for _ in 0..2 {
            let scan = lidar.noisy(&seen);
            seen_now = det.update(sensor, &scan);
        }
        if seen_now {
            let t = det.tracks.iter().find(|t| t.hits >= 2).unwrap();
            let e = (t.position_m[0] - person[0]).hypot(t.position_m[1] - person[1]);
            assert!(e < 0.25, "track {e:.2} m from the person");
            found += 1;
        }
    }
    assert!(found >= 285, "{found} of {cases} people in view found");
}
