//! Reading a plan.json back for verification, trusting nothing in it: the format tag, the shapes
//! and every number are checked, and each failure names the key.

use crate::model::{Control, State, VehicleParams};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A plan.json that cannot be verified.
#[derive(Debug, Error)]
pub enum PlanFileError {
    /// The file could not be read.
    #[error("{}: cannot read plan file: {cause}", path.display())]
    Io {
        /// The plan file.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// Not JSON, truncated, or a key of the wrong type.
    #[error("{}: not a valid plan.json: {message}", path.display())]
    Parse {
        /// The plan file.
        path: PathBuf,
        /// serde_json's message (with line and column).
        message: String,
    },
    /// A key whose value cannot be a plan.
    #[error("{}: {key}: {reason}", path.display())]
    Invalid {
        /// The plan file.
        path: PathBuf,
        /// The offending key.
        key: String,
        /// Why.
        reason: String,
    },
}

/// The scenario block of plan.json.
#[derive(Debug, Clone, Deserialize)]
pub struct PlanScenario {
    /// Scenario name.
    pub name: String,
    /// Mesh source: a path, or `builtin:<name>`.
    pub mesh: String,
    /// Required clearance, m.
    pub d_min: f64,
    /// Start hover position.
    pub start: [f64; 3],
    /// Goal hover position.
    pub goal: [f64; 3],
    /// The scenario file the plan was made from, relative to the plan file's directory (absent
    /// for a built-in, a batch query's plan, or a file from an older version).
    #[serde(default)]
    pub file: Option<String>,
    /// tf, s.
    pub final_time: f64,
    /// N.
    pub horizon_steps: usize,
}

/// What the verifier needs from a plan.json.
#[derive(Debug, Clone, Deserialize)]
pub struct PlanFile {
    /// Must be "hoverplan.plan/1".
    pub format: String,
    /// The scenario the plan was made for.
    pub scenario: PlanScenario,
    /// The planner's status (not trusted).
    pub status: String,
    /// u_1..u_N.
    pub controls: Vec<Control>,
    /// t_0..t_N, s: checked against the controls' grid ([`PlanFile::check_against_rollout`]).
    #[serde(default)]
    pub times: Option<Vec<f64>>,
    /// The knot states x_0..x_N as stored (rows of any width here, so that a wrong one is named
    /// by [`PlanFile::check_against_rollout`] rather than refused as bad JSON).
    #[serde(default)]
    pub states: Option<Vec<Vec<f64>>>,
    /// Vehicle parameters used for planning (absent in files from older versions).
    #[serde(default)]
    pub vehicle: Option<VehicleParams>,
    /// The roadmap's pre-path (drawn by `view`; empty if absent).
    #[serde(default)]
    pub prepath: Vec<[f64; 3]>,
    /// The refined path (drawn by `view`; empty if absent).
    #[serde(default)]
    pub refined_path: Vec<[f64; 3]>,
    /// The roadmap (drawn by `view`; absent in files from older versions).
    #[serde(default)]
    pub roadmap: Option<PlanRoadmap>,
}

/// The roadmap block of plan.json.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct PlanRoadmap {
    /// Node positions.
    pub nodes: Vec<[f64; 3]>,
    /// Edges checked free, as node index pairs.
    pub edges: Vec<[u32; 2]>,
    /// Edges never checked.
    #[serde(default)]
    pub unchecked_edges: Vec<[u32; 2]>,
}

/// How far a stored knot state may lie from where the verifier's 1 ms integration flies the
/// knot before it under its interval's command (the first: from the start hover), in each
/// state's own unit (m, m/s, rad, N), relative to 1 + |value|: twice the solver's
/// `acceptable_violation` (1e-3), the largest defect a plan may end with. Converged plans of
/// the built-ins differ by at most 3e-6 (seeds 1..5, docs/performance.md).
pub const STATE_TOLERANCE: f64 = 2e-3;

/// How far stored times may lie from the controls' grid k · tf / N, s.
pub const TIME_TOLERANCE: f64 = 1e-9;

impl PlanFile {
    /// Compares the stored times and knot states with the grid of the controls and with the
    /// verifier's integration of them under `p` from `y0`, interval by interval: counts, row
    /// widths, order and values within [`TIME_TOLERANCE`] and [`STATE_TOLERANCE`]. The error
    /// says what differs, where and by how much.
    pub fn check_against_rollout(&self, p: &VehicleParams, y0: &State) -> Result<(), String> {
        let n = self.controls.len();
        let tf = self.scenario.final_time;
        let times = self.times.as_ref().ok_or("it has no times")?;
        if times.len() != n + 1 {
            return Err(format!("{} times for {n} intervals (expected {})", times.len(), n + 1));
        }
        for (k, t) in times.iter().enumerate() {
            let want = k as f64 * tf / n as f64;
            if (t - want).abs() > TIME_TOLERANCE * (1.0 + tf) || !t.is_finite() {
                return Err(format!("times[{k}] = {t}, but interval {k} of the {n} starts at {want} s"));
            }
        }
        let states = self.states.as_ref().ok_or("it has no states")?;
        if states.len() != n + 1 {
            return Err(format!("{} state rows for {n} intervals (expected {})", states.len(), n + 1));
        }
        const NAMES: [&str; 10] = ["x", "y", "z", "vx", "vy", "vz", "theta", "phi", "psi", "T"];
        for (k, row) in states.iter().enumerate() {
            if row.len() != 10 {
                return Err(format!("state row {k} has {} values (expected 10)", row.len()));
            }
            let flown = match k {
                0 => *y0,
                _ => {
                    let prev: State = std::array::from_fn(|i| states[k - 1][i]);
                    let h = tf / n as f64;
                    *super::dense_rollout(p, &prev, &self.controls[k - 1..k], h).last().expect("non-empty")
                }
            };
            for (i, (stored, flown)) in row.iter().zip(&flown).enumerate() {
                let gap = (stored - flown).abs();
                if gap.is_nan() || gap > STATE_TOLERANCE * (1.0 + flown.abs()) {
                    return Err(format!(
                        "states[{k}].{} = {stored}, but {} flies it to {flown} (off by {gap:.3e}, \
                         tolerance {STATE_TOLERANCE} · (1 + |value|))",
                        NAMES[i],
                        if k == 0 { "the start hover".to_string() } else { format!("interval {k}'s command") }
                    ));
                }
            }
        }
        Ok(())
    }

    /// Whether the plan's start and goal are `start` and `goal` (within 1e-9 m): else "the plan's
    /// start (x, y, z) differs from the scenario's (x, y, z)".
    pub fn check_endpoints(&self, start: [f64; 3], goal: [f64; 3]) -> Result<(), String> {
        for (what, a, b) in [("start", self.scenario.start, start), ("goal", self.scenario.goal, goal)] {
            if a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-9) {
                return Err(format!(
                    "the plan's {what} {} differs from the scenario's {}",
                    crate::env::fmt_point(a),
                    crate::env::fmt_point(b)
                ));
            }
        }
        Ok(())
    }

    /// Whether the plan file's own numbers agree with the scenario judging it: its `d_min`, its
    /// vehicle (when it records one), and its times and knot states with the verifier's
    /// integration of its controls from the start hover at `start`
    /// ([`PlanFile::check_against_rollout`]). The error is the reason, for "plan file
    /// inconsistent: ...".
    pub fn check_consistent(&self, d_min: f64, vehicle: &VehicleParams, start: [f64; 3]) -> Result<(), String> {
        if self.scenario.d_min != d_min {
            return Err(format!("scenario.d_min = {}, but the scenario's d_min is {d_min}", self.scenario.d_min));
        }
        if let Some(field) = self.vehicle.as_ref().and_then(|v| first_difference(v, vehicle)) {
            return Err(field);
        }
        self.check_against_rollout(vehicle, &crate::model::hover_state(vehicle, start, 0.0))
    }

    /// Reads and checks a plan.json.
    pub fn load(path: &Path) -> Result<Self, PlanFileError> {
        let text =
            std::fs::read_to_string(path).map_err(|cause| PlanFileError::Io { path: path.to_path_buf(), cause })?;
        Self::parse(&text, path)
    }

    /// Parses and checks plan.json text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, PlanFileError> {
        let f: PlanFile = crate::json::from_str(text)
            .map_err(|message| PlanFileError::Parse { path: path.to_path_buf(), message })?;
        let bad =
            |key: &str, reason: String| PlanFileError::Invalid { path: path.to_path_buf(), key: key.into(), reason };
        if f.format != "hoverplan.plan/1" {
            return Err(bad("format", format!("{:?} is not \"hoverplan.plan/1\"", f.format)));
        }
        let s = &f.scenario;
        if f.controls.len() != s.horizon_steps || s.horizon_steps == 0 {
            return Err(bad(
                "controls",
                format!(
                    "{} controls for scenario.horizon_steps = {} (no plan to verify?)",
                    f.controls.len(),
                    s.horizon_steps
                ),
            ));
        }
        if let Some((i, u)) = f.controls.iter().enumerate().find(|(_, u)| !u.iter().all(|v| v.is_finite())) {
            return Err(bad("controls", format!("interval {} has a non-finite command {u:?}", i + 1)));
        }
        if !(s.final_time.is_finite() && s.final_time > 0.0) {
            return Err(bad("scenario.final_time", format!("{} must be positive", s.final_time)));
        }
        crate::budget::rollout(s.final_time).check().map_err(|why| bad("scenario.final_time", why))?;
        if !(s.d_min.is_finite() && s.d_min > 0.0) {
            return Err(bad("scenario.d_min", format!("{} must be positive", s.d_min)));
        }
        if !s.start.iter().chain(&s.goal).all(|v| v.is_finite()) {
            return Err(bad("scenario.start/goal", "must be finite".into()));
        }
        for (key, pts) in [("prepath", &f.prepath), ("refined_path", &f.refined_path)] {
            if let Some(i) = pts.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
                return Err(bad(key, format!("point {i} is not finite")));
            }
        }
        if let Some(r) = &f.roadmap {
            if let Some(i) = r.nodes.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
                return Err(bad("roadmap.nodes", format!("node {i} is not finite")));
            }
            let n = r.nodes.len() as u32;
            for (key, edges) in [("roadmap.edges", &r.edges), ("roadmap.unchecked_edges", &r.unchecked_edges)] {
                if let Some(e) = edges.iter().find(|e| e[0] >= n || e[1] >= n) {
                    return Err(bad(key, format!("edge {e:?} names a node beyond the {n} nodes")));
                }
            }
        }
        if let Some(v) = &f.vehicle {
            v.validate().map_err(|e| bad("vehicle", e.to_string()))?;
        }
        Ok(f)
    }
}

/// The first vehicle parameter in which the plan file's vehicle differs from the scenario's, as
/// "vehicle.NAME = plan's, but the scenario's is scenario's".
fn first_difference(plan: &VehicleParams, scenario: &VehicleParams) -> Option<String> {
    let (a, b) = (serde_json::to_value(plan).ok()?, serde_json::to_value(scenario).ok()?);
    let (a, b) = (a.as_object()?, b.as_object()?);
    b.iter().find(|(k, v)| a.get(*k) != Some(v)).map(|(k, v)| {
        let mine = a.get(k).map(|x| x.to_string()).unwrap_or_else(|| "absent".into());
        format!("vehicle.{k} = {mine}, but the scenario's is {v}")
    })
}
