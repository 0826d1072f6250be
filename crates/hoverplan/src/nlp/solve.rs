//! [`solve`], the one entry to the NLP solvers: the backend the settings name, with the
//! options a solve may take (a deadline, a state to resume from) in [`SolveOptions`].

use super::qp::{ClarabelQp, QpSolver, StagewiseQp};
use super::settings::{Backend, QpBackend, SolverSettings};
use super::sqp::{self, SolveReport, SolverStatus, SqpState};
use super::transcription::Transcription;
use std::time::Instant;

/// How one NLP solve runs, besides its [`SolverSettings`]. The default: no deadline, a fresh
/// start from the iterate given.
#[derive(Debug, Clone, Copy, Default)]
pub struct SolveOptions<'a> {
    /// Stop with [`SolverStatus::Timeout`] once this instant has passed (checked before each QP
    /// and each line-search trial, so the overrun is at most one QP solve or one evaluation).
    pub deadline: Option<Instant>,
    /// Continue from where an earlier, cut-short solve of the same problem stopped (its
    /// report's `resume`) instead of starting afresh from `x0`; a state of another problem
    /// size is ignored. IPOPT, which keeps no such state, starts from the state's iterate.
    pub resume: Option<&'a SqpState>,
}

/// Solves the NLP `tr` from `x0` with the backend `set.backend` names: our SQP (its QPs by
/// `set.qp`, stagewise or clarabel) or, in a build with the feature `ipopt`, IPOPT.
///
/// Not converging is a status of the report ([`SolverStatus`]), not an error. A backend this
/// build lacks, or one that cannot start, gives status `NumericalError` at `x0`, its reason in
/// the report's `failure` and in the log; scenario settings are validated against the build
/// beforehand, so planners only meet this through hand-made settings.
///
/// ```
/// use hoverplan::nlp::{self, SolveOptions, SolverStatus};
/// use hoverplan::{plan::Problem, Scenario};
///
/// let s = Scenario::resolve("simple")?;
/// let (_, path) = s.find_path(1);
/// let (tr, x0) = Problem::of(&s).build(&path.unwrap().refined);
/// let set = &s.settings.solver;
/// let whole = nlp::solve(&tr, &x0, set, SolveOptions::default());
/// assert_eq!(whole.status, SolverStatus::Converged);
///
/// // Cut short after three iterations, then resumed: the same iterate as the whole solve.
/// let short = nlp::SolverSettings { max_iterations: 3, ..set.clone() };
/// let first = nlp::solve(&tr, &x0, &short, SolveOptions::default());
/// let rest = nlp::solve(&tr, &x0, set, SolveOptions { resume: first.resume.as_ref(), ..Default::default() });
/// assert_eq!(rest.x, whole.x);
/// # Ok::<(), hoverplan::scenario::ScenarioError>(())
/// ```
pub fn solve(tr: &Transcription, x0: &[f64], set: &SolverSettings, options: SolveOptions<'_>) -> SolveReport {
    let SolveOptions { deadline, resume } = options;
    let resume = resume.filter(|r| r.fits(tr));
    let x0 = resume.map_or(x0, |r| &r.x[..]);
    let failed = |why: String| {
        tracing::error!("{why}");
        let why = format!("the {} backend could not run: {why}", set.backend.name());
        let ev = tr.evaluate(x0, false);
        SolveReport {
            status: SolverStatus::NumericalError,
            x: x0.to_vec(),
            iterations: 0,
            objective: ev.cost,
            max_violation: ev.max_violation,
            last_step: f64::NAN,
            qp_s: 0.0,
            eval_s: 0.0,
            hessian_s: 0.0,
            stationarity: f64::NAN,
            history: Vec::new(),
            failure: Some(why),
            resume: None,
        }
    };
    match set.backend {
        Backend::Sqp => {
            // One QP solver per solve: the stagewise solver's workspace is sized on the first QP
            // and reused by every later one.
            let (mut stagewise, mut clarabel) = (StagewiseQp::default(), ClarabelQp::default());
            let qp: &mut dyn QpSolver = match set.qp {
                QpBackend::Stagewise => &mut stagewise,
                QpBackend::Clarabel => &mut clarabel,
            };
            match resume {
                Some(r) => sqp::solve_resumed(tr, r, set, qp, deadline),
                None => sqp::solve_until(tr, x0, set, qp, deadline),
            }
        }
        #[cfg(feature = "ipopt")]
        Backend::Ipopt => super::ipopt::solve_until(tr, x0, set, deadline).unwrap_or_else(|e| failed(e.to_string())),
        #[cfg(not(feature = "ipopt"))]
        Backend::Ipopt => {
            failed("solver.backend = ipopt, but this build has no IPOPT backend (feature `ipopt`)".into())
        }
    }
}
