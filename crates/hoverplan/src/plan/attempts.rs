//! The solves the planner tries in turn along one path until one gives a verified plan, and what
//! each one's outcome says: the configured guess first; if it does not give a verified plan and
//! `fallback_guess` is set, the other guess once more; then, in flown mode with `gap_fallback`,
//! the same guesses with rows on the gap segments; last, the configured guess at the large
//! initial penalty `fallback_penalty` (the SQP's only: IPOPT has none). Every attempt is reported.

use super::problem::{Guess, Problem};
use super::report::{Attempt, PlanStatus};
use crate::env::Vec3;
use crate::nlp::{Backend, CollisionMode, InitialGuess, SolveReport, SolverSettings, SolverStatus};
use crate::verify::VerifyReport;

/// One solve to try: from which guess, with or without rows on the gap segments, at which
/// initial penalty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AttemptSetup {
    /// The initial guess.
    pub guess: InitialGuess,
    /// Whether the gap segments carry collision rows.
    pub gap_rows: bool,
    /// The SQP's initial penalty.
    pub penalty: f64,
}

impl AttemptSetup {
    /// The attempts `solver` asks for, in order (see the module's doc).
    pub(crate) fn schedule(solver: &SolverSettings) -> Vec<Self> {
        let mut guesses = vec![solver.initial_guess];
        if solver.fallback_guess {
            guesses.push(match solver.initial_guess {
                InitialGuess::Paper => InitialGuess::Tracking,
                InitialGuess::Tracking | InitialGuess::Effort => InitialGuess::Paper,
            });
        }
        let penalty = solver.penalty;
        let setup = |guess, gap_rows, penalty| AttemptSetup { guess, gap_rows, penalty };
        let mut attempts: Vec<Self> = guesses.iter().map(|&g| setup(g, false, penalty)).collect();
        if solver.gap_fallback && solver.collision == CollisionMode::Flown {
            attempts.extend(guesses.iter().map(|&g| setup(g, true, penalty)));
        }
        let fallback = solver.fallback_penalty;
        if fallback > 0.0 && fallback != penalty && solver.backend == Backend::Sqp {
            attempts.push(setup(solver.initial_guess, false, fallback));
        }
        attempts
    }

    /// `solver` with this attempt's initial penalty.
    pub(crate) fn solver(&self, solver: &SolverSettings) -> SolverSettings {
        SolverSettings { penalty: self.penalty, ..solver.clone() }
    }

    /// The attempt of a backend that could not run: no iteration, status `numerical_error`.
    pub(crate) fn failed(&self) -> Attempt {
        Attempt {
            initial_guess: self.guess,
            gap_rows: self.gap_rows,
            penalty: self.penalty,
            solver_status: SolverStatus::NumericalError,
            iterations: 0,
            status: PlanStatus::NotConverged,
        }
    }

    /// The report of this attempt, solved to `rep`, which led to `status`.
    pub(crate) fn record(&self, rep: &SolveReport, status: PlanStatus) -> Attempt {
        Attempt {
            initial_guess: self.guess,
            gap_rows: self.gap_rows,
            penalty: self.penalty,
            solver_status: rep.status,
            iterations: rep.iterations,
            status,
        }
    }
}

/// The guesses made so far along one path: each is made once (the effort guess's descent is
/// the costly one).
pub(crate) struct Guesses(Vec<(InitialGuess, Guess)>);

impl Guesses {
    /// None made yet but `made` (the effort guess's path choice makes its guess).
    pub(crate) fn new(made: Option<(InitialGuess, Guess)>) -> Self {
        Guesses(made.into_iter().collect())
    }

    /// The guess `guess` of `problem` along `refined`, made now if not made before.
    pub(crate) fn get(&mut self, problem: &Problem<'_>, refined: &[Vec3], guess: InitialGuess) -> Guess {
        match self.0.iter().find(|m| m.0 == guess) {
            Some(m) => m.1.clone(),
            None => {
                let g = problem.with_guess(guess).initial_guess(refined);
                self.0.push((guess, g.clone()));
                g
            }
        }
    }
}

/// Out of time at an infeasible iterate, nothing can pass verification: it is skipped.
pub(crate) fn hopeless(rep: &SolveReport, solver: &SolverSettings) -> bool {
    rep.status == SolverStatus::Timeout && rep.max_violation > solver.tol_clearance.max(solver.tol_violation)
}

/// The plan status of a solve that stopped with `solver` and whose controls verified `safe` (or
/// did not).
pub(crate) fn plan_status(solver: SolverStatus, safe: bool) -> PlanStatus {
    match solver {
        SolverStatus::Converged | SolverStatus::Acceptable if safe => PlanStatus::Success,
        SolverStatus::Converged | SolverStatus::Acceptable => PlanStatus::Unsafe,
        SolverStatus::Infeasible => PlanStatus::Infeasible,
        SolverStatus::MaxIterations | SolverStatus::NumericalError => PlanStatus::NotConverged,
        // Out of time: a verified iterate is still a safe plan to fly, just not optimal.
        SolverStatus::Timeout if safe => PlanStatus::Success,
        SolverStatus::Timeout => PlanStatus::Timeout,
    }
}

/// The plan's message after an attempt that led to `status`: why it is no success, or that the
/// time limit `limit` (s) cut a successful solve short; `None` for a plain success. `rv` is the
/// verification, if it ran.
pub(crate) fn message(
    status: PlanStatus,
    rep: &SolveReport,
    rv: Option<&VerifyReport>,
    limit: f64,
    d_min: f64,
) -> Option<String> {
    (status != PlanStatus::Success || rep.status == SolverStatus::Timeout).then(|| match (status, rv) {
        (PlanStatus::Success, _) => format!(
            "time limit of {limit} s reached after {} iterations: this is the best verified iterate so far (safe, not optimal)",
            rep.iterations
        ),
        (PlanStatus::Timeout, None) => format!(
            "time limit of {limit} s reached after {} iterations without a feasible iterate (max violation {:.2e})",
            rep.iterations, rep.max_violation
        ),
        (PlanStatus::Timeout, Some(_)) => format!(
            "time limit of {limit} s reached after {} iterations without a verified plan (max violation {:.2e})",
            rep.iterations, rep.max_violation
        ),
        (PlanStatus::Unsafe, Some(rv)) => format!(
            "the solver converged but verification failed: min clearance {:.3} m at t = {:.2} s (d_min {}), end error {:.3} m, end speed {:.3} m/s",
            rv.min_clearance, rv.min_clearance_time, d_min, rv.end_position_error, rv.end_speed
        ),
        _ => format!(
            "solver stopped: {:?} after {} iterations, max violation {:.2e}",
            rep.status, rep.iterations, rep.max_violation
        ),
    })
}
