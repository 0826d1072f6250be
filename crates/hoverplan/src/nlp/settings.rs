//! NLP and solver settings: the `[solver]` section of a scenario file, with its tuning groups
//! (`[solver.trust_region]`, …; see `tuning`).

use super::tuning::{
    is_default, ElasticSettings, LineSearchSettings, ProjectionSettings, TerminationSettings, TranscriptionSettings,
    TrustRegionSettings,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which segments carry the collision constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CollisionMode {
    /// The paper's: one constraint per interval on the chord between its knots.
    Paper,
    /// On the chords between consecutive RK4 sub-step states, with d_min enlarged by a bound on
    /// how far the flown curve can leave such a chord, so the flown path keeps d_min.
    Flown,
}

/// What the collision constraint measures on a segment that touches or crosses the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Contact {
    /// The paper's −distβ: the distance from the segment's midpoint to a reference segment
    /// (L_ref in paper mode; the nearest refined-path segment in flown mode). It jumps at
    /// contact, and in paper mode vanishes when the midpoint lies on L_ref (its Fig. 4).
    Guide,
    /// −(depth + min(1, depth / 1 mm) · distβ): the pull of `guide` toward L_ref, faded in over
    /// the first millimetre of the segment's deepest crossing, plus that depth (`depth`'s
    /// measure). Continuous across contact, where both terms start at 0, and never without a
    /// direction out, even where the midpoint lies on L_ref; the depth is per triangle, so
    /// open soups work as well as closed meshes (`[solver.transcription] ramp_depth`).
    #[serde(rename = "guide-ramp")]
    GuideRamp,
    /// −depth: how far the segment must move to stop crossing each triangle it crosses (its
    /// nearer end point back to the plane, or the crossing point out through an edge).
    /// Continuous across contact, never without a direction out; per triangle, so open soups
    /// work as well as closed meshes.
    Depth,
}

/// How the NLP's first iterate is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialGuess {
    /// The paper's: knots spread along the refined path by arc length, at hover.
    Paper,
    /// The refined path at constant speed, and the commands of eq. 1 linearized about hover
    /// that follow it best in least squares, ending at rest at the goal: knots and commands
    /// nearly satisfy the dynamics (`plan::tracking_guess`).
    Tracking,
    /// The tracking guess's commands moved by a few convex QPs to the linearized model's least
    /// effort that keeps the sampled flight clear of the mesh (`plan::Problem` with `InitialGuess::Effort`): the
    /// NLP starts near its optimum; along the cheaper (by that guess) of the roadmap's shortest
    /// path and a climb-averse one. Over seeds 1..100 it takes 65–68 % off the paper guess's SQP
    /// iterations on MAZE and TWOSTOREY, but CAVE's plans' J is 3.2 % poorer at the median than
    /// the tracking guess's: see the README.
    Effort,
}

/// Which solver runs the NLP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// hoverplan's own SQP (`nlp::sqp`).
    Sqp,
    /// IPOPT, the paper's solver, through its C interface (`nlp::ipopt`); only in builds with
    /// the cargo feature `ipopt`. It solves the fixed-structure form of the same NLP
    /// (`nlp::fixed`) with a limited-memory Hessian.
    Ipopt,
}

impl Backend {
    /// The name plan.json's `solver.name` carries.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Sqp => "sqp",
            Backend::Ipopt => "ipopt",
        }
    }
}

/// Which solver runs the SQP's QP subproblems (`[solver] qp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QpBackend {
    /// Ours: a primal-dual interior point over the stage structure (`nlp::qp::StagewiseQp`).
    Stagewise,
    /// clarabel's general sparse interior point (`nlp::qp::ClarabelQp`), the test oracle and,
    /// until the stagewise solver passes every oracle and regression test, the default.
    #[default]
    Clarabel,
}

impl QpBackend {
    /// The name plan.json's `solver.qp` carries.
    pub fn name(self) -> &'static str {
        match self {
            QpBackend::Stagewise => "stagewise",
            QpBackend::Clarabel => "clarabel",
        }
    }
}

/// The Hessian the IPOPT backend is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IpoptHessian {
    /// The Lagrangian's Hessian with the dynamics' curvature (the SQP's blocks, not made
    /// convex: IPOPT corrects the inertia itself) and the collision rows' curvature left out.
    Dynamics,
    /// IPOPT's own limited-memory BFGS approximation (`hessian_approximation limited-memory`).
    LimitedMemory,
}

/// The value of one IPOPT option, as IPOPT types it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum IpoptOption {
    /// An integer option (`max_iter = 500`).
    Int(i64),
    /// A numeric option (`tol = 1e-8`; write `100.0`, not `100`, for a number).
    Num(f64),
    /// A string option (`mu_strategy = "monotone"`).
    Str(String),
}

/// Settings of the transcription and of the SQP solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// The solver: `sqp` (ours, the default) or `ipopt`.
    pub backend: Backend,
    /// The SQP's QP solver: `stagewise` (ours) or `clarabel`.
    pub qp: QpBackend,
    /// With `backend = "ipopt"`: the Hessian it gets, `dynamics` or `limited-memory`.
    pub ipopt_hessian: IpoptHessian,
    /// With `backend = "ipopt"`: IPOPT options by name, set after hoverplan's own (so they
    /// override them), e.g. `[solver.ipopt_options]` with `mu_strategy = "monotone"`. IPOPT
    /// itself checks names and values when the solve starts.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub ipopt_options: BTreeMap<String, IpoptOption>,
    /// Collision constraint placement.
    pub collision: CollisionMode,
    /// The measure in contact: `guide-ramp` (default), `guide` (the paper's distβ) or `depth`.
    pub contact: Contact,
    /// The first iterate: `tracking` by default (the paper's guess is its fallback); fewer
    /// iterations and fallbacks on MAZE and CAVE than from the paper's (see docs/experiments.md).
    pub initial_guess: InitialGuess,
    /// When the solve from `initial_guess` gives no verified plan, solve once more from the
    /// other guess.
    pub fallback_guess: bool,
    /// Flown mode: when no guess gives a verified plan, solve from each guess once more with
    /// collision rows on the gaps between an interval's end and its knot, where they cross the
    /// mesh (a knot left across a wall otherwise lets the closing defect tunnel through it).
    pub gap_fallback: bool,
    /// SQP iteration limit.
    pub max_iterations: usize,
    /// Largest dynamics defect accepted at convergence (m, m/s, rad, N).
    pub tol_violation: f64,
    /// Largest collision-constraint violation accepted at convergence, m. The verifier checks
    /// the true d_min on the flown curve independently; in flown mode the required distance
    /// already carries the deviation margin.
    pub tol_clearance: f64,
    /// Convergence when the step's largest component falls below this.
    pub tol_step: f64,
    /// Acceptable convergence when the constraints hold and J fell by less than this fraction
    /// over the last `termination.stall_window` iterations (and rose by at most
    /// `termination.stall_rise`): near a wall the SQP can go on sliding the path along it for
    /// dozens of tiny steps (see docs/experiments.md).
    pub tol_objective: f64,
    /// Convergence when the KKT stationarity residual ‖∇J + Aᵀλ + Cᵀμ‖∞ falls below this (with
    /// the constraints within `tol_violation`).
    pub tol_stationarity: f64,
    /// When no step decreases the merit function (or the iteration limit is reached), the point
    /// still counts as converged to an acceptable level (status `acceptable`) if every defect
    /// and collision violation is within this and the stationarity within
    /// `acceptable_stationarity`; the verifier then decides with the true d_min. 0 turns it off.
    pub acceptable_violation: f64,
    /// See `acceptable_violation`.
    pub acceptable_stationarity: f64,
    /// Collision constraints whose segment is farther than d_min + this from the mesh are left
    /// out of the QP (they are still evaluated every iteration), m.
    pub screen_margin: f64,
    /// Proximal term added to the Hessian (it carries no constraint curvature), for a strictly
    /// convex QP.
    pub regularization: f64,
    /// Initial ℓ1 penalty ρ of the elastic slacks (raised as `[solver.elastic]` says). Small, so
    /// the first QPs, whose linearized defects the trust region cannot close, trade closing them
    /// against J instead of closing them at any cost in J (see docs/experiments.md, and
    /// `fallback_penalty`).
    pub penalty: f64,
    /// When every attempt (guesses, gap rows) fails, one more from `initial_guess` with this
    /// initial penalty; 0 turns it off. The large penalty closes the defects first, whatever
    /// the cost in J, which rescues seeds that the small one lets drift into a wall.
    pub fallback_penalty: f64,
    /// When a full step falls short of the model's predicted merit decrease (ratio ≤
    /// `line_search.correction_ratio`), try it once more with the second-order correction of the
    /// defects and collision rows it leaves violated (`nlp::soc`), against the Maratos effect.
    /// Off by default: fewer iterations, but slower plans (see docs/experiments.md).
    pub second_order_correction: bool,
    /// When J has stalled by the `tol_objective` test while the violation is still above the
    /// tolerances but within `projection.max_violation`, take up to `projection.steps` Newton
    /// steps from x onto the linearized constraints (the least-change correction of
    /// `second_order_correction`) and, if they reach the tolerances at a J at most
    /// `projection.max_rise` higher, stop there as converged; without it the SQP creeps on with a
    /// small trust region (see docs/experiments.md).
    pub project_stalled: bool,
    /// `[solver.trust_region]`: the trust region's radius and its updates.
    #[serde(skip_serializing_if = "is_default")]
    pub trust_region: TrustRegionSettings,
    /// `[solver.line_search]`: the merit function and the backtracking.
    #[serde(skip_serializing_if = "is_default")]
    pub line_search: LineSearchSettings,
    /// `[solver.elastic]`: the elastic QP's hard defects and its penalty's updates.
    #[serde(skip_serializing_if = "is_default")]
    pub elastic: ElasticSettings,
    /// `[solver.termination]`: the stall and collapse tests.
    #[serde(skip_serializing_if = "is_default")]
    pub termination: TerminationSettings,
    /// `[solver.projection]`: the Newton steps of `project_stalled`.
    #[serde(skip_serializing_if = "is_default")]
    pub projection: ProjectionSettings,
    /// `[solver.transcription]`: which collision rows each interval contributes, and the
    /// contact ramp.
    #[serde(skip_serializing_if = "is_default")]
    pub transcription: TranscriptionSettings,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            backend: Backend::Sqp,
            qp: QpBackend::default(),
            ipopt_hessian: IpoptHessian::Dynamics,
            ipopt_options: BTreeMap::new(),
            collision: CollisionMode::Flown,
            contact: Contact::GuideRamp,
            initial_guess: InitialGuess::Tracking,
            fallback_guess: true,
            gap_fallback: true,
            max_iterations: 200,
            tol_violation: 1e-6,
            tol_clearance: 1e-4,
            tol_step: 1e-8,
            tol_stationarity: 1e-6,
            acceptable_violation: 1e-3,
            acceptable_stationarity: 1e-4,
            tol_objective: 3e-3,
            screen_margin: 1.0,
            regularization: 1e-6,
            penalty: 0.03,
            fallback_penalty: 100.0,
            second_order_correction: false,
            project_stalled: true,
            trust_region: TrustRegionSettings::default(),
            line_search: LineSearchSettings::default(),
            elastic: ElasticSettings::default(),
            termination: TerminationSettings::default(),
            projection: ProjectionSettings::default(),
            transcription: TranscriptionSettings::default(),
        }
    }
}

impl SolverSettings {
    /// Checks each setting, the tuning groups' too ([`super::TuningError`]); the error names the
    /// key and the value.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let pos = |k: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((k, format!("{v} (must be positive)")))
            }
        };
        if self.backend == Backend::Ipopt && !cfg!(feature = "ipopt") {
            return Err((
                "solver.backend",
                "ipopt (this build has no IPOPT backend: build with `--features ipopt`, which needs IPOPT's C library, \
                 Debian package coinor-libipopt-dev)"
                    .into(),
            ));
        }
        for (name, value) in &self.ipopt_options {
            let ok_name = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            if !ok_name {
                return Err(("solver.ipopt_options", format!("{name:?} (an IPOPT option name: letters, digits, _)")));
            }
            let ok = match value {
                IpoptOption::Int(v) => i32::try_from(*v).is_ok(),
                IpoptOption::Num(v) => v.is_finite(),
                IpoptOption::Str(v) => !v.contains('\0'),
            };
            if !ok {
                return Err((
                    "solver.ipopt_options",
                    format!("{name} = {value:?} (IPOPT takes a 32-bit integer, a finite number or a string)"),
                ));
            }
        }
        if self.max_iterations == 0 {
            return Err(("solver.max_iterations", "0 (must be at least 1)".into()));
        }
        pos("solver.tol_violation", self.tol_violation)?;
        pos("solver.tol_clearance", self.tol_clearance)?;
        pos("solver.tol_step", self.tol_step)?;
        pos("solver.tol_stationarity", self.tol_stationarity)?;
        for (key, v) in [
            ("solver.acceptable_violation", self.acceptable_violation),
            ("solver.acceptable_stationarity", self.acceptable_stationarity),
            ("solver.fallback_penalty", self.fallback_penalty),
            ("solver.screen_margin", self.screen_margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((key, format!("{v} (must be ≥ 0)")));
            }
        }
        pos("solver.tol_objective", self.tol_objective)?;
        pos("solver.regularization", self.regularization)?;
        pos("solver.penalty", self.penalty)?;
        self.trust_region.validate()?;
        self.line_search.validate()?;
        self.elastic.validate()?;
        self.termination.validate()?;
        self.projection.validate()?;
        self.transcription.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tuning_groups_parse_beside_the_old_keys_round_trip_and_stay_out_at_their_defaults() {
        // The defaults write no tuning table: a scenario file reads as before.
        let text = toml::to_string(&SolverSettings::default()).unwrap();
        assert!(!text.contains('['), "{text}");
        let set: SolverSettings = toml::from_str("penalty = 100.0\n[trust_region]\ngrow_ratio = 0.5\n").unwrap();
        assert_eq!((set.penalty, set.trust_region.grow_ratio), (100.0, 0.5));
        assert_eq!(set.trust_region.max_radius, TrustRegionSettings::default().max_radius);
        let text = toml::to_string(&set).unwrap();
        assert!(text.contains("[trust_region]") && !text.contains("[line_search]"), "{text}");
        assert_eq!(toml::from_str::<SolverSettings>(&text).unwrap(), set);
        assert!(toml::from_str::<SolverSettings>("[elastic]\nhard = 1e-3\n").is_err(), "unknown keys are refused");
        // A group's values are validated with the rest.
        let bad = SolverSettings {
            line_search: LineSearchSettings { backtrack: 1.0, ..Default::default() },
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err(), ("solver.line_search.backtrack", "1 (must be in (0, 1))".into()));
    }
}
