//! [`solve`], the one entry to the NLP solvers: the backend the settings name, with the
//! options a solve may take (a deadline, a state to resume from) in [`SolveOptions`].

use super::qp::{ClarabelQp, QpSolver, StagewiseQp};
use super::settings::{Backend, QpBackend, SolverSettings};
#[cfg(doc)]
use super::sqp::SolverStatus;
use super::sqp::{self, SolveReport, SqpState};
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

/// Why a backend could not run at all (a build without it, a library that would not start, an
/// IPOPT status from −10 down): the same from any starting point, so a planner does not retry.
/// Not converging is not this: it is a [`SolverStatus`] of the report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the {backend} backend could not run: {reason}")]
pub struct BackendError {
    /// The backend's name, as `solver.backend` spells it.
    pub backend: &'static str,
    /// What went wrong.
    pub reason: String,
}

/// Solves the NLP `tr` from `x0` with the backend `set.backend` names: our SQP (its QPs by
/// `set.qp`, stagewise or clarabel) or, in a build with the feature `ipopt`, IPOPT.
///
/// Not converging is a status of the report ([`SolverStatus`]), not an error. A backend this
/// build lacks, or one that cannot start or work on the problem at all, is a [`BackendError`];
/// scenario settings are validated against the build beforehand, so planners only meet this
/// through hand-made settings or a failing IPOPT.
///
/// ```
/// use hoverplan::nlp::{self, SolveOptions, SolverStatus};
/// use hoverplan::{plan::Problem, Scenario};
///
/// let s = Scenario::resolve("simple")?;
/// let (_, path) = s.find_path(1);
/// let (tr, x0) = Problem::of(&s).build(&path.unwrap().refined);
/// let set = &s.settings.solver;
/// let whole = nlp::solve(&tr, &x0, set, SolveOptions::default())?;
/// assert_eq!(whole.status, SolverStatus::Converged);
///
/// // Cut short after three iterations, then resumed: the same iterate as the whole solve.
/// let short = nlp::SolverSettings { max_iterations: 3, ..set.clone() };
/// let first = nlp::solve(&tr, &x0, &short, SolveOptions::default())?;
/// let rest = nlp::solve(&tr, &x0, set, SolveOptions { resume: first.resume.as_ref(), ..Default::default() })?;
/// assert_eq!(rest.x, whole.x);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn solve(
    tr: &Transcription,
    x0: &[f64],
    set: &SolverSettings,
    options: SolveOptions<'_>,
) -> Result<SolveReport, BackendError> {
    let SolveOptions { deadline, resume } = options;
    let resume = resume.filter(|r| r.fits(tr));
    let x0 = resume.map_or(x0, |r| &r.x[..]);
    let failed = |reason: String| {
        let e = BackendError { backend: set.backend.name(), reason };
        tracing::error!("{e}");
        e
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
            Ok(match resume {
                Some(r) => sqp::solve_resumed(tr, r, set, qp, deadline),
                None => sqp::solve_until(tr, x0, set, qp, deadline),
            })
        }
        #[cfg(feature = "ipopt")]
        Backend::Ipopt => super::ipopt::solve_until(tr, x0, set, deadline).map_err(|e| failed(e.to_string())),
        #[cfg(not(feature = "ipopt"))]
        Backend::Ipopt => {
            Err(failed("solver.backend = ipopt, but this build has no IPOPT backend (feature `ipopt`)".into()))
        }
    }
}
