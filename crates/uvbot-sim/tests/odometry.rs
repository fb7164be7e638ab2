//! Wheel odometry and the gyro against closed forms and their noise models.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_core::Pose2;
use uvbot_sense::{GyroSpec, OdometrySpec};
use uvbot_sim::{Gyro, Odometry};

fn exact() -> OdometrySpec {
    OdometrySpec {
        ticks_per_rev: 1e12,
        radius_error: 0.0,
        base_error: 0.0,
        alpha: [0.0; 4],
        ..OdometrySpec::default()
    }
}

/// A path of exact arcs (constant v, ω per 0.05 s step, random controls).
fn arcs(seed: u64, steps: usize) -> Vec<[f64; 3]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut p = [1.0, 2.0, 0.3];
    let mut out = vec![p];
    let dt = 0.05;
    for _ in 0..steps {
        let (v, w): (f64, f64) = (rng.random_range(-0.2..0.5), rng.random_range(-0.8..0.8));
        let th = p[2] + w * dt;
        if w.abs() < 1e-12 {
            p = [p[0] + v * dt * p[2].cos(), p[1] + v * dt * p[2].sin(), th];
        } else {
            let r = v / w;
            p = [
                p[0] + r * (th.sin() - p[2].sin()),
                p[1] - r * (th.cos() - p[2].cos()),
                th,
            ];
        }
        out.push(p);
    }
    out
}

fn run(spec: OdometrySpec, path: &[[f64; 3]], seed: u64) -> [f64; 3] {
    let mut o = Odometry::new(spec, Pose2::from_array(path[0]), seed);
    for w in path.windows(2) {
        o.step(Pose2::from_array(w[0]), Pose2::from_array(w[1]));
    }
    o.pose.to_array()
}

fn heading_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

#[test]
fn perfect_wheels_follow_arcs_exactly_and_ticks_cost_little() {
    for seed in 0..20 {
        let path = arcs(seed, 2000);
        let end = path[path.len() - 1];
        let got = run(exact(), &path, 1);
        assert!(
            (got[0] - end[0]).hypot(got[1] - end[1]) < 1e-9,
            "seed {seed}"
        );
        assert!(heading_diff(got[2], end[2]) < 1e-9);
        // 4096-tick encoders alone: within 5 mm after ≈ 15 m
        let ticks = OdometrySpec {
            ticks_per_rev: 4096.0,
            ..exact()
        };
        let got = run(ticks, &path, 1);
        assert!(
            (got[0] - end[0]).hypot(got[1] - end[1]) < 5e-3,
            "seed {seed}: {got:?} vs {end:?}"
        );
    }
}

#[test]
fn a_wrong_radius_stretches_lines_and_a_wrong_base_turns() {
    let eps = 0.01;
    // 10 m straight ahead
    let line: Vec<[f64; 3]> = (0..=200).map(|k| [0.05 * k as f64, 0.0, 0.0]).collect();
    let got = run(
        OdometrySpec {
            radius_error: eps,
            ..exact()
        },
        &line,
        1,
    );
    assert!(
        (got[0] - 10.0 * (1.0 + eps)).abs() < 1e-9 && got[1].abs() < 1e-9,
        "{got:?}"
    );
    // a full turn on the spot, in 100 steps
    let spin: Vec<[f64; 3]> = (0..=100)
        .map(|k| [0.0, 0.0, std::f64::consts::TAU * k as f64 / 100.0])
        .collect();
    let mut o = Odometry::new(
        OdometrySpec {
            base_error: eps,
            ..exact()
        },
        Pose2::from_array(spin[0]),
        1,
    );
    let mut turned = 0.0;
    for w in spin.windows(2) {
        let before = o.pose.yaw_rad;
        o.step(Pose2::from_array(w[0]), Pose2::from_array(w[1]));
        turned += (o.pose.yaw_rad - before).rem_euclid(std::f64::consts::TAU);
    }
    assert!(
        (turned - std::f64::consts::TAU / (1.0 + eps)).abs() < 1e-9,
        "{turned}"
    );
}

#[test]
fn the_motion_noise_has_its_variances_and_does_not_depend_on_the_sampling() {
    // one step of 5 cm with a 0.1 rad turn, drawn 20 000 times: the heading
    // changes by rot1 + rot2, each of variance α1·(rot/2)² + α2·trans²
    let spec = OdometrySpec {
        alpha: [0.2, 0.1, 0.3, 0.05],
        ..exact()
    };
    let (from, rot) = ([0.0, 0.0, 0.0], 0.1f64);
    let r = 0.5 * rot;
    let chord = 0.05;
    let to = [chord * r.cos(), chord * r.sin(), rot];
    let n = 20_000;
    let (mut s_th, mut s_th2, mut s_d, mut s_d2) = (0.0, 0.0, 0.0, 0.0);
    for seed in 0..n {
        let mut o = Odometry::new(spec, Pose2::from_array(from), seed);
        let p = o.step(Pose2::from_array(from), Pose2::from_array(to));
        let dth = p.yaw_rad - rot;
        // the signed translation (it may come out backwards: the heading stays near 0)
        let d = p.x_m.signum() * p.x_m.hypot(p.y_m) - chord;
        s_th += dth;
        s_th2 += dth * dth;
        s_d += d;
        s_d2 += d * d;
    }
    let nf = n as f64;
    let var_th = s_th2 / nf - (s_th / nf).powi(2);
    let [a1, a2, a3, a4] = spec.alpha;
    let want_th = 2.0 * (a1 * r + a2 * chord);
    assert!(
        (var_th / want_th - 1.0).abs() < 0.05,
        "{var_th} vs {want_th}"
    );
    let var_d = s_d2 / nf - (s_d / nf).powi(2);
    let want_d = a3 * chord + a4 * 2.0 * r;
    assert!((var_d / want_d - 1.0).abs() < 0.05, "{var_d} vs {want_d}");
    // 1 m straight ahead in 10 or in 100 steps: the same spread along it, α3 · 1 m
    let spec = OdometrySpec {
        alpha: [0.0, 0.0, 1e-4, 0.0],
        ..exact()
    };
    for steps in [10usize, 100] {
        let line: Vec<[f64; 3]> = (0..=steps)
            .map(|k| [k as f64 / steps as f64, 0.0, 0.0])
            .collect();
        let (mut s1, mut s2) = (0.0, 0.0);
        for seed in 0..4000 {
            let x = run(spec, &line, seed)[0] - 1.0;
            s1 += x;
            s2 += x * x;
        }
        let var = s2 / 4000.0 - (s1 / 4000.0).powi(2);
        assert!((var / 1e-4 - 1.0).abs() < 0.08, "{steps} steps: {var}");
    }
}

#[test]
fn the_gyro_has_its_white_noise_and_its_bias_walk() {
    let spec = GyroSpec::default();
    let (runs, secs) = (200, 60.0);
    let samples = (secs * spec.rate_hz) as usize;
    let (mut sum_b2, mut n, mut s, mut s2) = (0.0, 0usize, 0.0, 0.0);
    for seed in 0..runs {
        let mut g = Gyro::new(spec, seed);
        for _ in 0..samples {
            let y = g.sample(0.25);
            let e = y - 0.25 - g.bias;
            s += e;
            s2 += e * e;
            n += 1;
        }
        sum_b2 += g.bias * g.bias;
    }
    let sd = (s2 / n as f64 - (s / n as f64).powi(2)).sqrt();
    let want = spec.noise_density * spec.rate_hz.sqrt();
    assert!((sd / want - 1.0).abs() < 0.01, "{sd} vs {want}");
    let var_b = sum_b2 / runs as f64;
    let want_b = spec.bias_walk * spec.bias_walk * secs;
    assert!((var_b / want_b - 1.0).abs() < 0.25, "{var_b} vs {want_b}");
}
