//! What a solve reports: its status, its outcome, its per-iteration log, and the timings
//! gathered on the way.

use super::SqpState;
use crate::nlp::transcription::{Evaluation, Transcription};
use serde::Serialize;
use std::time::Instant;

/// How the solver stopped. Not converging is a status, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverStatus {
    /// Step below tolerance with every constraint satisfied.
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// Converged to a point that still violates a constraint.
    Infeasible,
    /// The QP failed or the line search found no decrease.
    NumericalError,
    /// No further decrease (or the iteration limit) at a point within the acceptable
    /// tolerances (`acceptable_violation`, `acceptable_stationarity`).
    Acceptable,
    /// The deadline passed first. The report's `x` is then the feasible iterate of lowest J
    /// seen, if there was one (`max_violation` says whether it is feasible), else the last.
    Timeout,
}

/// The solver's outcome.
#[derive(Debug, Clone)]
pub struct SolveReport {
    /// Why it stopped.
    pub status: SolverStatus,
    /// The last iterate.
    pub x: Vec<f64>,
    /// SQP iterations taken.
    pub iterations: usize,
    /// J at the last iterate.
    pub objective: f64,
    /// Largest constraint violation at the last iterate.
    pub max_violation: f64,
    /// Largest step component of the last iteration.
    pub last_step: f64,
    /// Seconds in QP solves.
    pub qp_s: f64,
    /// Seconds in evaluations (rollouts, sensitivities, clearance queries).
    pub eval_s: f64,
    /// Seconds building the Hessian.
    pub hessian_s: f64,
    /// KKT stationarity residual of the last iteration.
    pub stationarity: f64,
    /// One entry per iteration.
    pub history: Vec<IterationLog>,
    /// From the SQP, when it stopped on its deadline or iteration limit: where it stood, to
    /// resume from.
    pub resume: Option<SqpState>,
}

/// What one SQP iteration did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct IterationLog {
    /// J at the iterate.
    pub objective: f64,
    /// Largest constraint violation at the iterate.
    pub max_violation: f64,
    /// KKT stationarity residual ‖H d‖∞.
    pub stationarity: f64,
    /// Largest component of the QP step.
    pub step: f64,
    /// Accepted step length (0 when the line search failed).
    pub alpha: f64,
    /// Trust-region radius (scaled units).
    pub radius: f64,
    /// Collision rows in the QP.
    pub collision_rows: usize,
    /// Interior-point iterations of the QP.
    pub qp_iterations: u32,
    /// The accepted step carried the second-order correction.
    pub corrected: bool,
}

/// Time and trace gathered while solving.
#[derive(Default)]
pub(super) struct Progress {
    /// Seconds in QP solves.
    pub(super) qp_s: f64,
    /// Seconds in evaluations.
    pub(super) eval_s: f64,
    /// Seconds building the Hessian.
    pub(super) hessian_s: f64,
    /// Largest step component of the last iteration.
    pub(super) last_step: f64,
    /// KKT stationarity residual of the last iteration.
    pub(super) stationarity: f64,
    /// One entry per iteration.
    pub(super) history: Vec<IterationLog>,
}

impl Progress {
    /// The report of a solve that stopped with `status` at `x` (evaluated as `ev`) after
    /// `iterations`, with nothing to resume.
    pub(super) fn finish(self, status: SolverStatus, x: Vec<f64>, iterations: usize, ev: &Evaluation) -> SolveReport {
        SolveReport {
            status,
            x,
            iterations,
            objective: ev.cost,
            max_violation: ev.max_violation,
            last_step: self.last_step,
            qp_s: self.qp_s,
            eval_s: self.eval_s,
            hessian_s: self.hessian_s,
            stationarity: self.stationarity,
            history: self.history,
            resume: None,
        }
    }

    /// `tr`'s evaluation at `x`, its time counted.
    pub(super) fn evaluate(&mut self, tr: &Transcription, x: &[f64], derivs: bool) -> Evaluation {
        let t = Instant::now();
        let ev = tr.evaluate(x, derivs);
        self.eval_s += t.elapsed().as_secs_f64();
        ev
    }
}
