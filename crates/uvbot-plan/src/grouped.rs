//! The LP with its columns tied in groups (Armbot-F: one head speed per
//! object, [`solve_grouped`]).

use uvbot_dose::DoseMatrix;
use uvbot_optimize::{DwellProblem, DwellSolution, LpSettings};

use crate::PlanError;

/// Solves the LP with the columns tied in groups: column `j` dwells
/// `weight_j · s_g` for its group's one variable `s_g` (for arm segments:
/// seconds per metre, i.e. one head speed per object). The expanded
/// solution is verified on the full problem. `observe` hears the solve's
/// rounds and iterations ([`uvbot_optimize::solve_observed`]); constraint
/// generation starts from `first_rows` when given ([`uvbot_optimize::solve_from`]).
pub fn solve_grouped(
    problem: &DwellProblem,
    groups: &[(usize, f64)],
    lp: &LpSettings,
    observe: &(dyn Fn(&uvbot_optimize::LpEvent) + Sync),
    first_rows: &[usize],
) -> Result<DwellSolution, PlanError> {
    let t = Tied::new(problem, groups);
    let grouped = t.matrix(problem.matrix);
    let sub = DwellProblem {
        matrix: &grouped,
        target_j_per_m2: problem.target_j_per_m2,
        lower_bound_s: &t.lb,
        upper_bound_s: &t.ub,
        cost: &t.cost,
        couplings: &t.couplings,
        shortfall_price: problem.shortfall_price,
    };
    let mut sol = uvbot_optimize::solve_from(&sub, lp, observe, first_rows)?;
    let dwell_s: Vec<f64> = groups
        .iter()
        .enumerate()
        .map(|(j, &(_, w))| {
            // clamp the rounding of w·s back into the column's own bounds
            (w * sol.dwell_s[t.g_of[j]]).clamp(problem.lower_bound_s[j], problem.upper_bound_s[j])
        })
        .collect();
    if sol.status == uvbot_optimize::DwellStatus::Optimal {
        sol.verification = {
            let skipped: Vec<usize> = sol
                .unreachable_rows
                .iter()
                .chain(&sol.short_rows)
                .copied()
                .collect();
            uvbot_optimize::verify(problem, &dwell_s, &skipped, lp.verify_rel_tol)?
        };
    }
    sol.total_s = dwell_s
        .iter()
        .enumerate()
        .map(|(j, x)| problem.cost_of(j) * x)
        .sum();
    sol.dwell_s = dwell_s;
    Ok(sol)
}

/// The LP in the group variables: each column's group, and the groups'
/// bounds, costs and couplings.
struct Tied<'a> {
    groups: &'a [(usize, f64)],
    /// Each column's group (index into the sorted group ids).
    g_of: Vec<usize>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    cost: Vec<f64>,
    couplings: Vec<uvbot_optimize::Coupling>,
}

impl<'a> Tied<'a> {
    fn new(problem: &DwellProblem, groups: &'a [(usize, f64)]) -> Tied<'a> {
        let mut ids: Vec<usize> = groups.iter().map(|g| g.0).collect();
        ids.sort_unstable();
        ids.dedup();
        let index = |g: usize| ids.partition_point(|&x| x < g);
        let g_of: Vec<usize> = groups.iter().map(|g| index(g.0)).collect();
        let n = ids.len();
        let mut t = Tied {
            groups,
            g_of,
            lb: vec![0.0f64; n],
            ub: vec![f64::INFINITY; n],
            cost: vec![0.0f64; n],
            couplings: Vec::new(),
        };
        for (j, &(_, w)) in groups.iter().enumerate() {
            let g = t.g_of[j];
            t.lb[g] = t.lb[g].max(problem.lower_bound_s[j] / w);
            t.ub[g] = t.ub[g].min(problem.upper_bound_s[j] / w);
        }
        t.tie_couplings(problem);
        for g in 0..n {
            t.ub[g] = t.ub[g].max(t.lb[g]);
        }
        for (j, &(_, w)) in groups.iter().enumerate() {
            // a group's cost per unit of its variable
            t.cost[t.g_of[j]] += problem.cost_of(j) * w;
        }
        t
    }

    /// The couplings in the group variables: total group ≥ Σ (Σ w_j) ·
    /// part group; the bounds moved to keep them feasible.
    fn tie_couplings(&mut self, problem: &DwellProblem) {
        let groups = self.groups;
        for c in problem.couplings {
            let gt = self.g_of[c.total];
            let wt = groups[c.total].1;
            let mut parts: Vec<(usize, f64)> = Vec::new();
            for &(j, w) in &c.parts {
                let (g, coeff) = (self.g_of[j], w * groups[j].1 / wt);
                match parts.iter_mut().find(|p| p.0 == g) {
                    Some(p) => p.1 += coeff,
                    None => parts.push((g, coeff)),
                }
            }
            // the tied parts may need more than the parts' own lower bounds
            let at_lb: f64 = parts.iter().map(|&(g, w)| w * self.lb[g]).sum();
            self.lb[gt] = self.lb[gt].max(at_lb);
            let cap_s = c.cap_s.map(|m| m / wt);
            if let Some(m) = cap_s {
                // the tied parts' upper bounds are lower than their columns':
                // the stop's own upper bound comes down to keep the cap feasible
                let at_ub: f64 = parts.iter().map(|&(g, w)| w * self.ub[g]).sum();
                self.ub[gt] = self.ub[gt].min(at_ub + m);
            }
            self.couplings.push(uvbot_optimize::Coupling {
                total: gt,
                parts,
                cap_s,
            });
        }
    }

    /// The dose matrix in the group variables: each row's entries summed
    /// per group, weighted.
    fn matrix(&self, m: &DoseMatrix) -> DoseMatrix {
        let n = self.lb.len();
        let mut grouped = DoseMatrix {
            rows: m.rows,
            cols: n,
            row_start: vec![0],
            col: Vec::new(),
            value_w_per_m2: Vec::new(),
            drop_below_w_per_m2: m.drop_below_w_per_m2.clone(),
        };
        let mut acc = vec![0.0f64; n];
        let mut touched: Vec<usize> = Vec::new();
        for i in 0..m.rows {
            for (j, v) in m.row(i) {
                let g = self.g_of[j];
                if acc[g] == 0.0 {
                    touched.push(g);
                }
                acc[g] += v * self.groups[j].1;
            }
            touched.sort_unstable();
            for &g in &touched {
                grouped.col.push(g as u32);
                grouped.value_w_per_m2.push(acc[g]);
                acc[g] = 0.0;
            }
            touched.clear();
            grouped.row_start.push(grouped.col.len());
        }
        grouped
    }
}
