//! What planning reports: [`Plan`] (controls, knots, paths, timings, the solver's summary, the
//! verification), its [`PlanStatus`], and the records plan.json carries of each stage.

use crate::env::Vec3;
use crate::model::{Control, State};
use crate::nlp::sqp::IterationLog;
use crate::nlp::{InitialGuess, SolveReport, SolverSettings, SolverStatus};
use crate::roadmap::{EdgeStatus, Roadmap};
use crate::scenario::ScenarioSettings;
use crate::verify::VerifyReport;
use serde::Serialize;

/// The outcome of planning, as in plan.json's `status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// Converged and verified safe.
    Success,
    /// The roadmap found no path.
    NoPath,
    /// The solver stopped before converging.
    NotConverged,
    /// The solver converged with a constraint still violated.
    Infeasible,
    /// The solver converged but the independent verification failed.
    Unsafe,
    /// The time limit ran out before a verified plan was found.
    Timeout,
    /// The query itself is unusable (a batch query outside the box or too close to the mesh).
    Invalid,
}

/// Wall-clock seconds per stage.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timings {
    /// Roadmap sampling, connection and densification.
    pub roadmap: f64,
    /// Roadmap queries.
    pub query: f64,
    /// Algorithm 1.
    pub refine: f64,
    /// The NLP (guess and SQP).
    pub nlp: f64,
    /// Verification.
    pub verify: f64,
    /// Everything after loading: roadmap through verify.
    pub total: f64,
}

/// The solver's summary.
#[derive(Debug, Clone, Serialize)]
pub struct SolverSummary {
    /// The backend: "sqp" or "ipopt".
    pub name: String,
    /// The SQP's QP solver: "stagewise" or "clarabel".
    pub qp: String,
    /// Why it stopped.
    pub status: Option<SolverStatus>,
    /// SQP iterations.
    pub iterations: usize,
    /// J.
    pub objective: f64,
    /// Largest constraint violation.
    pub max_violation: f64,
    /// Seconds in QP solves.
    pub qp_s: f64,
    /// Seconds evaluating the NLP (rollouts, sensitivities, clearance queries).
    pub eval_s: f64,
    /// Seconds building the Hessian.
    pub hessian_s: f64,
    /// KKT stationarity residual at the end.
    pub stationarity: f64,
    /// Per-iteration log (of the last attempt).
    #[serde(skip)]
    pub history: Vec<IterationLog>,
    /// The initial guess of the reported solve.
    pub initial_guess: InitialGuess,
    /// Every solve tried, in order.
    pub attempts: Vec<Attempt>,
}

impl SolverSummary {
    /// Nothing solved yet: the configured backend and guess, no attempts.
    fn unsolved(solver: &SolverSettings) -> Self {
        SolverSummary {
            name: solver.backend.name().into(),
            qp: solver.qp.name().into(),
            status: None,
            iterations: 0,
            objective: f64::NAN,
            max_violation: f64::NAN,
            qp_s: 0.0,
            eval_s: 0.0,
            hessian_s: 0.0,
            stationarity: f64::NAN,
            history: Vec::new(),
            initial_guess: solver.initial_guess,
            attempts: Vec::new(),
        }
    }

    /// The summary of the solve `rep` from `initial_guess`, after the `attempts` so far.
    pub(crate) fn of(
        solver: &SolverSettings,
        rep: &SolveReport,
        initial_guess: InitialGuess,
        attempts: Vec<Attempt>,
    ) -> Self {
        SolverSummary {
            name: solver.backend.name().into(),
            qp: solver.qp.name().into(),
            status: Some(rep.status),
            iterations: rep.iterations,
            objective: rep.objective,
            max_violation: rep.max_violation,
            qp_s: rep.qp_s,
            eval_s: rep.eval_s,
            hessian_s: rep.hessian_s,
            stationarity: rep.stationarity,
            history: rep.history.clone(),
            initial_guess,
            attempts,
        }
    }
}

/// One solve of the NLP from one initial guess, as plan.json's `solver.attempts` lists it.
#[derive(Debug, Clone, Serialize)]
pub struct Attempt {
    /// The guess it started from.
    pub initial_guess: InitialGuess,
    /// Whether the gap segments carried collision rows (the fallback attempts).
    pub gap_rows: bool,
    /// The SQP's initial penalty (`solver.penalty`, or `solver.fallback_penalty` in the last
    /// attempt).
    pub penalty: f64,
    /// How the solver stopped.
    pub solver_status: SolverStatus,
    /// SQP iterations.
    pub iterations: usize,
    /// The plan status it led to.
    pub status: PlanStatus,
}

/// A plan: controls, knot states and everything that led to them.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Outcome.
    pub status: PlanStatus,
    /// The seed used.
    pub seed: u64,
    /// The start it was planned from (the scenario's, or a batch query's own).
    pub start: [f64; 3],
    /// The goal it was planned to.
    pub goal: [f64; 3],
    /// Knot times (N + 1).
    pub times: Vec<f64>,
    /// u_1..u_N.
    pub controls: Vec<Control>,
    /// y_0..y_N.
    pub states: Vec<State>,
    /// Pre-path Q.
    pub prepath: Vec<Vec3>,
    /// Refined path.
    pub refined: Vec<Vec3>,
    /// The roadmap the pre-path was found on (for viewing).
    pub roadmap: RoadmapSketch,
    /// Seconds per stage.
    pub timings: Timings,
    /// Solver summary.
    pub solver: SolverSummary,
    /// Smallest clearance of the knot chords, m.
    pub min_clearance_knot_chords: f64,
    /// The verifier's report (absent when there was nothing to verify).
    pub verification: Option<VerifyReport>,
    /// A message for statuses other than success.
    pub message: Option<String>,
}

impl Plan {
    /// A plan with nothing done yet: status `no_path`, the knot times, the configured guess.
    pub(crate) fn empty(set: &ScenarioSettings, seed: u64) -> Self {
        let n = set.horizon_steps;
        let h = set.final_time / n as f64;
        Plan {
            status: PlanStatus::NoPath,
            seed,
            start: set.start,
            goal: set.goal,
            times: (0..=n).map(|i| i as f64 * h).collect(),
            controls: Vec::new(),
            states: Vec::new(),
            prepath: Vec::new(),
            refined: Vec::new(),
            roadmap: RoadmapSketch::default(),
            timings: Timings::default(),
            solver: SolverSummary::unsolved(&set.solver),
            min_clearance_knot_chords: f64::NAN,
            verification: None,
            message: None,
        }
    }
}

/// The roadmap's nodes and edges as plan.json carries them: enough to draw it, not to query it.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RoadmapSketch {
    /// Node positions (start and goal included once joined).
    pub nodes: Vec<[f64; 3]>,
    /// Edges checked collision-free, as node index pairs.
    pub edges: Vec<[u32; 2]>,
    /// Edges a lazy roadmap never needed to check.
    pub unchecked_edges: Vec<[u32; 2]>,
}

impl RoadmapSketch {
    /// The drawable part of `map`.
    pub fn of(map: &Roadmap) -> Self {
        let with = |st: EdgeStatus| map.edges().iter().filter(|e| e.status() == st).map(|e| [e.a.0, e.b.0]).collect();
        RoadmapSketch {
            nodes: map.nodes().iter().map(|v| v.to_array()).collect(),
            edges: with(EdgeStatus::Free),
            unchecked_edges: with(EdgeStatus::Unchecked),
        }
    }
}
