//! AMCL's parts against independent computations (the KLD bound against the
//! exact χ² quantile, resampling counts, particle weights against a
//! brute-force distance), and the filter tracking and localizing globally on
//! simulated scans and odometry in an asymmetric room.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_core::Pose2;
use uvbot_localize::amcl::{kld_limit, low_variance_resample, normal_quantile, scan_likelihood};
use uvbot_localize::{Amcl, AmclSettings, AmclStatus};
use uvbot_map::{DistanceField, GridMap, RasterSettings};
use uvbot_sense::{LidarSpec, OdometrySpec};
use uvbot_sim::{Lidar, Odometry};

/// The regularized lower incomplete gamma P(a, x) by its series.
fn gamma_p(a: f64, x: f64) -> f64 {
    let (mut term, mut sum) = (1.0 / a, 1.0 / a);
    for n in 1..10_000 {
        term *= x / (a + n as f64);
        sum += term;
        if term < sum * 1e-16 {
            break;
        }
    }
    let ln_gamma = |z: f64| {
        // Lanczos, g = 7
        let c = [
            0.999_999_999_999_809_9,
            676.5203681218851,
            -1259.1392167224028,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507343278686905,
            -0.13857109526572012,
            9.984_369_578_019_572e-6,
            1.5056327351493116e-7,
        ];
        let z = z - 1.0;
        let mut s = c[0];
        for (i, ci) in c.iter().enumerate().skip(1) {
            s += ci / (z + i as f64);
        }
        let t = z + 7.5;
        0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + s.ln()
    };
    (a * x.ln() - x - ln_gamma(a)).exp() * sum
}

/// The exact χ² quantile by bisection.
fn chi2_quantile(k: f64, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 10.0 * k + 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if gamma_p(0.5 * k, 0.5 * mid) < p {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn the_kld_bound_is_fox_s_formula_and_near_the_exact_quantile() {
    assert!((normal_quantile(0.99) - 2.326_347_874_040_841).abs() < 1e-8);
    assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-8);
    assert!(normal_quantile(0.5).abs() < 1e-12);
    assert!((normal_quantile(0.01) + 2.326_347_874_040_841).abs() < 1e-8);
    for k in [2usize, 5, 10, 50, 200, 1000] {
        let km1 = (k - 1) as f64;
        let a = 2.0 / (9.0 * km1);
        let fox = km1 / (2.0 * 0.05) * (1.0 - a + a.sqrt() * 2.326_347_874_040_841).powi(3);
        assert!(
            (kld_limit(k, 0.05, 0.99) / fox - 1.0).abs() < 1e-8,
            "k = {k}"
        );
        // Wilson–Hilferty against the exact χ²(k − 1) quantile at 0.99
        let exact = chi2_quantile(km1, 0.99) / (2.0 * 0.05);
        let tol = if k < 10 { 0.03 } else { 0.002 };
        assert!(
            (kld_limit(k, 0.05, 0.99) / exact - 1.0).abs() < tol,
            "k = {k}: {} vs {exact}",
            kld_limit(k, 0.05, 0.99)
        );
    }
    assert_eq!(kld_limit(1, 0.05, 0.99), 0.0);
}

#[test]
fn low_variance_resampling_gives_each_particle_its_share() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for _ in 0..200 {
        let m = rng.random_range(1..60);
        let w: Vec<f64> = (0..m).map(|_| rng.random::<f64>().powi(3)).collect();
        let total: f64 = w.iter().sum();
        let n = rng.random_range(50..2000);
        let idx = low_variance_resample(&w, n, &mut rng);
        assert_eq!(idx.len(), n);
        let mut count = vec![0usize; m];
        for i in idx {
            count[i] += 1;
        }
        for i in 0..m {
            let share = n as f64 * w[i] / total;
            assert!(
                (count[i] as f64 - share).abs() < 1.0 + 1e-9,
                "{} vs {share}",
                count[i]
            );
        }
    }
}

/// A 6 × 5 m room with three boxes placed so that no symmetry maps it onto itself.
fn room() -> uvbot_scene::Scene {
    let src = r#"name = "asym"
[room]
floor_polygon_m = [[0, 0], [6, 0], [6, 5], [0, 5]]
height_m = 2.5
[[objects]]
id = "a"
class = "cabinet"
position_m = [0.5, 4.2, 0]
geometry = { type = "box", size_m = [0.8, 1.2, 1.0] }
[[objects]]
id = "b"
class = "table"
position_m = [4.6, 1.0, 0]
geometry = { type = "box", size_m = [1.6, 0.7, 0.75] }
[[objects]]
id = "c"
class = "pillar"
position_m = [3.0, 3.6, 0]
geometry = { type = "cylinder", radius_m = 0.25, height_m = 2.5 }
"#;
    uvbot_scene::parse_scene(src, "asym.toml", std::path::Path::new(".")).unwrap()
}

fn map_of(scene: &uvbot_scene::Scene) -> GridMap {
    let mut r = RasterSettings::for_scene(scene);
    r.resolution_m = 0.05;
    GridMap::from_scene(scene, &r).unwrap()
}

#[test]
fn particle_weights_equal_a_brute_force_likelihood() {
    let scene = room();
    let map = map_of(&scene);
    let field = DistanceField::to_occupied(&map);
    let s = AmclSettings::default();
    let mut lidar = Lidar::new(&scene, LidarSpec::default(), 5);
    let scan = lidar.scan(Pose2::from_array([2.0, 2.0, 0.4]));
    let blocked: Vec<[f64; 2]> = (0..map.height)
        .flat_map(|j| (0..map.width).map(move |i| (i, j)))
        .filter(|&(i, j)| !map.is_free(i, j))
        .map(|(i, j)| map.center(i, j))
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for _ in 0..20 {
        let sensor = [
            rng.random_range(1.0..5.0),
            rng.random_range(1.0..4.0),
            rng.random_range(-3.0..3.0),
        ];
        let got = scan_likelihood(
            &s,
            &map,
            &field,
            Pose2::from_array(sensor),
            scan.angle_min_rad,
            scan.angle_step_rad,
            &scan.ranges_m,
        );
        let mut want = 1.0;
        for k in (0..scan.ranges_m.len()).step_by(scan.ranges_m.len() / 60) {
            let r = scan.ranges_m[k];
            if r >= s.laser_max_range {
                continue;
            }
            let a = sensor[2] + scan.angle_min_rad + k as f64 * scan.angle_step_rad;
            let (x, y) = (sensor[0] + r * a.cos(), sensor[1] + r * a.sin());
            let d = match map.cell_of(x, y) {
                None => s.laser_max_range,
                Some((i, j)) => {
                    // nearest blocked cell centre, or the map's edge (as the field treats it)
                    let c = map.center(i, j);
                    let rr = map.resolution_m;
                    let to_edge =
                        ((i + 1).min(map.width - i).min(j + 1).min(map.height - j)) as f64 * rr;
                    blocked
                        .iter()
                        .map(|b| (b[0] - c[0]).hypot(b[1] - c[1]))
                        .fold(to_edge, f64::min)
                }
            };
            let pz = s.z_hit * (-(d * d) / (2.0 * s.sigma_hit * s.sigma_hit)).exp()
                + s.z_rand / s.laser_max_range;
            want += pz.powi(3);
        }
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    }
}

#[test]
fn the_filter_s_fast_likelihood_is_the_reference_one() {
    let scene = room();
    let map = map_of(&scene);
    let field = DistanceField::to_occupied(&map);
    let s = AmclSettings::default();
    let spec = LidarSpec::default();
    let scan = Lidar::new(&scene, spec, 5).scan(Pose2::from_array([2.0, 2.0, 0.4]));
    let amcl = Amcl::at_pose(
        s,
        &map,
        spec.mount_forward_m,
        Pose2::from_array([2.0, 2.0, 0.4]),
        [0.1; 3],
        1,
    );
    let stride = scan.ranges_m.len() / s.max_beams;
    let ends: Vec<[f64; 2]> = (0..scan.ranges_m.len())
        .step_by(stride)
        .filter(|&k| scan.ranges_m[k] < s.laser_max_range)
        .map(|k| {
            let a = scan.angle_min_rad + k as f64 * scan.angle_step_rad;
            [scan.ranges_m[k] * a.cos(), scan.ranges_m[k] * a.sin()]
        })
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut same = 0;
    for _ in 0..200 {
        let c: [f64; 3] = [
            rng.random_range(0.5..5.5),
            rng.random_range(0.5..4.5),
            rng.random_range(-3.1..3.1),
        ];
        let f = spec.mount_forward_m;
        let sensor = [c[0] + f * c[2].cos(), c[1] + f * c[2].sin(), c[2]];
        let reference = scan_likelihood(
            &s,
            &map,
            &field,
            Pose2::from_array(sensor),
            scan.angle_min_rad,
            scan.angle_step_rad,
            &scan.ranges_m,
        );
        let fast = amcl.likelihood(Pose2::from_array(c), &ends);
        // the end points are rotated instead of recomputed: a beam ending on a
        // cell border may fall in the neighbouring cell
        assert!(
            (fast / reference - 1.0).abs() < 0.02,
            "{fast} vs {reference}"
        );
        // the table holds pz³ in f32: 1e-6 of the sum
        same += ((fast / reference - 1.0).abs() < 1e-6) as usize;
    }
    assert!(same >= 190, "{same} of 200 equal");
}

/// A loop through the room's free middle: straight runs and turns on the spot.
fn loop_path() -> Vec<[f64; 3]> {
    let corners: [[f64; 2]; 4] = [[1.5, 1.2], [3.6, 1.2], [3.6, 2.8], [1.5, 2.8]];
    let mut out = Vec::new();
    let mut p: [f64; 3] = [1.5, 1.2, 0.0];
    for lap in 0..2 {
        for k in 0..4 {
            let b = corners[(k + 1) % 4];
            let heading = (b[1] - p[1]).atan2(b[0] - p[0]);
            // turn
            let steps = 10;
            let from = p[2];
            let d = (heading - from + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            for s in 1..=steps {
                out.push([p[0], p[1], from + d * s as f64 / steps as f64]);
            }
            p[2] = from + d;
            // drive in 2 cm steps
            let len = (b[0] - p[0]).hypot(b[1] - p[1]);
            let n = (len / 0.02).ceil() as usize;
            let a = [p[0], p[1]];
            for s in 1..=n {
                let t = s as f64 / n as f64;
                out.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, p[2]]);
            }
            p = [b[0], b[1], p[2]];
        }
        let _ = lap;
    }
    out
}

fn run(global: bool, seed: u64) -> (f64, f64, AmclStatus) {
    let scene = room();
    let map = map_of(&scene);
    let spec = LidarSpec::default();
    let mut lidar = Lidar::new(&scene, spec, seed);
    let path = loop_path();
    let mut odom = Odometry::new(OdometrySpec::default(), Pose2::from_array(path[0]), seed);
    let s = AmclSettings::default();
    let mut amcl = if global {
        Amcl::global(s, &map, spec.mount_forward_m, seed)
    } else {
        Amcl::at_pose(
            s,
            &map,
            spec.mount_forward_m,
            Pose2::from_array(path[0]),
            [0.1, 0.1, 0.1],
            seed,
        )
    };
    let (mut sq, mut n, mut last_err) = (0.0, 0usize, f64::INFINITY);
    let mut prev = path[0];
    for (k, truth) in path.iter().enumerate() {
        let o = if k == 0 {
            odom.pose
        } else {
            odom.step(Pose2::from_array(prev), Pose2::from_array(*truth))
        };
        prev = *truth;
        let scan = lidar.scan(Pose2::from_array(*truth));
        if amcl.update(o, scan.angle_min_rad, scan.angle_step_rad, &scan.ranges_m) {
            let (est, _, _) = amcl.estimate();
            last_err = (est.x_m - truth[0]).hypot(est.y_m - truth[1]);
            if !global || k > path.len() / 2 {
                sq += last_err * last_err;
                n += 1;
            }
        }
    }
    ((sq / n as f64).sqrt(), last_err, amcl.estimate().2)
}

#[test]
fn amcl_tracks_and_localizes_globally_on_simulated_scans() {
    let (rmse, last, status) = run(false, 1);
    eprintln!("tracking: RMSE {rmse:.3} m, last {last:.3} m, {status:?}");
    assert!(rmse < 0.10 && status == AmclStatus::Tracking, "{rmse}");
    let (rmse, last, status) = run(true, 2);
    eprintln!("global: RMSE over the second half {rmse:.3} m, last {last:.3} m, {status:?}");
    // converged; the status may still say Lost: a few particles far off keep
    // the spread above 0.5 m (nav2's recovery is off by default)
    assert!(last < 0.3 && rmse < 0.3, "{rmse} {last} {status:?}");
}

#[test]
fn a_map_with_no_free_cell_spreads_particles_over_the_map_without_panicking() {
    // all occupied, all unknown: nothing is known free
    for fill in [
        uvbot_map::Occupancy::Occupied,
        uvbot_map::Occupancy::Unknown,
    ] {
        let map = GridMap::new(0.05, [-1.0, 2.0], 40, 20, fill);
        let s = AmclSettings {
            recovery_alpha_slow: 0.001,
            recovery_alpha_fast: 0.1,
            ..AmclSettings::default()
        };
        let mut amcl = Amcl::global(s, &map, 0.35, 3);
        let ranges = vec![1.5; 271];
        let mut updates = 0;
        for k in 0..20 {
            // back and forth 0.3 m: the filter updates each time, the
            // particles end where they started, give or take the noise
            let odom = Pose2::new(0.3 * (k % 2) as f64, 2.5, 0.0);
            updates += usize::from(amcl.update(odom, -2.35, 0.0174, &ranges));
        }
        assert!(updates >= 10, "{updates} updates");
        // the particles were drawn over the map's extent
        let (p, _, _) = amcl.estimate();
        assert!(
            p.x_m > -1.5 && p.x_m < 1.5 && p.y_m > 1.5 && p.y_m < 3.5,
            "{p:?}"
        );
    }
}
