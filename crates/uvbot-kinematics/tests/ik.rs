#![allow(clippy::unwrap_used)]
//! IK round trips on poses made by FK from random in-limit joints, the
//! Jacobian against finite differences, and out-of-reach / NaN targets.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::Isometry3;
use uvbot_kinematics::{Chain, IkSettings};

fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> [f64; 6] {
    std::array::from_fn(|k| rng.random_range(chain.joints[k].lower_rad..chain.joints[k].upper_rad))
}

#[test]
fn ik_round_trips_on_ten_thousand_reachable_poses() {
    let chain = Chain::tm5_700();
    let s = IkSettings {
        max_solutions: 1,
        ..IkSettings::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let (mut solved, total) = (0, 10_000);
    let (mut worst_p, mut worst_r): (f64, f64) = (0.0, 0.0);
    for _ in 0..total {
        let q = random_q(&chain, &mut rng);
        let target = chain.flange(&q).unwrap();
        let sols = chain.ik_flange(&target, &s).unwrap();
        if !sols.is_empty() {
            solved += 1;
        }
        for sol in &sols {
            assert!(chain.within_limits(sol));
            let got = chain.flange(sol).unwrap();
            let dp = (got.translation.vector - target.translation.vector).norm();
            let dr = (got.rotation.inverse() * target.rotation).angle();
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
            assert!(dp < 1e-6 && dr < 1e-6, "{dp} m {dr} rad");
        }
    }
    eprintln!("IK: {solved} of {total} solved; worst {worst_p:.1e} m, {worst_r:.1e} rad");
    assert!(solved as f64 >= 0.995 * total as f64, "{solved} of {total}");
}

#[test]
fn several_solutions_are_distinct_and_best_conditioned_first() {
    let chain = Chain::tm5_700();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut multi = 0;
    for _ in 0..50 {
        let q = random_q(&chain, &mut rng);
        let sols = chain
            .ik_flange(&chain.flange(&q).unwrap(), &IkSettings::default())
            .unwrap();
        if sols.len() > 1 {
            multi += 1;
        }
        let m: Vec<f64> = sols
            .iter()
            .map(|s| chain.manipulability(s).unwrap())
            .collect();
        assert!(m.windows(2).all(|w| w[0] >= w[1]));
        // each reaches the pose, and no two are the same branch
        let target = chain.flange(&q).unwrap();
        for (a, sa) in sols.iter().enumerate() {
            let got = chain.flange(sa).unwrap();
            assert!((got.translation.vector - target.translation.vector).norm() < 1e-6);
            for sb in &sols[a + 1..] {
                let apart = (0..6).map(|k| (sa[k] - sb[k]).abs()).fold(0.0, f64::max);
                assert!(
                    apart > 1e-4,
                    "two solutions {apart} rad apart: {sa:?} {sb:?}"
                );
            }
        }
    }
    assert!(multi > 25, "{multi} of 50 poses with more than one branch");
}

#[test]
fn jacobian_matches_finite_differences() {
    let chain = Chain::tm5_700();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..200 {
        let q = random_q(&chain, &mut rng);
        let j = chain.jacobian(&q).unwrap();
        let f0 = chain.flange(&q).unwrap();
        for k in 0..6 {
            let h = 1e-7;
            let mut q1 = q;
            q1[k] += h;
            let f1 = chain.flange(&q1).unwrap();
            let dv = (f1.translation.vector - f0.translation.vector) / h;
            let dw = (f1.rotation * f0.rotation.inverse()).scaled_axis() / h;
            for r in 0..3 {
                assert!((j[(r, k)] - dv[r]).abs() < 1e-5);
                assert!((j[(r + 3, k)] - dw[r]).abs() < 1e-5);
            }
        }
    }
}

#[test]
fn unreachable_and_nan_targets() {
    let chain = Chain::tm5_700();
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    assert!(chain
        .ik_flange(&far, &IkSettings::default())
        .unwrap()
        .is_empty());
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert!(chain.ik_flange(&nan, &IkSettings::default()).is_err());
    // manipulability vanishes (below 1e-8, against ≈ 0.06 at best) at the singularities: the elbow stretched
    // (q3 = 0) and the wrist's axes 4 and 6 aligned (q5 = 0), wherever the
    // other joints are; and only there, on random configurations
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..500 {
        let q = random_q(&chain, &mut rng);
        let (mut elbow, mut wrist) = (q, q);
        elbow[2] = 0.0;
        wrist[4] = 0.0;
        assert!(
            chain.manipulability(&elbow).unwrap() < 1e-8,
            "{elbow:?}: {}",
            chain.manipulability(&elbow).unwrap()
        );
        assert!(
            chain.manipulability(&wrist).unwrap() < 1e-8,
            "{wrist:?}: {}",
            chain.manipulability(&wrist).unwrap()
        );
        if q[2].abs() > 0.1 && q[4].abs() > 0.1 {
            assert!(chain.manipulability(&q).unwrap() > 1e-6, "{q:?}");
        }
    }
}
