//! The rows of constraint generation: which are unreachable and which
//! active, the first working set, the rows a solution leaves short, and the
//! last LP's solution made exact.

use uvbot_dose::DoseMatrix;

use crate::{DwellProblem, DwellStatus, LpSettings, SHORT_REL};

/// The rows no column can bring to target (even at every upper bound, or
/// with no entry at all), and the rest that the lower bounds leave short,
/// each with its residual need `b − A·lb`, J/m².
pub(crate) fn classify_rows(problem: &DwellProblem) -> (Vec<usize>, Vec<(usize, f64)>) {
    let m = problem.matrix;
    let at_lb = m.mul(problem.lower_bound_s);
    let at_ub = m.mul(problem.upper_bound_s);
    let mut unreachable_rows = Vec::new();
    let mut active: Vec<(usize, f64)> = Vec::new();
    for i in 0..m.rows {
        let target = problem.target_j_per_m2[i];
        let need = target - at_lb[i];
        if at_ub[i].partial_cmp(&(target * (1.0 - 1e-9))) == Some(std::cmp::Ordering::Less)
            || (target > 0.0 && m.row_start[i] == m.row_start[i + 1])
        {
            unreachable_rows.push(i);
        } else if need > 0.0 {
            active.push((i, need));
        }
    }
    (unreachable_rows, active)
}

/// Every active row outside the working set that `y` leaves short:
/// (index into `active`, the share of its need missing).
pub(crate) fn violated_rows(
    m: &DoseMatrix,
    active: &[(usize, f64)],
    in_working: &[bool],
    y: &[f64],
) -> Vec<(usize, f64)> {
    active
        .iter()
        .enumerate()
        .filter(|(k, _)| !in_working[*k])
        .filter_map(|(k, &(i, need))| {
            let got: f64 = m.row(i).map(|(j, v)| v * y[j]).sum();
            (got < need * (1.0 - 1e-9)).then(|| (k, 1.0 - got / need))
        })
        .collect()
}

/// The last LP's `y` made exact: interior-point solutions sit inside
/// tolerance, not on the boundary, so `y` is clipped at zero, then (when
/// optimal) scaled up by the largest shortfall (a factor 1 + O(1e-8)) so
/// that every row is met exactly, and each covering column rises to cover
/// its parts. Returns which rows stay short: the soft rows the LP left
/// short by more than their tolerance.
pub(crate) fn finish_dwell(
    problem: &DwellProblem,
    active: &[(usize, f64)],
    shortfall: &[(usize, f64)],
    room: &[f64],
    status: &DwellStatus,
    y: &mut [f64],
) -> Vec<bool> {
    let m = problem.matrix;
    let lb = problem.lower_bound_s;
    for v in y.iter_mut() {
        *v = v.max(0.0);
    }
    let mut is_short = vec![false; m.rows];
    let mut need_of = vec![0.0; m.rows];
    for &(i, need) in active {
        need_of[i] = need;
    }
    for &(i, u) in shortfall {
        if u > SHORT_REL * need_of[i] {
            is_short[i] = true;
        }
    }
    if *status != DwellStatus::Optimal {
        return is_short;
    }
    let mut scale = 1.0f64;
    for &(i, need) in active.iter().filter(|a| !is_short[a.0]) {
        let got: f64 = m.row(i).map(|(j, v)| v * y[j]).sum();
        if got > 0.0 {
            scale = scale.max(need / got);
        }
    }
    for (v, r) in y.iter_mut().zip(room) {
        *v = (*v * scale).min(*r);
    }
    // a covering column rises to cover its parts exactly (more dose,
    // never less; its bounds cover its parts' by the input check)
    for c in problem.couplings {
        let need: f64 = c
            .parts
            .iter()
            .map(|&(j, w)| w * (lb[j] + y[j]))
            .sum::<f64>()
            - lb[c.total];
        y[c.total] = y[c.total].max(need).min(room[c.total]);
        if let Some(cap) = c.cap_s {
            y[c.total] = y[c.total].min(need + cap).max(0.0);
        }
    }
    is_short
}

/// The first working set of constraint generation (indices into
/// `active`): the `initial_rows` hardest rows (largest need per unit of
/// the row's total irradiance), and the hardest `spread_share` of the
/// rows that are each the hardest whose best column is that column.
pub(crate) fn first_working_set(
    m: &DoseMatrix,
    active: &[(usize, f64)],
    settings: &LpSettings,
) -> Vec<usize> {
    let mut order: Vec<(usize, f64)> = active
        .iter()
        .enumerate()
        .map(|(k, &(i, need))| (k, need / m.row(i).map(|(_, v)| v).sum::<f64>()))
        .collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let k0 = settings.initial_rows.min(order.len());
    let mut w: Vec<usize> = order[..k0].iter().map(|&(k, _)| k).collect();
    // hardest first, so the first row met for a column is its hardest
    let mut taken = vec![false; m.cols];
    let mut spread = Vec::new();
    for &(k, _) in &order {
        let best = m
            .row(active[k].0)
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
        if let Some((j, _)) = best {
            if !taken[j] {
                taken[j] = true;
                spread.push(k);
            }
        }
    }
    let keep = (spread.len() as f64 * settings.spread_share.clamp(0.0, 1.0)).round() as usize;
    w.extend(&spread[..keep]);
    w.sort_unstable();
    w.dedup();
    w
}
