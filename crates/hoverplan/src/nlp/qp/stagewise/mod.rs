//! [`StagewiseQp`]: our interior-point solver of the SQP's stage-structured QPs.
//!
//! A primal-dual interior point (Mehrotra's predictor–corrector, `ipm`) on the QP as the SQP
//! states it (defects as equalities, every other row G x ≤ h with a slack). The ℓ1 slacks of
//! the defects and of the violated collision rows, the box and the trust region never enter a
//! factorization as variables: they fold into diagonals (`kkt`), so each Newton step factors
//! one 23 × 23 block per stage, in a forward sweep that is the Riccati recursion of HPIPM
//! (Frison & Diehl) written on the normal form with the multipliers, and a collision row on
//! the next knot (knot chords, gap rows) only adds a coupling block. The arrays (`workspace`)
//! are sized on the first QP and reused for every later one of a solve.

mod dense;
mod ipm;
mod kkt;
mod workspace;

use super::{QpError, QpSolution, QpSolver, StageQp};
use serde::{Deserialize, Serialize};
use workspace::Workspace;

/// The stagewise interior point's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StagewiseSettings {
    /// Interior-point iteration limit; reaching it is an error (the SQP then tries the elastic
    /// QP, or stops).
    pub max_iterations: u32,
    /// Primal and dual residuals, relative to 1 + the data's largest entry, to stop at
    /// (10⁻⁸, as clarabel's default that the SQP uses).
    pub tol_feas: f64,
    /// The duality gap sᵀz, relative to max(1, |objective|), to stop at.
    pub tol_gap: f64,
    /// Looser tolerances (residuals and gap, relative) that an iterate must meet to be
    /// returned when the iterations cannot go on (the limit, a step that is not finite); as
    /// clarabel's `AlmostSolved`.
    pub tol_reduced: f64,
    /// Fraction of the step to the boundary taken.
    pub step_fraction: f64,
    /// Static regularization added to Φ's diagonal.
    pub reg_primal: f64,
    /// Static regularization subtracted on the defects' diagonal.
    pub reg_dual: f64,
    /// A pivot smaller than this (or of the wrong sign) is replaced...
    pub pivot_min: f64,
    /// ...by ± this (dynamic regularization).
    pub pivot_reg: f64,
    /// Iterative-refinement steps on the unregularized system per Newton solve, taken when the
    /// factorization had to replace a pivot (PSD blocks, degenerate boxes): there the oracle
    /// tests need them. Otherwise none: on the 11 recorded QPs a step moved no objective by
    /// more than 10⁻¹⁰ (relative) and cost a quarter of the solve.
    pub refinement_steps: u32,
    /// Multipliers beyond this are a diverging (infeasible) QP.
    pub divergence: f64,
    /// Slacks and multipliers of the starting point below this are shifted to at least 1.
    pub start_min: f64,
    /// Print each iteration's residuals to stderr (for debugging).
    pub verbose: bool,
}

impl Default for StagewiseSettings {
    fn default() -> Self {
        StagewiseSettings {
            max_iterations: 60,
            tol_feas: 1e-8,
            tol_gap: 1e-8,
            tol_reduced: 1e-6,
            step_fraction: 0.99,
            reg_primal: 1e-12,
            reg_dual: 1e-10,
            pivot_min: 1e-14,
            pivot_reg: 1e-8,
            refinement_steps: 1,
            divergence: 1e14,
            start_min: 1e-8,
            verbose: false,
        }
    }
}

/// Our stage-structured interior point (see the module doc), with its workspace.
#[derive(Debug, Default)]
pub struct StagewiseQp {
    /// Its numbers.
    pub settings: StagewiseSettings,
    work: Workspace,
}

impl StagewiseQp {
    /// A solver with `settings`.
    pub fn new(settings: StagewiseSettings) -> Self {
        StagewiseQp { settings, work: Workspace::default() }
    }
}

impl QpSolver for StagewiseQp {
    fn solve(&mut self, qp: &StageQp) -> Result<QpSolution, QpError> {
        let iterations = self.work.run(qp, &self.settings)?;
        Ok(self.work.solution(qp, iterations))
    }
}
