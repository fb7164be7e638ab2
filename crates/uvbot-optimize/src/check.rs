//! The checks around a solve: the problem's data before it (sizes, values,
//! couplings and their caps consistent with the bounds), and the independent
//! verification of a dwell vector after it.

use crate::{DwellProblem, OptimizeError, Verification};

/// Checks the problem's data before a solve: sizes, values, couplings.
pub(crate) fn check(problem: &DwellProblem) -> Result<(), OptimizeError> {
    check_rows(problem)?;
    check_columns(problem)?;
    let m = problem.matrix;
    if let Some(v) = m
        .value_w_per_m2
        .iter()
        .find(|v| !(v.is_finite() && **v >= 0.0))
    {
        return Err(OptimizeError::Malformed(format!("matrix entry {v}")));
    }
    check_couplings(problem)
}

/// One target per row, each finite and ≥ 0; shortfall prices, if any, one
/// per row and > 0.
fn check_rows(problem: &DwellProblem) -> Result<(), OptimizeError> {
    let m = problem.matrix;
    if problem.target_j_per_m2.len() != m.rows {
        return Err(OptimizeError::Malformed(format!(
            "{} targets for {} rows",
            problem.target_j_per_m2.len(),
            m.rows
        )));
    }
    if let Some((i, t)) = problem
        .target_j_per_m2
        .iter()
        .enumerate()
        .find(|(_, t)| !(t.is_finite() && **t >= 0.0))
    {
        return Err(OptimizeError::Malformed(format!(
            "target of row {i} is {t}"
        )));
    }
    if !problem.shortfall_price.is_empty() && problem.shortfall_price.len() != m.rows {
        return Err(OptimizeError::Malformed(format!(
            "{} shortfall prices for {} rows",
            problem.shortfall_price.len(),
            m.rows
        )));
    }
    if let Some((i, p)) = problem
        .shortfall_price
        .iter()
        .enumerate()
        .find(|(_, p)| p.is_nan() || **p <= 0.0)
    {
        return Err(OptimizeError::Malformed(format!(
            "shortfall price of row {i} is {p} (expected > 0, or ∞ for a hard target)"
        )));
    }
    Ok(())
}

/// Bounds and costs, one per column: lower bounds finite and ≥ 0, upper
/// bounds not below them, costs finite and ≥ 0.
fn check_columns(problem: &DwellProblem) -> Result<(), OptimizeError> {
    let m = problem.matrix;
    if problem.lower_bound_s.len() != m.cols {
        return Err(OptimizeError::Malformed(format!(
            "{} lower bounds for {} columns",
            problem.lower_bound_s.len(),
            m.cols
        )));
    }
    if let Some((j, t)) = problem
        .lower_bound_s
        .iter()
        .enumerate()
        .find(|(_, t)| !(t.is_finite() && **t >= 0.0))
    {
        return Err(OptimizeError::Malformed(format!(
            "lower bound of column {j} is {t}"
        )));
    }
    if problem.upper_bound_s.len() != m.cols {
        return Err(OptimizeError::Malformed(format!(
            "{} upper bounds for {} columns",
            problem.upper_bound_s.len(),
            m.cols
        )));
    }
    for (j, (lb, ub)) in problem
        .lower_bound_s
        .iter()
        .zip(problem.upper_bound_s)
        .enumerate()
    {
        if ub.is_nan() || ub < lb {
            return Err(OptimizeError::Malformed(format!(
                "column {j}: upper bound {ub} below lower bound {lb}"
            )));
        }
    }
    if !problem.cost.is_empty() && problem.cost.len() != m.cols {
        return Err(OptimizeError::Malformed(format!(
            "{} costs for {} columns",
            problem.cost.len(),
            m.cols
        )));
    }
    if let Some(c) = problem.cost.iter().find(|c| !(c.is_finite() && **c >= 0.0)) {
        return Err(OptimizeError::Malformed(format!("column cost {c}")));
    }
    Ok(())
}

/// Each coupling refers to real columns with good weights, and its
/// column's bounds (and cap) admit its parts' bounds.
fn check_couplings(problem: &DwellProblem) -> Result<(), OptimizeError> {
    let m = problem.matrix;
    let lb = problem.lower_bound_s;
    let ub = problem.upper_bound_s;
    for (k, c) in problem.couplings.iter().enumerate() {
        if c.total >= m.cols
            || c.parts
                .iter()
                .any(|&(j, w)| j >= m.cols || !(w.is_finite() && w >= 0.0))
        {
            return Err(OptimizeError::Malformed(format!(
                "coupling {k} refers to a missing column or has a bad weight"
            )));
        }
        let at = |b: &[f64]| c.parts.iter().map(|&(j, w)| w * b[j]).sum::<f64>();
        let tol = 1e-9 * (1.0 + at(lb).abs());
        if let Some(m) = c.cap_s {
            // both bound points stay feasible: the all-upper-bound point
            // keeps the unreachability test exact
            let ok_at = |b: &[f64]| b[c.total] <= (at(b) + m) * (1.0 + 1e-12) + tol;
            if !(m.is_finite() && m >= 0.0 && ok_at(lb) && ok_at(ub)) {
                return Err(OptimizeError::Malformed(format!(
                    "coupling {k}: cap {m} s does not admit column {}'s bounds [{}, {}] over its parts' [{}, {}]",
                    c.total,
                    lb[c.total],
                    ub[c.total],
                    at(lb),
                    at(ub)
                )));
            }
        }
        if lb[c.total] + tol < at(lb) || ub[c.total] * (1.0 + 1e-12) + tol < at(ub) {
            return Err(OptimizeError::Malformed(format!(
                "coupling {k}: column {}'s bounds [{}, {}] do not cover its parts' [{}, {}]",
                c.total,
                lb[c.total],
                ub[c.total],
                at(lb),
                at(ub)
            )));
        }
    }
    Ok(())
}

/// Independent check of a dwell vector: recomputes every dose from the
/// matrix and checks every target (except the listed unreachable rows) and
/// every lower bound to `rel_tol` relative.
pub fn verify(
    problem: &DwellProblem,
    dwell_s: &[f64],
    unreachable_rows: &[usize],
    rel_tol: f64,
) -> Result<Verification, OptimizeError> {
    verify_columns(problem, dwell_s, rel_tol)?;
    verify_couplings(problem, dwell_s, rel_tol)?;
    let (checked, min_slack) = verify_rows(problem, dwell_s, unreachable_rows, rel_tol)?;
    Ok(Verification {
        rows_checked: checked,
        min_relative_slack: min_slack,
        columns_checked: dwell_s.len(),
    })
}

/// Every dwell finite and within its bounds.
fn verify_columns(
    problem: &DwellProblem,
    dwell_s: &[f64],
    rel_tol: f64,
) -> Result<(), OptimizeError> {
    for (j, (&x, &lb)) in dwell_s.iter().zip(problem.lower_bound_s).enumerate() {
        if !x.is_finite() || x < lb * (1.0 - rel_tol) {
            return Err(OptimizeError::VerificationFailed {
                what: "column",
                index: j,
                got: x,
                needed: lb,
            });
        }
        let ub = problem.upper_bound_s[j];
        if x > ub * (1.0 + rel_tol) {
            return Err(OptimizeError::VerificationFailed {
                what: "column (upper bound)",
                index: j,
                got: ub,
                needed: x,
            });
        }
    }
    Ok(())
}

/// Every coupling's column covers its parts, within its cap.
fn verify_couplings(
    problem: &DwellProblem,
    dwell_s: &[f64],
    rel_tol: f64,
) -> Result<(), OptimizeError> {
    for (k, c) in problem.couplings.iter().enumerate() {
        let need: f64 = c.parts.iter().map(|&(j, w)| w * dwell_s[j]).sum();
        let got = dwell_s[c.total];
        if got < need * (1.0 - rel_tol) - 1e-12 {
            return Err(OptimizeError::VerificationFailed {
                what: "coupling",
                index: k,
                got,
                needed: need,
            });
        }
        if let Some(cap) = c.cap_s {
            if got > (need + cap) * (1.0 + rel_tol) + 1e-9 {
                return Err(OptimizeError::VerificationFailed {
                    what: "coupling cap",
                    index: k,
                    got: need + cap,
                    needed: got,
                });
            }
        }
    }
    Ok(())
}

/// Every row but the unreachable ones at its target, its dose recomputed
/// from the matrix; returns the rows checked and the least relative slack.
fn verify_rows(
    problem: &DwellProblem,
    dwell_s: &[f64],
    unreachable_rows: &[usize],
    rel_tol: f64,
) -> Result<(usize, f64), OptimizeError> {
    let m = problem.matrix;
    let mut skip = vec![false; m.rows];
    for &i in unreachable_rows {
        skip[i] = true;
    }
    let mut min_slack = f64::INFINITY;
    let mut checked = 0;
    for (i, &skipped) in skip.iter().enumerate() {
        if skipped {
            continue;
        }
        let mut dose = 0.0;
        for k in m.row_start[i]..m.row_start[i + 1] {
            dose += m.value_w_per_m2[k] * dwell_s[m.col[k] as usize];
        }
        let target = problem.target_j_per_m2[i];
        checked += 1;
        if target > 0.0 {
            let slack = dose / target - 1.0;
            min_slack = min_slack.min(slack);
            if slack < -rel_tol {
                return Err(OptimizeError::VerificationFailed {
                    what: "row",
                    index: i,
                    got: dose,
                    needed: target,
                });
            }
        }
    }
    Ok((checked, min_slack))
}
