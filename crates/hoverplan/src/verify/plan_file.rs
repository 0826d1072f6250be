//! Reading a plan.json back for verification, trusting nothing in it: the format tag, the shapes
//! and every number are checked, and each failure names the key.

use crate::model::{Control, VehicleParams};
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

impl PlanFile {
    /// Reads and checks a plan.json.
    pub fn load(path: &Path) -> Result<Self, PlanFileError> {
        let text =
            std::fs::read_to_string(path).map_err(|cause| PlanFileError::Io { path: path.to_path_buf(), cause })?;
        Self::parse(&text, path)
    }

    /// Parses and checks plan.json text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, PlanFileError> {
        let f: PlanFile = serde_json::from_str(text)
            .map_err(|e| PlanFileError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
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
