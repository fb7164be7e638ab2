//! The log-odds grid against independent computations: its exact ray walk
//! against exact clipping of the segment by every cell, and its cell updates against the
//! closed form of the log-odds sum with clamping.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeSet;

use rand::{Rng, SeedableRng};
use uvbot_map::{LogOddsGrid, LogOddsSettings, Occupancy};

fn grid() -> LogOddsGrid {
    LogOddsGrid::covering([-1.0, -2.0], [4.0, 3.0], 0.1, LogOddsSettings::default())
}

/// Length of the part of segment `a`–`b` inside the square `[lo, lo + r]²`
/// (Liang–Barsky clipping), m; negative when it misses.
fn clipped_length(a: [f64; 2], b: [f64; 2], lo: [f64; 2], r: f64) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        for (p, q) in [(-d[k], a[k] - lo[k]), (d[k], lo[k] + r - a[k])] {
            if p == 0.0 {
                if q < 0.0 {
                    return -1.0;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
    }
    (t1 - t0) * d[0].hypot(d[1])
}

/// Cells the segment passes through for a positive length (must be walked)
/// and cells it touches at all (may be walked).
fn crossed(g: &LogOddsGrid, a: [f64; 2], b: [f64; 2]) -> (BTreeSet<usize>, BTreeSet<usize>) {
    let (mut must, mut may) = (BTreeSet::new(), BTreeSet::new());
    for j in 0..g.height {
        for i in 0..g.width {
            let lo = [
                g.origin_m[0] + i as f64 * g.resolution_m,
                g.origin_m[1] + j as f64 * g.resolution_m,
            ];
            let len = clipped_length(a, b, lo, g.resolution_m);
            if len > 1e-9 {
                must.insert(j * g.width + i);
            }
            if len >= -1e-9 {
                may.insert(j * g.width + i);
            }
        }
    }
    (must, may)
}

#[test]
fn the_ray_walk_visits_exactly_the_cells_the_segment_crosses() {
    let g = grid();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut exact = 0;
    for _ in 0..500 {
        // some segments start or end off the grid
        let mut p = || [rng.random_range(-2.0..5.0), rng.random_range(-3.0..4.0)];
        let (a, b) = (p(), p());
        let mut walked = Vec::new();
        g.walk(a, b, |k| walked.push(k));
        let set: BTreeSet<usize> = walked.iter().copied().collect();
        assert_eq!(set.len(), walked.len(), "a cell visited twice");
        // consecutive on-grid cells share an edge (4-connected walk)
        for w in walked.windows(2) {
            let (i0, j0) = ((w[0] % g.width) as i64, (w[0] / g.width) as i64);
            let (i1, j1) = ((w[1] % g.width) as i64, (w[1] / g.width) as i64);
            assert_eq!((i1 - i0).abs() + (j1 - j0).abs(), 1, "{a:?} → {b:?}");
        }
        let (must, may) = crossed(&g, a, b);
        assert!(
            must.is_subset(&set),
            "{a:?} → {b:?}: a crossed cell not walked"
        );
        assert!(
            set.is_subset(&may),
            "{a:?} → {b:?}: a walked cell not touched"
        );
        exact += usize::from(set == must);
    }
    assert!(
        exact >= 490,
        "only {exact} of 500 walks are exactly the crossed cells"
    );
}

#[test]
fn cells_follow_the_clamped_log_odds_sum() {
    let s = LogOddsSettings::default();
    let logit = |p: f64| (p / (1.0 - p)).ln();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let mut g = grid();
        // a ray from the left edge to cell (30, 20)'s centre, hit or not
        let target = [g.origin_m[0] + 3.05, g.origin_m[1] + 2.05];
        let mut l: f64 = 0.0;
        let mut l_pass: f64 = 0.0;
        for _ in 0..rng.random_range(1..40) {
            let hit = rng.random::<f64>() < 0.6;
            g.insert_ray([g.origin_m[0] + 0.05, target[1]], target, hit);
            let [lo, hi] = s.clamp.map(logit);
            l = (l + logit(if hit { s.p_hit } else { s.p_miss })).clamp(lo, hi);
            l_pass = (l_pass + logit(s.p_miss)).clamp(lo, hi);
        }
        let p = 1.0 - 1.0 / (1.0 + l.exp());
        assert!((g.probability(30, 20) - p).abs() < 1e-6);
        let p_pass = 1.0 - 1.0 / (1.0 + l_pass.exp());
        assert!((g.probability(10, 20) - p_pass).abs() < 1e-6);
        let m = g.to_map();
        let want = if p > s.occupied_thresh {
            Occupancy::Occupied
        } else if p < s.free_thresh {
            Occupancy::Free
        } else {
            Occupancy::Unknown
        };
        assert_eq!(m.get(30, 20), want);
        // off the ray: never observed, unknown
        assert_eq!(m.get(30, 40), Occupancy::Unknown);
    }
}
