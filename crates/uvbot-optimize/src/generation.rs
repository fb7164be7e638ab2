//! Constraint generation for [`crate::solve_from`]: the LP solved on a
//! working set of dose rows, then on the rows its solution violates, round
//! by round, until none is (the optimum is the full LP's).

use crate::rows::{first_working_set, violated_rows};
use crate::subset::{solve_subset, Failure, RoundLp};
use crate::{DwellProblem, DwellStatus, LpEvent, LpSettings, OptimizeError, SolverStop, Strategy};

/// The first working set (indices into `active`): every row for the
/// direct solve; for constraint generation the rows of `first_rows`
/// among the active ones, or, with none, the hardest `initial_rows`.
pub(crate) fn first_working(
    problem: &DwellProblem,
    active: &[(usize, f64)],
    settings: &LpSettings,
    first_rows: &[usize],
) -> Vec<usize> {
    let m = problem.matrix;
    let mut hinted = vec![false; m.rows];
    for &i in first_rows.iter().filter(|&&i| i < m.rows) {
        hinted[i] = true;
    }
    let from_hint: Vec<usize> = (0..active.len()).filter(|&k| hinted[active[k].0]).collect();
    match settings.strategy {
        Strategy::Direct => (0..active.len()).collect(),
        Strategy::ConstraintGeneration if !from_hint.is_empty() => from_hint,
        Strategy::ConstraintGeneration => first_working_set(m, active, settings),
    }
}

/// Constraint generation's state: the last round's solution and duals,
/// and how the rounds went.
pub(crate) struct Generation {
    /// The shifted dwell `y = Δt − lb`, s.
    pub(crate) y: Vec<f64>,
    pub(crate) row_dual_s_per_j_m2: Vec<f64>,
    /// The last LP's shortfall of each soft row in its working set, J/m².
    pub(crate) shortfall: Vec<(usize, f64)>,
    pub(crate) rounds: usize,
    pub(crate) iterations: u32,
    pub(crate) rows_in_lp: usize,
    pub(crate) status: DwellStatus,
    pub(crate) last_working: Vec<usize>,
}

impl Generation {
    pub(crate) fn new(cols: usize, rows: usize) -> Generation {
        Generation {
            y: vec![0.0; cols],
            row_dual_s_per_j_m2: vec![0.0; rows],
            shortfall: Vec::new(),
            rounds: 0,
            iterations: 0,
            rows_in_lp: 0,
            status: DwellStatus::Optimal,
            last_working: Vec::new(),
        }
    }

    /// Solves the LP on `working`, then on the rows it violates, round by
    /// round, until none is violated, the solver fails or the rounds run out.
    pub(crate) fn run(
        &mut self,
        lp: &RoundLp,
        mut working: Vec<usize>,
    ) -> Result<(), OptimizeError> {
        let (active, settings) = (lp.active, lp.settings);
        let mut in_working = vec![false; active.len()];
        let mut dropped = vec![false; active.len()];
        for &k in &working {
            in_working[k] = true;
        }
        loop {
            if !self.round(lp, &working)? {
                return Ok(());
            }
            let m = lp.problem.matrix;
            let mut violated = violated_rows(m, active, &in_working, &self.y);
            if violated.is_empty() || self.rounds >= settings.max_rounds {
                if !violated.is_empty() {
                    let rounds = self.rounds;
                    self.status = DwellStatus::SolverFailed(SolverStop::RoundsExhausted { rounds });
                }
                return Ok(());
            }
            if settings.drop_slack {
                // each row at most once, so the rounds end as without dropping
                let dual = |k: usize| self.row_dual_s_per_j_m2[active[k].0];
                let top = working.iter().map(|&k| dual(k)).fold(0.0, f64::max);
                working.retain(|&k| {
                    let slack = dual(k) <= 1e-6 * top;
                    if slack && !dropped[k] {
                        dropped[k] = true;
                        in_working[k] = false;
                    }
                    in_working[k]
                });
            }
            violated.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            let add = settings.rows_per_round.min(violated.len());
            for &(k, _) in &violated[..add] {
                in_working[k] = true;
                working.push(k);
            }
            working.sort_unstable();
        }
    }

    /// One round: the LP on `working`; false when it gave no solution
    /// (the status says why).
    fn round(&mut self, lp: &RoundLp, working: &[usize]) -> Result<bool, OptimizeError> {
        self.rounds += 1;
        self.rows_in_lp = working.len();
        self.last_working = working.to_vec();
        let round = LpEvent::Round {
            round: self.rounds,
            rows: self.rows_in_lp,
            active: lp.active.len(),
        };
        log_event(&round);
        (lp.observe)(&round);
        let observed = |info: &LpEvent| {
            log_event(info);
            (lp.observe)(info);
        };
        let solved = solve_subset(lp, working, self.rounds, &observed);
        match solved {
            Ok(sol) => {
                self.iterations += sol.iterations;
                self.y = sol.y;
                self.shortfall = sol.shortfall;
                self.row_dual_s_per_j_m2.iter_mut().for_each(|d| *d = 0.0);
                for (&k, &z) in working.iter().zip(&sol.duals) {
                    self.row_dual_s_per_j_m2[lp.active[k].0] = z.max(0.0);
                }
                Ok(true)
            }
            Err(Failure::Infeasible) => {
                self.status = DwellStatus::Infeasible;
                Ok(false)
            }
            Err(Failure::Stopped(why)) => {
                self.status = DwellStatus::SolverFailed(why);
                Ok(false)
            }
            Err(Failure::Setup(e)) => Err(OptimizeError::Solver(e)),
        }
    }
}

/// Logs a solve's event at `debug` level.
fn log_event(event: &LpEvent) {
    match *event {
        LpEvent::Round {
            round,
            rows,
            active,
        } => tracing::debug!("LP round {round}: {rows} of {active} dose rows in the working set"),
        LpEvent::Iteration {
            round,
            iteration,
            cost_primal,
            gap_rel,
            res_primal,
            res_dual,
        } => tracing::debug!(
            "LP round {round} iteration {iteration:>3}: cost {cost_primal:.6e} s, gap {gap_rel:.2e}, residuals {res_primal:.2e} / {res_dual:.2e}"
        ),
    }
}
