//! The order of the stops: a closed tour from node 0 (the start, the door)
//! through every other node and back, on a matrix of travel costs (A* path
//! costs between stops; need not be symmetric).
//!
//! Exact by Held–Karp dynamic programming up to [`TourSettings::exact_max_stops`]
//! stops (O(2ⁿ·n²)); beyond, nearest neighbour followed by 2-opt and Or-opt
//! moves until no move improves the tour (first improvement, deterministic).

use serde::Serialize;

/// Settings of the tour solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TourSettings {
    /// Largest number of stops (not counting the start) solved exactly. Default 12.
    pub exact_max_stops: usize,
}

impl Default for TourSettings {
    fn default() -> Self {
        TourSettings {
            exact_max_stops: 12,
        }
    }
}

/// A tour.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tour {
    /// Nodes in visiting order, starting with 0 (the return to 0 implied).
    pub order: Vec<usize>,
    /// Σ cost of its legs, including the return.
    pub cost: f64,
    /// Whether it is provably optimal (solved by DP).
    pub exact: bool,
}

/// Cost of a closed tour.
pub fn tour_cost(cost: &[Vec<f64>], order: &[usize]) -> f64 {
    if order.len() < 2 {
        return 0.0;
    }
    order.windows(2).map(|w| cost[w[0]][w[1]]).sum::<f64>() + cost[order[order.len() - 1]][order[0]]
}

/// Solves the tour over the square cost matrix `cost` (node 0 the start).
/// An infinite cost is allowed (a leg with no path); the tour then avoids it
/// where it can.
pub fn solve(cost: &[Vec<f64>], settings: &TourSettings) -> Tour {
    let n = cost.len();
    if n <= 2 {
        let order: Vec<usize> = (0..n).collect();
        return Tour {
            cost: tour_cost(cost, &order),
            order,
            exact: true,
        };
    }
    if n - 1 <= settings.exact_max_stops {
        held_karp(cost)
    } else {
        let mut order = nearest_neighbour(cost);
        let _local_optimum = improve(cost, &mut order);
        Tour {
            cost: tour_cost(cost, &order),
            order,
            exact: false,
        }
    }
}

/// Held–Karp over the `n − 1` stops.
pub fn held_karp(cost: &[Vec<f64>]) -> Tour {
    let n = cost.len();
    let m = n - 1; // stops 1..n → bits 0..m
    let full = 1usize << m;
    let mut dp = vec![f64::INFINITY; full * m];
    let mut from = vec![u8::MAX; full * m];
    for k in 0..m {
        dp[(1 << k) * m + k] = cost[0][k + 1];
    }
    for set in 1..full {
        for last in 0..m {
            if set & (1 << last) == 0 {
                continue;
            }
            let here = dp[set * m + last];
            if !here.is_finite() {
                continue;
            }
            for next in 0..m {
                if set & (1 << next) != 0 {
                    continue;
                }
                let s2 = set | (1 << next);
                let c = here + cost[last + 1][next + 1];
                if c < dp[s2 * m + next] {
                    dp[s2 * m + next] = c;
                    from[s2 * m + next] = last as u8;
                }
            }
        }
    }
    let all = full - 1;
    let (mut last, mut best) = (0, f64::INFINITY);
    for k in 0..m {
        let c = dp[all * m + k] + cost[k + 1][0];
        if c < best {
            best = c;
            last = k;
        }
    }
    if !best.is_finite() {
        // some stop has no finite way in or out: fall back to the heuristic
        let mut order = nearest_neighbour(cost);
        improve(cost, &mut order);
        return Tour {
            cost: tour_cost(cost, &order),
            order,
            exact: false,
        };
    }
    let mut order = Vec::with_capacity(n);
    let mut set = all;
    let mut k = last;
    loop {
        order.push(k + 1);
        let p = from[set * m + k];
        set &= !(1 << k);
        if p == u8::MAX {
            break;
        }
        k = p as usize;
    }
    order.push(0);
    order.reverse();
    Tour {
        cost: best,
        order,
        exact: true,
    }
}

fn nearest_neighbour(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    let mut seen = vec![false; n];
    let mut order = vec![0];
    seen[0] = true;
    for _ in 1..n {
        let last = order[order.len() - 1];
        let mut best = None;
        for (k, &c) in cost[last].iter().enumerate() {
            if !seen[k] && best.is_none_or(|(_, b)| c < b) {
                best = Some((k, c));
            }
        }
        if let Some((k, _)) = best {
            seen[k] = true;
            order.push(k);
        }
    }
    order
}

/// Work bound of [`improve`]: tour evaluations × nodes (each evaluation
/// sums the tour's legs). Past it the best tour so far is kept; ≈ 1 s here.
pub const IMPROVE_WORK_LIMIT: u64 = 400_000_000;

/// 2-opt (segment reversal) and Or-opt (moving runs of 1–3 nodes) until no
/// move improves by more than 1e-12 relative, or [`IMPROVE_WORK_LIMIT`] is
/// spent; the start stays first. Deterministic either way. Returns whether
/// it stopped at a local optimum (`false`: at the work limit).
pub fn improve(cost: &[Vec<f64>], order: &mut Vec<usize>) -> bool {
    let n = order.len();
    if n < 4 {
        return true;
    }
    let mut current = tour_cost(cost, order);
    let work = std::cell::Cell::new(0u64);
    let tour_cost = |cost: &[Vec<f64>], cand: &[usize]| {
        work.set(work.get() + n as u64);
        tour_cost(cost, cand)
    };
    loop {
        let mut improved = false;
        // 2-opt: reverse order[i..=j]
        'two: for i in 1..n - 1 {
            for j in i + 1..n {
                let mut cand = order.clone();
                cand[i..=j].reverse();
                let c = tour_cost(cost, &cand);
                if c < current - 1e-12 * current.abs().max(1.0) {
                    *order = cand;
                    current = c;
                    improved = true;
                    break 'two;
                }
            }
        }
        if !improved {
            // Or-opt: move a run of 1..=3 nodes elsewhere
            'or: for len in 1..=3usize {
                for i in 1..n {
                    if i + len > n {
                        break;
                    }
                    let run: Vec<usize> = order[i..i + len].to_vec();
                    let mut rest: Vec<usize> = order[..i].to_vec();
                    rest.extend_from_slice(&order[i + len..]);
                    for pos in 1..=rest.len() {
                        if pos == i {
                            continue;
                        }
                        for rev in [false, true] {
                            let mut cand = rest[..pos].to_vec();
                            if rev {
                                cand.extend(run.iter().rev());
                            } else {
                                cand.extend_from_slice(&run);
                            }
                            cand.extend_from_slice(&rest[pos..]);
                            let c = tour_cost(cost, &cand);
                            if c < current - 1e-12 * current.abs().max(1.0) {
                                *order = cand;
                                current = c;
                                improved = true;
                                break 'or;
                            }
                        }
                    }
                }
            }
        }
        if !improved {
            return true;
        }
        if work.get() > IMPROVE_WORK_LIMIT {
            return false;
        }
    }
}
