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
    let m = problem.matrix;
    let mut ids: Vec<usize> = groups.iter().map(|g| g.0).collect();
    ids.sort_unstable();
    ids.dedup();
    let index = |g: usize| ids.partition_point(|&x| x < g);
    let g_of: Vec<usize> = groups.iter().map(|g| index(g.0)).collect();
    let n = ids.len();
    let mut lb = vec![0.0f64; n];
    let mut ub = vec![f64::INFINITY; n];
    for (j, &(_, w)) in groups.iter().enumerate() {
        let g = g_of[j];
        lb[g] = lb[g].max(problem.lower_bound_s[j] / w);
        ub[g] = ub[g].min(problem.upper_bound_s[j] / w);
    }
    // couplings in the group variables: total group ≥ Σ (Σ w_j) · part group
    let mut couplings = Vec::new();
    for c in problem.couplings {
        let gt = g_of[c.total];
        let wt = groups[c.total].1;
        let mut parts: Vec<(usize, f64)> = Vec::new();
        for &(j, w) in &c.parts {
            let (g, coeff) = (g_of[j], w * groups[j].1 / wt);
            match parts.iter_mut().find(|p| p.0 == g) {
                Some(p) => p.1 += coeff,
                None => parts.push((g, coeff)),
            }
        }
        // the tied parts may need more than the parts' own lower bounds
        let at_lb: f64 = parts.iter().map(|&(g, w)| w * lb[g]).sum();
        lb[gt] = lb[gt].max(at_lb);
        let cap_s = c.cap_s.map(|m| m / wt);
        if let Some(m) = cap_s {
            // the tied parts' upper bounds are lower than their columns':
            // the stop's own upper bound comes down to keep the cap feasible
            let at_ub: f64 = parts.iter().map(|&(g, w)| w * ub[g]).sum();
            ub[gt] = ub[gt].min(at_ub + m);
        }
        couplings.push(uvbot_optimize::Coupling {
            total: gt,
            parts,
            cap_s,
        });
    }
    for g in 0..n {
        ub[g] = ub[g].max(lb[g]);
    }
    let mut cost = vec![0.0f64; n];
    for (j, &(_, w)) in groups.iter().enumerate() {
        // a group's cost per unit of its variable
        cost[g_of[j]] += problem.cost_of(j) * w;
    }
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
            let g = g_of[j];
            if acc[g] == 0.0 {
                touched.push(g);
            }
            acc[g] += v * groups[j].1;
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
    let sub = DwellProblem {
        matrix: &grouped,
        target_j_per_m2: problem.target_j_per_m2,
        lower_bound_s: &lb,
        upper_bound_s: &ub,
        cost: &cost,
        couplings: &couplings,
        shortfall_price: problem.shortfall_price,
    };
    let mut sol = uvbot_optimize::solve_from(&sub, lp, observe, first_rows)?;
    let dwell_s: Vec<f64> = groups
        .iter()
        .enumerate()
        .map(|(j, &(_, w))| {
            // clamp the rounding of w·s back into the column's own bounds
            (w * sol.dwell_s[g_of[j]]).clamp(problem.lower_bound_s[j], problem.upper_bound_s[j])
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
