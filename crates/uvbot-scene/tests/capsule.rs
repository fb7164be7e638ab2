#![allow(clippy::unwrap_used)]
//! Capsules against objects (the arm's links against the room): the exact
//! query agrees with a brute force over the object's own triangles — the
//! distance from points 2 mm apart along the axis, and whether they are
//! inside — on seeded capsules near boxes, cylinders and scanned meshes.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::Point3;
use uvbot_scene::{MeshGeometry, Scene, Shape};

/// The least distance from the axis a–b to the object's triangles, or 0
/// where the axis runs inside the solid.
fn brute_distance(o: &uvbot_scene::Object, tris: &MeshGeometry, a: &Point3, b: &Point3) -> f64 {
    let n = ((b - a).norm() / 0.002).ceil().max(1.0) as usize;
    (0..=n)
        .map(|i| {
            let p = a + (b - a) * (i as f64 / n as f64);
            if o.contains(&p) {
                0.0
            } else {
                tris.distance_m(&p)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

fn check_scene(scene: &Scene, seed: u64, tolerance_m: &dyn Fn(&Shape) -> f64) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut met, mut clear) = (0, 0);
    for o in &scene.objects {
        let tris = MeshGeometry::new(&o.triangles).unwrap();
        let (lo, hi) = o.bounds();
        let tol = 0.001 + tolerance_m(&o.shape);
        for _ in 0..60 {
            // a link-sized capsule about the object's bounds
            let pick = |rng: &mut ChaCha8Rng| {
                Point3::new(
                    rng.random_range(lo.x - 0.15..hi.x + 0.15),
                    rng.random_range(lo.y - 0.15..hi.y + 0.15),
                    rng.random_range(lo.z - 0.15..hi.z + 0.15),
                )
            };
            let a = pick(&mut rng);
            let dir = uvbot_core::Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let b = a + dir.normalize() * rng.random_range(0.0..0.4);
            let r = rng.random_range(0.02..0.08);
            let d = brute_distance(o, &tris, &a, &b);
            let meets = o.meets_capsule(&a, &b, r);
            if d < r - tol {
                assert!(meets, "{}: axis {d:.4} m from it, r {r:.4}", o.id);
                met += 1;
            } else if d > r + tol {
                assert!(!meets, "{}: axis {d:.4} m from it, r {r:.4}", o.id);
                clear += 1;
            }
        }
    }
    (met, clear)
}

#[test]
fn capsules_meet_boxes_cylinders_and_meshes_exactly() {
    // cylinders are tessellated in `triangles`: allow the chord's sagitta
    let sagitta = |s: &Shape| match s {
        Shape::Cylinder { radius_m, .. } => {
            radius_m * (1.0 - (std::f64::consts::PI / uvbot_scene::CYLINDER_SIDES as f64).cos())
        }
        _ => 0.0,
    };
    for (k, room) in ["patient-ward", "clinic-room"].iter().enumerate() {
        let scene = uvbot_scene::builtin(room).unwrap().unwrap();
        let (met, clear) = check_scene(&scene, k as u64, &sagitta);
        assert!(met > 200 && clear > 200, "{room}: {met} met, {clear} clear");
    }
    let dir = std::env::temp_dir().join(format!("uvbot-capsule-{}", std::process::id()));
    let settings = uvbot_scene::synth::MeshedSettings {
        internal_layers: true,
        turned_share: 0.05,
        ..Default::default()
    };
    let (scene, _) = uvbot_scene::synth::meshed_builtin("clinic-room", &dir, &settings).unwrap();
    let (met, clear) = check_scene(&scene, 7, &|_| 0.0);
    assert!(
        met > 200 && clear > 200,
        "meshed clinic: {met} met, {clear} clear"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn capsules_keep_to_the_floor_walls_and_ceiling() {
    // the clinic's polygon; a capsule lying along a wall at distances
    // either side of its radius
    let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    let poly = &scene.floor_polygon_m;
    let (p, q) = (poly[0], poly[1]);
    let along = [q[0] - p[0], q[1] - p[1]];
    let len = along[0].hypot(along[1]);
    let (ux, uy) = (along[0] / len, along[1] / len);
    // inward normal of a counter-clockwise polygon
    let (nx, ny) = (-uy, ux);
    let inside =
        uvbot_scene::point_in_polygon(poly, p[0] + 0.3 * ux + 0.1 * nx, p[1] + 0.3 * uy + 0.1 * ny);
    let s = if inside { 1.0 } else { -1.0 };
    let r = 0.05;
    for (off, clear) in [(0.049, false), (0.051, true)] {
        let at = |t: f64, z: f64| {
            Point3::new(
                p[0] + t * ux + s * off * nx,
                p[1] + t * uy + s * off * ny,
                z,
            )
        };
        // high up, where no object is
        let (a, b) = (at(0.4, 2.2), at(0.6, 2.2));
        assert!(scene.objects.iter().all(|o| !o.meets_capsule(&a, &b, r)));
        assert_eq!(
            scene.capsule_is_clear(&a, &b, r),
            clear,
            "{off} m from the wall"
        );
    }
    let mid = Point3::new(
        p[0] + 0.5 * len * ux + s * 0.5 * nx,
        p[1] + 0.5 * len * uy + s * 0.5 * ny,
        0.0,
    );
    let h = scene.height_m;
    let lift = |z: f64| Point3::new(mid.x, mid.y, z);
    assert!(
        !scene.capsule_is_clear(&lift(0.049), &lift(1.5), r),
        "the floor"
    );
    assert!(
        !scene.capsule_is_clear(&lift(1.5), &lift(h - 0.049), r),
        "the ceiling"
    );
}
