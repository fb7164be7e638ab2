#![allow(clippy::unwrap_used)]
//! The roll-free IK: round trips on FK-generated facing targets, and the
//! roll set by joint 6.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::Vector3;
use uvbot_kinematics::{Chain, IkSettings};

fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> [f64; 6] {
    std::array::from_fn(|k| rng.random_range(chain.joints[k].lower_rad..chain.joints[k].upper_rad))
}

#[test]
fn facing_ik_round_trips_and_rolls_freely() {
    let chain = Chain::tm5_700();
    assert!(chain.tool_is_axial());
    let s = IkSettings {
        max_solutions: 4,
        seeds: 8,
        ..IkSettings::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut solved, total) = (0, 10_000);
    let t0 = std::time::Instant::now();
    for _ in 0..total {
        let q = random_q(&chain, &mut rng);
        let target = chain.facing_of(&q).unwrap();
        let sols = chain.ik_facing(&target, &[], &s).unwrap();
        if !sols.is_empty() {
            solved += 1;
        }
        let want_x = Vector3::new(rng.random_range(-1.0..1.0), 1.0, 0.3);
        for sol in &sols {
            assert!(chain.within_limits(sol));
            let got = chain.facing_of(sol).unwrap();
            let dp = (got.position_m - target.position_m).norm();
            let dr = got.facing.angle(&target.facing);
            assert!(dp < 1e-6 && dr < 1e-6, "{dp} m {dr} rad");
            // any roll: joint 6 turns the head's x onto the wanted axis, nothing else moves
            if let Some(r) = chain.with_roll(sol, &want_x, 0.0) {
                let h = chain.flange(&r).unwrap() * chain.flange_from_head;
                let x = h.rotation * Vector3::x();
                let want = (want_x - target.facing * want_x.dot(&target.facing)).normalize();
                assert!((x - want).norm() < 1e-6, "{}", (x - want).norm());
                assert!((h.translation.vector - target.position_m).norm() < 1e-6);
                assert!(chain.within_limits(&r));
            } else {
                panic!("joint 6 spans more than a turn, so every roll is available");
            }
        }
    }
    eprintln!(
        "facing IK: {solved} of {total} solved, {:.0} µs per solve",
        t0.elapsed().as_secs_f64() * 1e6 / total as f64
    );
    assert!(solved as f64 >= 0.995 * total as f64, "{solved} of {total}");
}

#[test]
fn link_capsules_run_unbroken_from_the_base_to_the_head() {
    let chain = Chain::tm5_700();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..1_000 {
        let q = random_q(&chain, &mut rng);
        let caps = chain.link_capsules(&q).unwrap();
        // 7 non-zero offsets in the chain, plus the head's body
        assert_eq!(caps.len(), 7);
        assert!(caps[0].a.coords.norm() < 1e-12);
        for w in caps.windows(2) {
            assert!((w[0].b - w[1].a).norm() < 1e-12);
        }
        let head = chain.facing_of(&q).unwrap().position_m;
        assert!((caps.last().unwrap().b.coords - head).norm() < 1e-12);
        // the legs add up to the chain's offsets
        let total: f64 = caps.iter().map(|c| (c.b - c.a).norm()).sum();
        let want: f64 = chain
            .joints
            .iter()
            .flat_map(|j| j.xyz_m)
            .map(f64::abs)
            .sum::<f64>()
            + 0.12;
        assert!((total - want).abs() < 1e-9);
    }
}

#[test]
fn capsule_gaps_equal_brute_force_and_self_collision_is_caught() {
    use uvbot_core::Point3;
    use uvbot_kinematics::{capsule_gap_m, Capsule};
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let p = |rng: &mut ChaCha8Rng| {
        Point3::new(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        )
    };
    for _ in 0..2_000 {
        let a = Capsule {
            a: p(&mut rng),
            b: p(&mut rng),
            radius_m: 0.05,
        };
        let b = Capsule {
            a: p(&mut rng),
            b: p(&mut rng),
            radius_m: 0.07,
        };
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            let x = a.a + (a.b - a.a) * (i as f64 / n as f64);
            // the closest point on b's axis to x, in closed form
            let d = b.b - b.a;
            let t = ((x - b.a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            best = best.min((x - (b.a + d * t)).norm());
        }
        let brute = best - 0.12;
        let gap = capsule_gap_m(&a, &b);
        assert!(
            gap <= brute + 1e-12 && gap > brute - 2e-3,
            "{gap} vs {brute}"
        );
    }
    let chain = Chain::tm5_700();
    let pairs = chain.self_collision_pairs();
    assert!(pairs.len() >= 10, "{pairs:?}");
    assert!(!chain.self_collides(&[0.0; 6], &pairs));
    let mut hits = 0;
    for _ in 0..10_000 {
        let q = random_q(&chain, &mut rng);
        hits += chain.self_collides(&q, &pairs) as usize;
    }
    eprintln!(
        "self-collision: {} checked pairs, {hits} of 10 000 random configurations collide",
        pairs.len()
    );
    assert!(hits > 0 && hits < 5_000);
}
