//! The dwell-time LP of Algorithm 1:
//!
//! ```text
//! minimise Σ c_j Δt_j   subject to   A·Δt ≥ D_min,   lb_j ≤ Δt_j ≤ ub_j,
//!                                     Δt_t ≥ Σ w_k Δt_k  (couplings)
//!                                     Δt_t ≤ Σ w_k Δt_k + M  (their caps)
//! ```
//!
//! (`c_j = 1` unless given: the total dwell.)
//!
//! **Soft targets.** Where a row has a shortfall price `p_i`, its target
//! is soft: `A_i·Δt + u_i ≥ D_i`, `u_i ≥ 0`, and `p_i u_i` joins the
//! objective. The LP then leaves a point short exactly where meeting it
//! would cost more than its price, and says which ([`DwellSolution::short_rows`]).
//!
//! with `A` the dose matrix (W/m²), `D_min` the per-point targets (J/m²),
//! `lb_j` the per-segment lower bounds (0.1 s, or longer where the head
//! speed limit binds; 0 for standing lamps) and `ub_j` the longest dwell a
//! column may take (the slowest useful head speed, the longest stop; may be
//! `∞`). Solved by clarabel's interior point method.
//!
//! **Structure used.** With `Δt = lb + y`, every row already met at
//! `y = 0` stays met (A ≥ 0) and is screened out. The rest is solved by
//! constraint generation: an LP over a working set of the hardest rows, a
//! check of every row, the violated ones added, repeated until none is
//! violated. The last LP's optimum is feasible for the full LP and optimal
//! for a relaxation of it, hence optimal for the full LP: the optimum stays exact.
//!
//! **Outcomes.** A row that cannot reach its target even with every column
//! at its upper bound (`A_i·ub < D_i`: no segment can dose the point, or
//! only at a grazing trickle) is *unreachable*: listed in
//! [`DwellSolution::unreachable_rows`], left out of the LP that is solved,
//! and a result of its own (the plan reports it per object). The LP over the
//! rest is always feasible (`Δt = ub` meets every other row at once), so its
//! status is [`DwellStatus::Optimal`] unless the solver fails. Every solution is checked by [`verify`] before it is
//! returned; a failed check is an [`OptimizeError::VerificationFailed`] — a bug.
#![warn(missing_docs)]

mod check;
mod generation;
mod mps;
mod rows;
mod subset;

use std::time::Instant;

use serde::Serialize;
use uvbot_dose::DoseMatrix;

use check::check;
pub use check::verify;
use generation::{first_working, Generation};
pub use mps::{read_mps, solve_program, write_mps, MpsProgram, MpsRow};
use rows::{classify_rows, finish_dwell};
use subset::RoundLp;

/// A linking constraint `x_total ≥ Σ weight · x_part` (e.g. a stop's time
/// covers the arm's dwell at it, so lamps on the chassis burn throughout).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coupling {
    /// The covering column.
    pub total: usize,
    /// The covered columns with their weights (≥ 0).
    pub parts: Vec<(usize, f64)>,
    /// If set, also `x_total ≤ Σ weight · x_part + cap_s` (a stop lasts at
    /// most this long beyond its sweeps), s, ≥ 0.
    pub cap_s: Option<f64>,
}

/// The LP's data.
#[derive(Debug, Clone, Copy)]
pub struct DwellProblem<'a> {
    /// Dose matrix, rows = points, columns = segments/stops, W/m².
    pub matrix: &'a DoseMatrix,
    /// Dose target of each row, J/m².
    pub target_j_per_m2: &'a [f64],
    /// Lower bound of each column, s.
    pub lower_bound_s: &'a [f64],
    /// Upper bound of each column, s (`f64::INFINITY` for none).
    pub upper_bound_s: &'a [f64],
    /// Objective weight of each column (empty: all 1, i.e. Σ dwell).
    pub cost: &'a [f64],
    /// Linking constraints; each must hold at the lower bounds and at the
    /// upper bounds (`lb_total ≥ Σ w·lb_part`, `ub_total ≥ Σ w·ub_part`),
    /// which keeps the screening and the feasibility test exact.
    pub couplings: &'a [Coupling],
    /// Price of each row's shortfall, objective units per J/m² left below
    /// its target (> 0; `∞`, or an empty slice for all rows: a hard target).
    pub shortfall_price: &'a [f64],
}

impl DwellProblem<'_> {
    /// The objective weight of column `j`.
    pub fn cost_of(&self, j: usize) -> f64 {
        self.cost.get(j).copied().unwrap_or(1.0)
    }
    /// The shortfall price of row `i` (`∞`: a hard target).
    pub fn price_of(&self, i: usize) -> f64 {
        self.shortfall_price
            .get(i)
            .copied()
            .unwrap_or(f64::INFINITY)
    }
}

/// How to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Strategy {
    /// One interior-point solve with every row that is not met at the lower bounds.
    Direct,
    /// Constraint generation (default).
    ConstraintGeneration,
}

/// The sparse factorisation of clarabel's KKT systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum KktSolver {
    /// QDLDL (default: the faster on dose LPs, BENCHMARKS.md).
    Qdldl,
    /// faer's supernodal LDLᵀ.
    Faer,
}

impl KktSolver {
    fn name(self) -> &'static str {
        match self {
            KktSolver::Qdldl => "qdldl",
            KktSolver::Faer => "faer",
        }
    }
}

/// Settings of the solve; every field has a documented default.
#[derive(Debug, Clone, Serialize)]
pub struct LpSettings {
    /// Default [`Strategy::ConstraintGeneration`].
    pub strategy: Strategy,
    /// The hardest rows (largest need per unit of the row's irradiance) in
    /// the first working set. Default 50. Each dose row is dense (hundreds
    /// of columns), and an interior-point iteration's KKT factorisation
    /// grows much faster than linearly in the working set, so small working
    /// sets grown slowly, though they take more rounds, cost less
    /// (`BENCHMARKS.md`).
    pub initial_rows: usize,
    /// Beside the hardest rows, the first working set takes, for each
    /// column, the hardest row whose best column it is — the hardest
    /// `spread_share` of those. Default 0.25. The hardest rows alone
    /// cluster where the dose is hard to bring (a few faces); these spread
    /// the set over every column's surface, where the binding rows are.
    /// 0: none.
    pub spread_share: f64,
    /// Most violated rows added per round. Default 50 (see `initial_rows`).
    pub rows_per_round: usize,
    /// Whether each round drops the working rows that were slack in its LP
    /// (a dual at most 1e-6 of the largest), each row at most once, so the
    /// rounds still end. Default true. Few rows bind, and the rest only
    /// slow the next factorisations; the optimum is the same.
    pub drop_slack: bool,
    /// KKT factorisation. Default [`KktSolver::Qdldl`].
    pub kkt: KktSolver,
    /// Wall-time limit of each interior-point solve, s; past it the status
    /// is `SolverFailed(SolverStop::MaxTime)`. Default none.
    pub time_limit_s: Option<f64>,
    /// Rounds before giving up. Default 100.
    pub max_rounds: usize,
    /// Relative tolerance of the verification. Default 1e-6.
    pub verify_rel_tol: f64,
}

impl Default for LpSettings {
    fn default() -> Self {
        LpSettings {
            strategy: Strategy::ConstraintGeneration,
            initial_rows: 50,
            spread_share: 0.25,
            rows_per_round: 50,
            drop_slack: true,
            kkt: KktSolver::Qdldl,
            time_limit_s: None,
            max_rounds: 100,
            verify_rel_tol: 1e-6,
        }
    }
}

/// Outcome of a solve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum DwellStatus {
    /// The LP over the reachable rows is solved: every reachable point meets
    /// its target at minimum total time (unreachable rows are listed apart).
    Optimal,
    /// The solver proved the LP that was solved infeasible (not expected:
    /// the upper bounds meet every reachable row; a sign of bad input).
    Infeasible,
    /// The interior-point solver stopped without a solution, for this reason.
    SolverFailed(SolverStop),
}

impl std::fmt::Display for DwellStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DwellStatus::Optimal => f.write_str("optimal"),
            DwellStatus::Infeasible => f.write_str("infeasible"),
            DwellStatus::SolverFailed(why) => write!(f, "solver failed: {why}"),
        }
    }
}

/// Why a solve ended without a solution: the interior-point solver's own
/// status (Clarabel's `SolverStatus`, less its successes and the primal
/// infeasibility that is [`DwellStatus::Infeasible`]), or constraint
/// generation's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SolverStop {
    /// The solver did not run.
    Unsolved,
    /// A certificate of dual infeasibility: the objective is unbounded.
    DualInfeasible,
    /// Primal infeasibility, at reduced accuracy.
    AlmostPrimalInfeasible,
    /// Dual infeasibility, at reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit ([`LpSettings::time_limit_s`]) was reached.
    MaxTime,
    /// A numerical error.
    NumericalError,
    /// No progress was being made.
    InsufficientProgress,
    /// A callback stopped it.
    CallbackTerminated,
    /// Constraint generation still left rows violated after this many rounds
    /// ([`LpSettings::max_rounds`]).
    RoundsExhausted {
        /// Rounds run.
        rounds: usize,
    },
}

impl std::fmt::Display for SolverStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolverStop::RoundsExhausted { rounds } => {
                write!(
                    f,
                    "constraint generation did not converge in {rounds} rounds"
                )
            }
            other => write!(f, "{other:?}"),
        }
    }
}

/// The verified result.
#[derive(Debug, Clone, Serialize)]
pub struct DwellSolution {
    /// Status.
    pub status: DwellStatus,
    /// Dwell time of every column, s.
    pub dwell_s: Vec<f64>,
    /// Σ dwell, s.
    pub total_s: f64,
    /// Rows that cannot reach their target with every column at its upper bound.
    pub unreachable_rows: Vec<usize>,
    /// Rows with soft targets the optimum leaves below target, because
    /// meeting them costs more than their shortfall price.
    pub short_rows: Vec<usize>,
    /// The rows of the last LP's working set, increasing (a start for a
    /// nearby LP's solve, [`solve_from`]).
    pub working_rows: Vec<usize>,
    /// The LP's dual value of every row's target, s per J/m²: how much the
    /// optimal time grows per unit of that target (0 for rows met at the
    /// lower bounds, outside the last working set or unreachable). An
    /// optimal dual of the full LP, as the last working set's is.
    pub row_dual_s_per_j_m2: Vec<f64>,
    /// Rows not already met at the lower bounds.
    pub active_rows: usize,
    /// Rows in the last LP.
    pub rows_in_lp: usize,
    /// LPs solved.
    pub rounds: usize,
    /// Interior-point iterations, all rounds.
    pub iterations: u32,
    /// Wall time of the solve, s.
    pub solve_secs: f64,
    /// Result of the independent check.
    pub verification: Verification,
}

impl DwellSolution {
    /// The rows of the last working set that bind: a dual above 1e-6 of the
    /// largest (the rest were slack at the optimum, up to the interior
    /// point's noise). As a start for a nearby LP ([`solve_from`]) they
    /// make a much smaller first set than [`DwellSolution::working_rows`]:
    /// on the ward's plan, 36 rows of 252.
    pub fn binding_rows(&self) -> Vec<usize> {
        let top = self
            .working_rows
            .iter()
            .map(|&i| self.row_dual_s_per_j_m2[i])
            .fold(0.0, f64::max);
        self.working_rows
            .iter()
            .copied()
            .filter(|&i| self.row_dual_s_per_j_m2[i] > 1e-6 * top)
            .collect()
    }
}

/// What the independent check found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Verification {
    /// Rows checked.
    pub rows_checked: usize,
    /// Smallest `dose/target − 1` over the checked rows.
    pub min_relative_slack: f64,
    /// Columns checked against their bounds.
    pub columns_checked: usize,
}

/// Errors: malformed input, or a solution that fails verification (a bug).
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// Sizes or values of the problem are wrong.
    #[error("malformed dwell-time problem: {0}")]
    Malformed(String),
    /// clarabel rejected the problem data.
    #[error("the interior-point solver rejected the problem: {0}")]
    Solver(String),
    /// The solution does not satisfy a constraint: this is a bug in uvbot.
    #[error("BUG: dwell-time solution fails verification at {what} {index}: {got} < {needed} (please report)")]
    VerificationFailed {
        /// `row` or `column`.
        what: &'static str,
        /// Its index.
        index: usize,
        /// Value found.
        got: f64,
        /// Value required.
        needed: f64,
    },
}

/// What a solve is doing, for progress displays ([`solve_observed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LpEvent {
    /// A constraint-generation round begins (1-based) with `rows` dose rows
    /// in its LP, of `active` rows not met at the lower bounds.
    Round {
        /// Round number, from 1.
        round: usize,
        /// Dose rows in this round's LP.
        rows: usize,
        /// Rows the LP must meet in all.
        active: usize,
    },
    /// One interior-point iteration of the round's LP is done.
    Iteration {
        /// Round number, from 1.
        round: usize,
        /// Iteration within the round, from 1.
        iteration: u32,
        /// Primal objective, s (of the shifted variables `y = Δt − lb`).
        cost_primal: f64,
        /// Relative duality gap.
        gap_rel: f64,
        /// Primal residual.
        res_primal: f64,
        /// Dual residual.
        res_dual: f64,
    },
}

/// Solves the dwell-time LP, then verifies the solution.
pub fn solve(
    problem: &DwellProblem,
    settings: &LpSettings,
) -> Result<DwellSolution, OptimizeError> {
    solve_observed(problem, settings, &|_| {})
}

/// [`solve`], telling `observe` of every round and interior-point
/// iteration as it happens. Each event is also logged by `tracing` at
/// `debug` level (the solver's detail behind `--verbose`).
pub fn solve_observed(
    problem: &DwellProblem,
    settings: &LpSettings,
    observe: &(dyn Fn(&LpEvent) + Sync),
) -> Result<DwellSolution, OptimizeError> {
    solve_from(problem, settings, observe, &[])
}

/// [`solve_observed`], with constraint generation starting from the rows
/// `first_rows` (e.g. the last working set of a solve of a nearby LP,
/// [`DwellSolution::working_rows`]) instead of the hardest
/// `initial_rows`; empty: as [`solve_observed`]. The optimum is the same
/// either way; only the rounds differ.
pub fn solve_from(
    problem: &DwellProblem,
    settings: &LpSettings,
    observe: &(dyn Fn(&LpEvent) + Sync),
    first_rows: &[usize],
) -> Result<DwellSolution, OptimizeError> {
    check(problem)?;
    let started = Instant::now();
    let m = problem.matrix;
    let lb = problem.lower_bound_s;
    let ub = problem.upper_bound_s;
    let (unreachable_rows, active) = classify_rows(problem);
    let room: Vec<f64> = lb.iter().zip(ub).map(|(l, u)| u - l).collect();
    let mut g = Generation::new(m.cols, m.rows);
    let mut is_short = vec![false; m.rows];
    if !active.is_empty() {
        let working = first_working(problem, &active, settings, first_rows);
        let lp = RoundLp {
            problem,
            active: &active,
            room: &room,
            settings,
            observe,
        };
        g.run(&lp, working)?;
        is_short = finish_dwell(problem, &active, &g.shortfall, &room, &g.status, &mut g.y);
    }
    let short_rows: Vec<usize> = (0..m.rows).filter(|&i| is_short[i]).collect();
    let working_rows = g.last_working.iter().map(|&k| active[k].0).collect();
    let dwell_s: Vec<f64> = lb.iter().zip(&g.y).map(|(l, v)| l + v).collect();
    let total_s = dwell_s
        .iter()
        .enumerate()
        .map(|(j, x)| problem.cost_of(j) * x)
        .sum();
    let verification = if g.status != DwellStatus::Optimal {
        Verification {
            rows_checked: 0,
            min_relative_slack: f64::NAN,
            columns_checked: 0,
        }
    } else {
        let skipped: Vec<usize> = unreachable_rows
            .iter()
            .chain(&short_rows)
            .copied()
            .collect();
        verify(problem, &dwell_s, &skipped, settings.verify_rel_tol)?
    };
    Ok(DwellSolution {
        status: g.status,
        dwell_s,
        total_s,
        unreachable_rows,
        short_rows,
        working_rows,
        row_dual_s_per_j_m2: g.row_dual_s_per_j_m2,
        active_rows: active.len(),
        rows_in_lp: g.rows_in_lp,
        rounds: g.rounds,
        iterations: g.iterations,
        solve_secs: started.elapsed().as_secs_f64(),
        verification,
    })
}

/// A soft row is short when the LP leaves it more than this share of its
/// need below target (interior-point solutions carry ~1e-9 slack).
const SHORT_REL: f64 = 1e-6;

#[cfg(test)]
mod tests;
