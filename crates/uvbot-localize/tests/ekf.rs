//! The EKF against a linear Kalman filter written apart (the linear case),
//! and its consistency: NEES inside the 95 % χ² band over 100 seeded runs
//! of a truth that follows the filter's own model.
#![allow(clippy::unwrap_used)]

use nalgebra::{Matrix5, Vector5};
use rand::SeedableRng;
use uvbot_localize::{Ekf, EkfSettings};

use uvbot_sense::normal as gauss;

#[test]
fn with_the_heading_known_it_is_the_linear_kalman_filter() {
    // θ = 0 and ω = 0, both known exactly and not driven by noise: the model
    // is x' = x + v·dt, v' = v, with v measured; the same by a 2 × 2 filter
    let settings = EkfSettings {
        q_theta: 0.0,
        q_omega: 0.0,
        q_xy: 1e-4,
        q_v: 0.05,
    };
    let mut p0 = Matrix5::zeros();
    p0[(0, 0)] = 0.01;
    p0[(1, 1)] = 0.01;
    p0[(3, 3)] = 0.04;
    let mut ekf = Ekf::new(settings, Vector5::new(1.0, 2.0, 0.0, 0.3, 0.0), p0);
    // the independent filter on (x, v)
    let (mut x, mut v) = (1.0, 0.3);
    let (mut pxx, mut pxv, mut pvv) = (0.01, 0.0, 0.04);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (dt, rv) = (0.05, 0.02f64 * 0.02);
    for step in 0..500 {
        ekf.predict(dt);
        x += v * dt;
        let (a, b, c) = (
            pxx + 2.0 * dt * pxv + dt * dt * pvv + settings.q_xy * dt,
            pxv + dt * pvv,
            pvv + settings.q_v * dt,
        );
        (pxx, pxv, pvv) = (a, b, c);
        let z = 0.3 + 0.1 * (step as f64 * 0.05).sin() + 0.02 * gauss(&mut rng);
        ekf.update_twist(z, 0.0, [rv, 1e-4]);
        let s = pvv + rv;
        let (kx, kv) = (pxv / s, pvv / s);
        let innov = z - v;
        x += kx * innov;
        v += kv * innov;
        (pxx, pxv, pvv) = (pxx - kx * pxv, pxv - kx * pvv, pvv - kv * pvv);
        let e = ekf.state;
        assert!(
            (e[0] - x).abs() < 1e-9 && (e[3] - v).abs() < 1e-9,
            "step {step}"
        );
        assert!(e[2] == 0.0 && e[4] == 0.0 && (e[1] - 2.0).abs() < 1e-12);
        let p = ekf.cov;
        assert!(
            (p[(0, 0)] - pxx).abs() < 1e-9
                && (p[(0, 3)] - pxv).abs() < 1e-9
                && (p[(3, 3)] - pvv).abs() < 1e-9,
            "step {step}"
        );
    }
}

#[test]
fn its_error_is_consistent_with_its_covariance() {
    let settings = EkfSettings::default();
    let (runs, dt, secs) = (100, 0.01, 30.0);
    let (sv, sw, sg) = (0.02, 0.05, 0.0024);
    let mut nees_sum = 0.0;
    for seed in 0..runs {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let p0: Matrix5<f64> = Matrix5::from_diagonal(&Vector5::new(1e-4, 1e-4, 1e-4, 1e-3, 1e-3));
        // the truth starts from the filter's prior
        let mut t: Vector5<f64> = Vector5::new(0.0, 0.0, 0.0, 0.2, 0.1);
        for k in 0..5 {
            t[k] += p0[(k, k)].sqrt() * gauss(&mut rng);
        }
        let mut ekf = Ekf::new(settings, Vector5::new(0.0, 0.0, 0.0, 0.2, 0.1), p0);
        let steps = (secs / dt) as usize;
        for step in 0..steps {
            // the truth moves by the filter's model and its noise
            let q = [
                settings.q_xy,
                settings.q_xy,
                settings.q_theta,
                settings.q_v,
                settings.q_omega,
            ];
            let (s, c) = t[2].sin_cos();
            let next = Vector5::new(
                t[0] + t[3] * c * dt,
                t[1] + t[3] * s * dt,
                t[2] + t[4] * dt,
                t[3],
                t[4],
            );
            t = next;
            for k in 0..5 {
                t[k] += (q[k] * dt).sqrt() * gauss(&mut rng);
            }
            ekf.predict(dt);
            ekf.update_gyro(t[4] + sg * gauss(&mut rng), sg * sg);
            if step % 5 == 4 {
                ekf.update_twist(
                    t[3] + sv * gauss(&mut rng),
                    t[4] + sw * gauss(&mut rng),
                    [sv * sv, sw * sw],
                );
            }
        }
        let mut e = t - ekf.state;
        e[2] =
            (e[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        nees_sum += (e.transpose() * ekf.cov.try_inverse().unwrap() * e)[(0, 0)];
    }
    // N·NEES ~ χ²(5N): its 95 % band by Wilson–Hilferty
    let k = 5.0 * runs as f64;
    let band =
        |z: f64| k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3) / runs as f64;
    let nees = nees_sum / runs as f64;
    eprintln!(
        "mean NEES over {runs} runs: {nees:.2} (95 % band {:.2}–{:.2})",
        band(-1.96),
        band(1.96)
    );
    assert!(nees > band(-1.96) && nees < band(1.96), "NEES {nees}");
}
