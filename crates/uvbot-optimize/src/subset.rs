//! One interior-point solve of a working set's LP (clarabel), for
//! [`crate::solve_from`]'s constraint generation.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

use crate::{DwellProblem, LpEvent, LpSettings, SolverStop};

/// Entries sorted by column, repeated columns summed.
fn merge_entries(mut entries: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    entries.sort_by_key(|e| e.0);
    let mut merged: Vec<(usize, f64)> = Vec::new();
    for (j, v) in entries {
        match merged.last_mut() {
            Some(last) if last.0 == j => last.1 += v,
            _ => merged.push((j, v)),
        }
    }
    merged
}

/// One working-set LP's answer ([`solve_subset`]).
pub(crate) struct SubsetSolution {
    /// The shifted dwell `y = Δt − lb`, s.
    pub(crate) y: Vec<f64>,
    /// The dual of each working-set dose row, s per J/m².
    pub(crate) duals: Vec<f64>,
    /// Each soft working-set row's shortfall: (row, J/m²).
    pub(crate) shortfall: Vec<(usize, f64)>,
    /// Interior-point iterations.
    pub(crate) iterations: u32,
}

/// Why [`solve_subset`] gave no solution.
pub(crate) enum Failure {
    /// The LP solved is primal infeasible.
    Infeasible,
    /// The solver stopped without a solution.
    Stopped(SolverStop),
    /// The solver rejected its setup (a bug or malformed input).
    Setup(String),
}

/// Clarabel's status, for one that is neither a solution nor primal
/// infeasibility.
fn stop_of(s: SolverStatus) -> SolverStop {
    match s {
        SolverStatus::DualInfeasible => SolverStop::DualInfeasible,
        SolverStatus::AlmostPrimalInfeasible => SolverStop::AlmostPrimalInfeasible,
        SolverStatus::AlmostDualInfeasible => SolverStop::AlmostDualInfeasible,
        SolverStatus::MaxIterations => SolverStop::MaxIterations,
        SolverStatus::MaxTime => SolverStop::MaxTime,
        SolverStatus::NumericalError => SolverStop::NumericalError,
        SolverStatus::InsufficientProgress => SolverStop::InsufficientProgress,
        SolverStatus::CallbackTerminated => SolverStop::CallbackTerminated,
        // the successes and primal infeasibility are handled before this
        SolverStatus::Unsolved
        | SolverStatus::Solved
        | SolverStatus::AlmostSolved
        | SolverStatus::PrimalInfeasible => SolverStop::Unsolved,
    }
}

/// What each round's LP is made of.
pub(crate) struct RoundLp<'a> {
    pub(crate) problem: &'a DwellProblem<'a>,
    /// The rows that can bind: (row, target), J/m².
    pub(crate) active: &'a [(usize, f64)],
    /// Each column's room above its lower bound, s.
    pub(crate) room: &'a [f64],
    pub(crate) settings: &'a LpSettings,
    pub(crate) observe: &'a (dyn Fn(&LpEvent) + Sync),
}

/// One clarabel solve of `min c·y  s.t.  A_W y ≥ b'_W, couplings, 0 ≤ y ≤ room`
/// on the working set `working` (indices into `lp.active`): its solution,
/// the duals of its dose rows, the shortfall of each soft row (row index,
/// J/m²) and its iterations. A soft row `r` of the working set has its own
/// variable `u_r ≥ 0` at its price: `A_r y + u_r ≥ b'_r`. Each iteration
/// is told to `observe`, as of round `round`.
pub(crate) fn solve_subset(
    lp: &RoundLp,
    working: &[usize],
    round: usize,
    observe: &(dyn Fn(&LpEvent) + Sync),
) -> Result<SubsetSolution, Failure> {
    let (problem, active) = (lp.problem, lp.active);
    let n = lp.room.len();
    let c = constraints(lp, working);
    let vars = n + c.soft.len();
    let p = CscMatrix::<f64>::zeros((vars, vars));
    let mut q: Vec<f64> = (0..n).map(|j| problem.cost_of(j)).collect();
    q.extend(
        c.soft
            .iter()
            .map(|&r| problem.price_of(active[working[r]].0)),
    );
    let cones = [NonnegativeConeT(c.b.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .direct_solve_method(lp.settings.kkt.name().to_owned())
        .time_limit(lp.settings.time_limit_s.unwrap_or(f64::INFINITY))
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .tol_feas(1e-9)
        .max_iter(200)
        .build()
        .map_err(|e| Failure::Setup(format!("{e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &c.a, &c.b, &cones, settings)
        .map_err(|e| Failure::Setup(format!("{e:?}")))?;
    solve_observed(&mut solver, round, observe);
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            let duals = solver.solution.z[..working.len()].to_vec();
            let short = c
                .soft
                .iter()
                .enumerate()
                .map(|(q, &r)| (active[working[r]].0, x[n + q].max(0.0)))
                .collect();
            Ok(SubsetSolution {
                y: x[..n].to_vec(),
                duals,
                shortfall: short,
                iterations: solver.solution.iterations,
            })
        }
        SolverStatus::PrimalInfeasible => Err(Failure::Infeasible),
        s => Err(Failure::Stopped(stop_of(s))),
    }
}

/// Runs `solver`, telling `observe` of each iteration: clarabel's callback
/// must be 'static, so it sends each iteration down a channel that a
/// scoped thread drains into `observe`.
fn solve_observed(
    solver: &mut DefaultSolver<f64>,
    round: usize,
    observe: &(dyn Fn(&LpEvent) + Sync),
) {
    let (sender, receiver) = std::sync::mpsc::channel::<LpEvent>();
    solver.set_termination_callback(move |info: &DefaultInfo<f64>| {
        let _ = sender.send(LpEvent::Iteration {
            round,
            iteration: info.iterations,
            cost_primal: info.cost_primal,
            gap_rel: info.gap_rel,
            res_primal: info.res_primal,
            res_dual: info.res_dual,
        });
        false
    });
    std::thread::scope(|scope| {
        scope.spawn(move || receiver.iter().for_each(|e| observe(&e)));
        solver.solve();
        // drops the sender: the draining thread ends
        solver.unset_termination_callback();
    });
}

/// The coupling rows as `(entries, need)`, each `entries · y ≥ need`: each
/// coupling `y_t − Σ w y_k ≥ Σ w lb_k − lb_t`, then each cap
/// `Σ w y_k − y_t ≥ lb_t − Σ w lb_k − M`.
fn coupling_rows(problem: &DwellProblem) -> Vec<(Vec<(usize, f64)>, f64)> {
    let lb = problem.lower_bound_s;
    let mut links: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    for c in problem.couplings {
        let mut entries: Vec<(usize, f64)> = vec![(c.total, 1.0)];
        entries.extend(c.parts.iter().map(|&(j, w)| (j, -w)));
        let need: f64 = c.parts.iter().map(|&(j, w)| w * lb[j]).sum::<f64>() - lb[c.total];
        links.push((merge_entries(entries), need));
    }
    for c in problem.couplings {
        if let Some(cap) = c.cap_s {
            let mut entries: Vec<(usize, f64)> = vec![(c.total, -1.0)];
            entries.extend(c.parts.iter().map(|&(j, w)| (j, w)));
            let at_lb: f64 = c.parts.iter().map(|&(j, w)| w * lb[j]).sum();
            links.push((merge_entries(entries), lb[c.total] - at_lb - cap));
        }
    }
    links
}

/// A working set's constraints in clarabel's form `A x + s = b`, `s ≥ 0`.
struct Constraints {
    a: CscMatrix<f64>,
    b: Vec<f64>,
    /// The working set's soft rows (positions in it), one shortfall
    /// variable each after the dwell columns.
    soft: Vec<usize>,
}

/// The rows, in order: the working set's dose rows, the coupling rows
/// (link rows come right after the dose rows), `y ≥ 0`, `y ≤ room` where
/// the room is finite, `u ≥ 0`; the matrix `[−A_W; −C; −I; I_bounded]`
/// with the shortfall columns after, built column by column in CSC.
fn constraints(lp: &RoundLp, working: &[usize]) -> Constraints {
    let (problem, active, room) = (lp.problem, lp.active, lp.room);
    let n = room.len();
    let links = coupling_rows(problem);
    let rows = working.len() + links.len();
    let bounded: Vec<usize> = (0..n).filter(|&j| room[j].is_finite()).collect();
    let mut upper_row = vec![usize::MAX; n];
    for (k, &j) in bounded.iter().enumerate() {
        upper_row[j] = rows + n + k;
    }
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (r, &k) in working.iter().enumerate() {
        for (j, v) in problem.matrix.row(active[k].0) {
            cols[j].push((r, -v));
        }
    }
    for (q, (entries, _)) in links.iter().enumerate() {
        let r = working.len() + q;
        for &(j, v) in entries {
            cols[j].push((r, -v));
        }
    }
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for (j, c) in cols.iter().enumerate() {
        for &(r, v) in c {
            rowval.push(r);
            nzval.push(v);
        }
        rowval.push(rows + j);
        nzval.push(-1.0);
        if upper_row[j] != usize::MAX {
            rowval.push(upper_row[j]);
            nzval.push(1.0);
        }
        colptr.push(rowval.len());
    }
    // one shortfall variable per soft row: −u_r in its row, u_r ≥ 0
    let soft: Vec<usize> = (0..working.len())
        .filter(|&r| problem.price_of(active[working[r]].0).is_finite())
        .collect();
    let first_soft_row = rows + n + bounded.len();
    for (q, &r) in soft.iter().enumerate() {
        rowval.push(r);
        nzval.push(-1.0);
        rowval.push(first_soft_row + q);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    let total_rows = first_soft_row + soft.len();
    let a = CscMatrix::new(total_rows, n + soft.len(), colptr, rowval, nzval);
    let mut b: Vec<f64> = working.iter().map(|&k| -active[k].1).collect();
    b.extend(links.iter().map(|(_, need)| -need));
    b.extend(std::iter::repeat_n(0.0, n));
    b.extend(bounded.iter().map(|&j| room[j]));
    b.extend(std::iter::repeat_n(0.0, soft.len()));
    Constraints { a, b, soft }
}
