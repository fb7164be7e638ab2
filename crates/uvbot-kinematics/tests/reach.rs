#![allow(clippy::unwrap_used)]
//! The reachability map against direct IK on random queries, its cache, and
//! bad settings.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;
use uvbot_core::Vector3;
use uvbot_kinematics::reach::direct_best;
use uvbot_kinematics::{Chain, Facing, IkSettings, ReachAnswer, ReachMap, ReachSettings};

fn map() -> &'static ReachMap {
    static MAP: OnceLock<ReachMap> = OnceLock::new();
    MAP.get_or_init(|| {
        let t0 = std::time::Instant::now();
        let m = ReachMap::build(&Chain::tm5_700(), &ReachSettings::default()).unwrap();
        let reached = m.values.iter().filter(|v| **v as f64 >= m.settings.min_manipulability).count();
        eprintln!(
            "reach map: {} nodes ({} × {} positions × {} × {} facings), {} reached, built in {:.1} s",
            m.len(), m.nr, m.nz, m.ntheta, m.nphi, reached, t0.elapsed().as_secs_f64()
        );
        m
    })
}

fn unit(rng: &mut ChaCha8Rng) -> Vector3 {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.norm() > 0.1 && v.norm() <= 1.0 {
            return v.normalize();
        }
    }
}

/// Queries: half at poses the arm takes (FK from random in-limit joints),
/// half uniform around the base.
fn queries(n: usize, seed: u64) -> Vec<Facing> {
    let chain = Chain::tm5_700();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            if k % 2 == 0 {
                let q: [f64; 6] = std::array::from_fn(|i| {
                    rng.random_range(chain.joints[i].lower_rad..chain.joints[i].upper_rad)
                });
                chain.facing_of(&q).unwrap()
            } else {
                Facing {
                    position_m: Vector3::new(
                        rng.random_range(-0.9..0.9),
                        rng.random_range(-0.9..0.9),
                        rng.random_range(-0.75..1.05),
                    ),
                    facing: unit(&mut rng),
                }
            }
        })
        .collect()
}

/// The best manipulability at a facing by a thorough search, apart from the
/// map's own edge rule (`direct_best`: 24 seeds): 64 other seeds, 200
/// iterations each, up to 16 branches.
fn thorough_best(chain: &Chain, f: &Facing) -> f64 {
    let s = IkSettings {
        seeds: 64,
        max_iterations: 200,
        seed: 7,
        max_solutions: 16,
        ..IkSettings::default()
    };
    chain
        .ik_facing(f, &[], &s)
        .ok()
        .and_then(|sols| {
            sols.iter()
                .map(|q| chain.manipulability(q).unwrap_or(0.0))
                .reduce(f64::max)
        })
        .unwrap_or(0.0)
}

#[test]
fn map_agrees_with_direct_ik_on_random_queries() {
    let chain = Chain::tm5_700();
    let map = map();
    let thr = map.settings.min_manipulability;
    let qs = queries(6_000, 5);
    let (mut raw_wrong, mut settled_wrong, mut edges, mut reached) = (0, 0, 0, 0);
    let (mut decided_wrong, mut default_wrong) = (0, 0);
    let mut by_kind = [[0usize; 2]; 2];
    for (k, f) in qs.iter().enumerate() {
        let truth = thorough_best(&chain, f) >= thr;
        let (value, answer) = map.lookup(f);
        let raw = value >= thr;
        let settled = map.reachable(&chain, f);
        reached += truth as usize;
        edges += (answer == ReachAnswer::Edge) as usize;
        raw_wrong += (raw != truth) as usize;
        settled_wrong += (settled != truth) as usize;
        // where the map decides alone (no IK), and the map's own IK rule
        if answer != ReachAnswer::Edge {
            decided_wrong += (raw != truth) as usize;
        }
        default_wrong += ((direct_best(&chain, f) >= thr) != truth) as usize;
        by_kind[k % 2][0] += (raw != truth) as usize;
        by_kind[k % 2][1] += 1;
    }
    let n = qs.len() as f64;
    eprintln!(
        "reach map vs IK on {} queries ({reached} reachable): interpolated {:.2} % wrong (arm poses {:.2} %, uniform {:.2} %), {:.1} % at an edge, settled {:.2} % wrong",
        qs.len(),
        100.0 * raw_wrong as f64 / n,
        100.0 * by_kind[0][0] as f64 / by_kind[0][1] as f64,
        100.0 * by_kind[1][0] as f64 / by_kind[1][1] as f64,
        100.0 * edges as f64 / n,
        100.0 * settled_wrong as f64 / n,
    );
    eprintln!(
        "  wrong where the map decides alone: {decided_wrong} of {}; the 24-seed IK rule against the thorough search: {default_wrong}",
        qs.len() - edges
    );
    // the settled answer against a thorough IK search; the interpolation
    // alone is off at the reach's hard edges (joint limits), by a few per cent
    assert!((settled_wrong as f64) < 0.01 * n);
    assert!((decided_wrong as f64) < 0.01 * (n - edges as f64));
    assert!((raw_wrong as f64) < 0.05 * n);
    assert!((edges as f64) < 0.4 * n);
    assert!(reached > qs.len() / 4 && reached < 3 * qs.len() / 4);
}

fn coarse() -> ReachSettings {
    ReachSettings {
        cell_m: 0.2,
        direction_step_deg: 45.0,
        ..ReachSettings::default()
    }
}

#[test]
fn the_cache_returns_the_same_map_and_survives_a_bad_file() {
    let chain = Chain::tm5_700();
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("reach-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (built, cached) = ReachMap::load_or_build(&chain, &coarse(), &dir).unwrap();
    assert!(!cached);
    let (loaded, cached) = ReachMap::load_or_build(&chain, &coarse(), &dir).unwrap();
    assert!(cached);
    assert_eq!(built, loaded);
    // the map is deterministic: a rebuild gives the same bytes
    assert_eq!(built, ReachMap::build(&chain, &coarse()).unwrap());
    // a corrupt cache file is rebuilt, not trusted
    for entry in std::fs::read_dir(&dir).unwrap() {
        std::fs::write(entry.unwrap().path(), "{ not json").unwrap();
    }
    let (again, cached) = ReachMap::load_or_build(&chain, &coarse(), &dir).unwrap();
    assert!(!cached);
    assert_eq!(again, built);
    // another tool is another map
    let mut longer = chain.clone();
    longer.flange_from_head = uvbot_core::Isometry3::translation(0.0, 0.0, 0.2);
    let (other, cached) = ReachMap::load_or_build(&longer, &coarse(), &dir).unwrap();
    assert!(!cached);
    assert_ne!(other.chain_key, built.chain_key);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_settings_and_chains_are_refused() {
    let chain = Chain::tm5_700();
    for s in [
        ReachSettings {
            cell_m: 0.0,
            ..coarse()
        },
        ReachSettings {
            cell_m: f64::NAN,
            ..coarse()
        },
        ReachSettings {
            direction_step_deg: 0.0,
            ..coarse()
        },
        ReachSettings {
            min_manipulability: -1.0,
            ..coarse()
        },
    ] {
        let e = ReachMap::build(&chain, &s).unwrap_err();
        assert!(e.to_string().contains("reach map settings"), "{e}");
    }
    let mut bad = chain.clone();
    bad.joints[2].lower_rad = 3.0;
    assert!(ReachMap::build(&bad, &coarse()).is_err());
}

#[test]
fn facing_ik_refuses_nan_and_finds_nothing_out_of_reach() {
    let chain = Chain::tm5_700();
    let s = uvbot_kinematics::IkSettings::default();
    let nan = Facing {
        position_m: Vector3::new(f64::NAN, 0.0, 0.5),
        facing: Vector3::z(),
    };
    assert!(chain.ik_facing(&nan, &[], &s).is_err());
    let zero = Facing {
        position_m: Vector3::new(0.3, 0.0, 0.5),
        facing: Vector3::zeros(),
    };
    assert!(chain.ik_facing(&zero, &[], &s).is_err());
    let far = Facing {
        position_m: Vector3::new(2.0, 0.0, 0.5),
        facing: Vector3::x(),
    };
    assert!(chain.ik_facing(&far, &[], &s).unwrap().is_empty());
    let map = map();
    assert_eq!(map.lookup(&far).1, ReachAnswer::Unreachable);
    assert!(!map.reachable(&chain, &far));
}
