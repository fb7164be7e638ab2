#![allow(clippy::unwrap_used)]
//! Only real, exposed surface is a target: the faces of an internal layer
//! are dropped, a face wound inward gets its normal turned toward free
//! space, and the outside of every solid is kept.

use rand::SeedableRng;
use uvbot_core::{Point3, Vector3};
use uvbot_scene::synth::{box_grid, obj_text};

fn write_mesh(dir: &std::path::Path, name: &str, tris: &[[Point3; 3]]) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    std::fs::write(dir.join(name), obj_text(tris, 0.0, &mut rng)).unwrap();
}

#[test]
fn internal_layers_are_dropped_and_inward_faces_turned() {
    let dir = std::env::temp_dir().join(format!("uvbot-exposed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // a mattress: a box with a second, smaller box inside it (its layers)
    let mut mattress = box_grid([2.0, 0.9, 0.3], 0.1);
    let inner: Vec<[Point3; 3]> = box_grid([1.9, 0.8, 0.2], 0.1)
        .into_iter()
        .map(|t| t.map(|v| v + Vector3::new(0.0, 0.0, 0.05)))
        .collect();
    let inner_area: f64 = inner.iter().map(uvbot_scene::triangle_area).sum();
    mattress.extend(inner);
    write_mesh(&dir, "mattress.obj", &mattress);
    // a cabinet scanned twice: a solid core and, 5 mm over it, a sheet open
    // at the bottom (no inside to orient it by) wound inward throughout:
    // the core is enclosed, the sheet's normals must be turned outward
    let cabinet: Vec<[Point3; 3]> = box_grid([0.6, 0.5, 1.0], 0.1)
        .into_iter()
        .filter(|t| !t.iter().all(|v| v.z == 0.0))
        .map(|t| [t[0], t[2], t[1]])
        .collect();
    write_mesh(&dir, "cabinet.obj", &cabinet);
    write_mesh(&dir, "core.obj", &box_grid([0.59, 0.49, 0.995], 0.1));
    let scene = "name = \"exposed\"\n[room]\nfloor_polygon_m = [[0, 0], [5, 0], [5, 4], [0, 4]]\nheight_m = 2.6\n\
        [sampling]\npoints_per_m2 = 400\nseed = 3\n\
        [[objects]]\nid = \"mattress\"\nclass = \"bed\"\nposition_m = [2, 2, 0.5]\n\
        geometry = { type = \"mesh\", file = \"mattress.obj\" }\n\
        [[objects]]\nid = \"cabinet\"\nclass = \"storage_cabinet\"\nposition_m = [4, 1, 0]\n\
        geometry = { type = \"mesh\", file = \"cabinet.obj\" }\n\
        [[objects]]\nid = \"core\"\nclass = \"storage_cabinet\"\nposition_m = [4, 1, 0]\n\
        geometry = { type = \"mesh\", file = \"core.obj\" }\n";
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let s = uvbot_scene::load_scene(&dir.join("scene.toml")).unwrap();
    let pts = uvbot_surface::sample_scene(&s);
    // the inner box: every point dropped as enclosed, within sampling noise
    let dropped = pts.dropped_enclosed_m2[0];
    assert!(
        (dropped - inner_area).abs() < 0.08 * inner_area,
        "{dropped} of {inner_area} m²"
    );
    for p in pts.points.iter().filter(|p| p.object == 0) {
        let l = p.position_m - Vector3::new(2.0, 2.0, 0.5);
        let on_outer = (l.x.abs() - 1.0).abs() < 1e-6
            || (l.y.abs() - 0.45).abs() < 1e-6
            || (l.z - 0.3).abs() < 1e-6
            || l.z.abs() < 1e-6;
        assert!(on_outer, "an inner point kept at {l}");
    }
    assert_eq!(pts.normals_flipped[0], 0);
    // the cabinet: consistent already, so the repair leaves it; every
    // sampled normal turned outward
    assert_eq!(s.objects[1].faces_turned(), 0);
    let cabinet_points = pts.points.iter().filter(|p| p.object == 1).count();
    assert!(cabinet_points > 500);
    // all but those by an edge, where a 5 mm channel runs between the
    // sheet's edge and the core's, free space for 30 cm
    assert!(
        pts.normals_flipped[1] as f64 >= 0.95 * cabinet_points as f64,
        "{} of {cabinet_points}",
        pts.normals_flipped[1]
    );
    for p in pts.points.iter().filter(|p| p.object == 1) {
        let l = p.position_m - Vector3::new(4.0, 1.0, 0.0);
        let outward = if (l.x.abs() - 0.3).abs() < 1e-6 {
            Vector3::x() * l.x.signum()
        } else if (l.y.abs() - 0.25).abs() < 1e-6 {
            Vector3::y() * l.y.signum()
        } else {
            Vector3::z()
        };
        let by_edge = [
            (l.x.abs() - 0.3).abs() < 0.01,
            (l.y.abs() - 0.25).abs() < 0.01,
            (l.z - 1.0).abs() < 0.01,
        ]
        .iter()
        .filter(|b| **b)
        .count()
            >= 2;
        assert!(
            by_edge || p.normal.dot(&outward) > 0.999,
            "{l}: {} vs {outward}",
            p.normal.into_inner()
        );
    }
    assert_eq!(pts.dropped_enclosed[1], 0);
    // the core under it: every point not on the floor enclosed
    assert_eq!(pts.points.iter().filter(|p| p.object == 2).count(), 0);
    assert!(pts.dropped_enclosed[2] > 500 && pts.dropped_contact[2] > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
