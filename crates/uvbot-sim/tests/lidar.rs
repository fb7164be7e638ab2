//! The simulated LiDAR: its exact casts against a ray march through the
//! room's solids, its noise against the model's figures, its beams, and
//! its determinism.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_core::Point3;
use uvbot_sense::LidarSpec;
use uvbot_sim::Lidar;

/// Distance along a beam to the first point that is not free space, by
/// marching 0.5 mm steps through the scene's own solids (walls, boxes,
/// cylinders), apart from the cross-section's algebra.
fn marched(scene: &uvbot_scene::Scene, o: [f64; 2], a: f64, h: f64, max: f64) -> Option<f64> {
    let step = 5e-4;
    let mut t = step;
    while t < max {
        let p = Point3::new(o[0] + t * a.cos(), o[1] + t * a.sin(), h);
        if !scene.is_free(&p) {
            return Some(t);
        }
        t += step;
    }
    None
}

#[test]
fn exact_casts_agree_with_a_march_through_the_solids() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let mut checked = 0;
    for name in uvbot_scene::BUILTIN_NAMES {
        let scene = uvbot_scene::builtin(name).unwrap().unwrap();
        let lidar = Lidar::new(&scene, LidarSpec::default(), 1);
        let h = lidar.spec.mount_height_m;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for c in &scene.floor_polygon_m {
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let mut poses = 0;
        while poses < 40 {
            let o = [
                rng.random_range(lo[0]..hi[0]),
                rng.random_range(lo[1]..hi[1]),
            ];
            if !scene.is_free(&Point3::new(o[0], o[1], h)) {
                continue;
            }
            poses += 1;
            for _ in 0..25 {
                let a = rng.random_range(-3.2..3.2);
                let exact = lidar.section.cast(o, a, 30.0);
                let march = marched(&scene, o, a, h, 30.0);
                match (exact, march) {
                    (Some(e), Some(m)) => {
                        assert!(
                            (e - m).abs() <= 6e-4,
                            "{name} from {o:?} at {a}: {e} vs {m}"
                        )
                    }
                    other => panic!("{name} from {o:?} at {a}: {other:?}"),
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2000);
}

/// A square room of side `side` m, empty: every beam ends on a wall.
fn square(side: f64) -> uvbot_scene::Scene {
    let src = format!(
        "name = \"square\"\n[room]\nfloor_polygon_m = [[0, 0], [{side}, 0], [{side}, {side}], [0, {side}]]\nheight_m = 3\n"
    );
    uvbot_scene::parse_scene(&src, "square.toml", std::path::Path::new(".")).unwrap()
}

#[test]
fn noise_has_the_model_s_figures() {
    let spec = LidarSpec::default();
    assert_eq!(spec.beams(), 1081);
    // near (3–4.3 m) and far (12–17 m) walls: σ = 1 cm and 3 cm
    for (side, sigma) in [(6.0, spec.sigma_near_m), (24.0, spec.sigma_far_m)] {
        let scene = square(side);
        let mut lidar = Lidar::new(&scene, spec, 7);
        let chassis = [0.5 * side - spec.mount_forward_m, 0.5 * side, 0.0];
        let truth = lidar.true_ranges(uvbot_core::Pose2::from_array(chassis));
        assert!(truth.iter().all(|&r| r < spec.max_range_m));
        let (mut n, mut sum, mut sum2, mut max_reads, mut odd) = (0usize, 0.0, 0.0, 0usize, 0usize);
        let scans = 60;
        for _ in 0..scans {
            let scan = lidar.scan(uvbot_core::Pose2::from_array(chassis));
            assert_eq!(scan.ranges_m.len(), 1081);
            for (r, t) in scan.ranges_m.iter().zip(&truth) {
                let e = r - t;
                if *r == spec.max_range_m {
                    max_reads += 1;
                } else if e.abs() > 10.0 * sigma {
                    odd += 1; // a spurious uniform reading
                } else {
                    n += 1;
                    sum += e;
                    sum2 += e * e;
                }
            }
        }
        let total = (scans * 1081) as f64;
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!(
            mean.abs() < 4.0 * sigma / (n as f64).sqrt(),
            "side {side}: mean {mean}"
        );
        assert!(
            (sd / sigma - 1.0).abs() < 0.03,
            "side {side}: σ {sd} for {sigma}"
        );
        // the rare readings at their rates (binomial, within 5 σ)
        for (count, p) in [
            (max_reads, spec.p_max_reading),
            (odd, spec.p_random_reading),
        ] {
            let sd = (total * p * (1.0 - p)).sqrt();
            assert!(
                (count as f64 - total * p).abs() < 5.0 * sd + 3.0,
                "side {side}: {count} for p = {p}"
            );
        }
    }
}

#[test]
fn beams_sweep_the_field_and_scans_repeat_with_their_seed() {
    let scene = square(6.0);
    let spec = LidarSpec::default();
    let mut a = Lidar::new(&scene, spec, 3);
    let mut b = Lidar::new(&scene, spec, 3);
    let mut c = Lidar::new(&scene, spec, 4);
    let pose = [2.0, 3.0, 0.7];
    let (sa, sb, sc) = (
        a.scan(uvbot_core::Pose2::from_array(pose)),
        b.scan(uvbot_core::Pose2::from_array(pose)),
        c.scan(uvbot_core::Pose2::from_array(pose)),
    );
    assert_eq!(sa, sb);
    assert_ne!(sa.ranges_m, sc.ranges_m);
    // the first and last beams look 135° to either side of the heading
    assert!((sa.angle_min_rad + 135f64.to_radians()).abs() < 1e-12);
    let last = sa.angle_min_rad + 1080.0 * sa.angle_step_rad;
    assert!((last - 135f64.to_radians()).abs() < 1e-9);
    // the beam straight ahead reads the wall ahead of the scanner: from the
    // scanner at (2 + 0.35 cos 0.7, 3 + 0.35 sin 0.7) along 0.7 rad
    let ahead = a.true_ranges(uvbot_core::Pose2::from_array(pose))[540];
    let (sx, sy) = (2.0 + 0.35 * 0.7f64.cos(), 3.0 + 0.35 * 0.7f64.sin());
    let want = ((6.0 - sx) / 0.7f64.cos()).min((6.0 - sy) / 0.7f64.sin());
    assert!((ahead - want).abs() < 1e-9, "{ahead} vs {want}");
}
