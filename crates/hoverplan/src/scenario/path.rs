//! What a scenario asks of the roadmap: its box, d_min, node count, start and goal as a
//! [`PathQuery`], and the roadmap stage run on its own environment and settings.

use super::{Scenario, ScenarioSettings};
use crate::env::Vec3;
use crate::roadmap::{self, PathQuery, PathResult, Roadmap, RoadmapError};
use std::time::{Duration, Instant};

impl ScenarioSettings {
    /// The roadmap query these settings make: `bounds_min`/`bounds_max`, `d_min`, `prm_nodes`,
    /// `start` and `goal`.
    pub fn path_query(&self) -> PathQuery {
        PathQuery {
            bounds: (self.bounds_min, self.bounds_max),
            d_min: self.d_min,
            nodes: self.prm_nodes,
            start: Vec3::from(self.start),
            goal: Vec3::from(self.goal),
        }
    }
}

impl Scenario {
    /// [`roadmap::find_path`] for this scenario with `seed`: its roadmap and its refined path
    /// from start to goal, within the scenario's own `time_limit` when it has one (else
    /// [`RoadmapError::Timeout`]).
    pub fn find_path(&self, seed: u64) -> (Roadmap, Result<PathResult, RoadmapError>) {
        let deadline = self.settings.time_limit.and_then(|t| deadline_after(Instant::now(), t));
        roadmap::find_path(&self.env, &self.settings.roadmap, &self.settings.path_query(), seed, deadline)
    }
}

/// `seconds` after `start`: at once for a negative span, and no deadline at all for one too
/// long for the clock (10¹⁹ s), never a panic.
pub(crate) fn deadline_after(start: Instant, seconds: f64) -> Option<Instant> {
    if seconds.is_nan() {
        return Some(start);
    }
    Duration::try_from_secs_f64(seconds.max(0.0)).ok().and_then(|d| start.checked_add(d))
}
