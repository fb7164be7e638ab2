#![allow(clippy::unwrap_used)]
//! The closed-form roll-free IK against forward kinematics (the pose's own
//! configuration is among its solutions) and against the seeded numeric IK
//! (every solution that finds is among the closed form's).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::Vector3;
use uvbot_kinematics::{Chain, Facing, IkSettings};

fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> [f64; 6] {
    std::array::from_fn(|k| rng.random_range(chain.joints[k].lower_rad..chain.joints[k].upper_rad))
}

/// The largest difference over joints 1–5, rad.
fn gap(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (0..5).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max)
}

fn assert_solves(chain: &Chain, q: &[f64; 6], target: &Facing) {
    assert!(chain.within_limits(q), "{q:?}");
    let got = chain.facing_of(q).unwrap();
    let dp = (got.position_m - target.position_m).norm();
    // the sine, not `angle` (an arccos, blind below 1e-8 rad)
    let dr = got.facing.cross(&target.facing).norm();
    assert!(got.facing.dot(&target.facing) > 0.0);
    assert!(dp < 1e-8 && dr < 1e-8, "{dp} m, {dr} rad");
}

#[test]
fn every_configuration_is_among_the_solutions_of_its_own_pose() {
    let chain = Chain::tm5_700();
    assert!(chain.has_closed_form());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut checked, mut branches) = (0, 0usize);
    for _ in 0..20_000 {
        let q = random_q(&chain, &mut rng);
        // away from the singularities, where a pose has isolated solutions
        if chain.manipulability(&q).unwrap() < 1e-3 {
            continue;
        }
        let target = chain.facing_of(&q).unwrap();
        let sols = chain.ik_facing_all(&target).unwrap();
        for s in &sols {
            assert_solves(&chain, s, &target);
            assert_eq!(s[5], 0.0);
        }
        let nearest = sols
            .iter()
            .map(|s| gap(s, &q))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-6, "{q:?}: nearest solution {nearest} rad off");
        // and the nearest is what a path continuing from q is given
        let near = chain.ik_facing_near(&target, &q).unwrap();
        assert!(gap(&near, &q) < 1e-6);
        assert_eq!(near[5], q[5]);
        checked += 1;
        branches += sols.len();
    }
    assert!(checked > 15_000, "{checked}");
    // eight branches, some beyond the limits, and joint 1 has ±270°
    let mean = branches as f64 / checked as f64;
    eprintln!("{checked} poses, {mean:.2} solutions each");
    assert!(mean > 4.0 && mean <= 16.0, "{mean}");
}

#[test]
fn the_numeric_solutions_are_among_the_closed_forms() {
    let chain = Chain::tm5_700();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let s = IkSettings {
        max_solutions: 16,
        ..IkSettings::default()
    };
    let (mut reached, mut more, mut numeric_total, mut closed_total) = (0, 0, 0, 0);
    for _ in 0..1_500 {
        // positions in and beyond the arm's reach, any facing
        let target = Facing {
            position_m: Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-0.6..1.2),
            ),
            facing: Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize(),
        };
        let closed = chain.ik_facing_all(&target).unwrap();
        let numeric = chain.ik_facing(&target, &[], &s).unwrap();
        for c in &closed {
            assert_solves(&chain, c, &target);
        }
        for n in &numeric {
            let nearest = closed
                .iter()
                .map(|c| gap(c, n))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-6,
                "{target:?}: numeric {n:?} not found ({nearest})"
            );
        }
        reached += usize::from(!closed.is_empty());
        more += usize::from(closed.len() > numeric.len());
        numeric_total += numeric.len();
        closed_total += closed.len();
    }
    eprintln!(
        "{reached} of 1500 reached; closed form {closed_total} solutions, numeric {numeric_total}; closed found more at {more}"
    );
    assert!(reached > 300, "{reached}");
}

#[test]
fn a_path_stays_on_its_branch() {
    // head poses along a path made in joint space: continuing from each
    // solution must give back the configuration the next pose came from
    let chain = Chain::tm5_700();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut walked = 0;
    for _ in 0..300 {
        let start = random_q(&chain, &mut rng);
        let dq: [f64; 6] = std::array::from_fn(|_| rng.random_range(-0.01..0.01));
        let mut q = start;
        for i in 1..=40 {
            let want: [f64; 6] = std::array::from_fn(|k| start[k] + dq[k] * f64::from(i));
            if !chain.within_limits(&want) || chain.manipulability(&want).unwrap() < 0.01 {
                break;
            }
            let target = chain.facing_of(&want).unwrap();
            let next = chain.ik_facing_near(&target, &q).unwrap();
            assert_solves(&chain, &next, &target);
            assert!(gap(&next, &want) < 1e-6, "{}", gap(&next, &want));
            q = next;
            walked += 1;
        }
    }
    assert!(walked > 3_000, "{walked}");
}

#[test]
fn bad_targets_are_errors_and_far_ones_empty() {
    let chain = Chain::tm5_700();
    let nan = Facing {
        position_m: Vector3::new(f64::NAN, 0.0, 0.5),
        facing: Vector3::z(),
    };
    assert!(chain.ik_facing_all(&nan).is_err());
    assert!(chain.ik_facing_near(&nan, &[0.0; 6]).is_none());
    let far = Facing {
        position_m: Vector3::new(3.0, 0.0, 0.5),
        facing: Vector3::z(),
    };
    assert!(chain.ik_facing_all(&far).unwrap().is_empty());
    assert!(chain.ik_facing_near(&far, &[0.0; 6]).is_none());
}
