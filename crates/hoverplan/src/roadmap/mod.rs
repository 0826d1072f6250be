//! The probabilistic roadmap (section III-B), its query (III-C) and Algorithm 1's refinement.
//!
//! [`find_path`] is the whole first half of the planner: build (or reuse) a roadmap, query it,
//! densify on failure, refine the pre-path.

mod graph;
mod refine;
mod sampler;
mod search;
mod settings;

pub use graph::{Disconnected, Edge, EdgeStatus, NodeId, PrePath, Roadmap};
pub use refine::{path_length, point_at_arc_length, refine, subdivide};
pub use settings::{EdgeChecking, RoadmapSettings};

use crate::env::{Environment, Vec3};
use crate::scenario::{Scenario, ScenarioSettings};
use std::time::Instant;
use thiserror::Error;

/// Errors of the roadmap layer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RoadmapError {
    /// No pre-path even after densifying to the cap.
    #[error("no path after trying {nodes} roadmap nodes ({draws} samples drawn): {why}")]
    NoPath {
        /// Nodes in the roadmap at the last attempt.
        nodes: usize,
        /// Samples drawn in all.
        draws: usize,
        /// Which side is disconnected.
        why: Disconnected,
    },
    /// The time limit ran out while densifying, before a pre-path was found.
    #[error("time limit reached while densifying the roadmap ({nodes} nodes, no path yet)")]
    Timeout {
        /// Nodes in the roadmap when time ran out.
        nodes: usize,
    },
}

/// The outcome of the roadmap stage: the pre-path, the refined path, and what it cost.
#[derive(Debug, Clone)]
pub struct PathResult {
    /// Q, start first, goal last.
    pub prepath: PrePath,
    /// Algorithm 1's refined path, start first, goal last.
    pub refined: Vec<Vec3>,
    /// Seconds spent sampling, connecting and densifying.
    pub build_s: f64,
    /// Seconds spent in queries (A* and lazy edge checks).
    pub query_s: f64,
    /// Seconds spent refining.
    pub refine_s: f64,
    /// Densification rounds that were needed.
    pub densify_rounds: usize,
}

/// Builds the scenario's roadmap from `seed`, finds and refines a path from start to goal,
/// densifying (doubling the nodes, up to `max_nodes_factor × prm_nodes`) while no path exists.
/// The roadmap is returned too, for display or further queries.
pub fn find_path(scenario: &Scenario, seed: u64) -> (Roadmap, Result<PathResult, RoadmapError>) {
    find_path_until(scenario, seed, None)
}

/// [`find_path`], giving up densifying once `deadline` has passed.
pub fn find_path_until(
    scenario: &Scenario,
    seed: u64,
    deadline: Option<Instant>,
) -> (Roadmap, Result<PathResult, RoadmapError>) {
    let set = &scenario.settings;
    let t0 = Instant::now();
    let mut map = scenario_roadmap(set, &scenario.env, seed);
    let mut build_s = t0.elapsed().as_secs_f64();
    let result =
        query_densifying_until(scenario, &mut map, Vec3::from(set.start), Vec3::from(set.goal), &mut build_s, deadline);
    (map, result)
}

/// The roadmap a scenario's settings ask for: its box, d_min, node count and roadmap settings,
/// the region of its start (for closed meshes) and `seed`.
pub fn scenario_roadmap(set: &ScenarioSettings, env: &Environment, seed: u64) -> Roadmap {
    Roadmap::build(
        env,
        (set.bounds_min, set.bounds_max),
        Some(Vec3::from(set.start)),
        set.d_min,
        set.prm_nodes,
        &set.roadmap,
        seed,
    )
}

/// Queries `map`, densifying it on failure; see [`find_path`].
pub fn query_densifying(
    scenario: &Scenario,
    map: &mut Roadmap,
    start: Vec3,
    goal: Vec3,
    build_s: &mut f64,
) -> Result<PathResult, RoadmapError> {
    query_densifying_until(scenario, map, start, goal, build_s, None)
}

/// [`query_densifying`], densifying no further once `deadline` has passed.
pub fn query_densifying_until(
    scenario: &Scenario,
    map: &mut Roadmap,
    start: Vec3,
    goal: Vec3,
    build_s: &mut f64,
    deadline: Option<Instant>,
) -> Result<PathResult, RoadmapError> {
    query_densifying_in(&scenario.settings, &scenario.env, map, start, goal, build_s, deadline)
}

/// [`query_densifying_until`] on an environment and settings given apart (a batch of queries
/// shares one environment).
pub fn query_densifying_in(
    set: &ScenarioSettings,
    env: &Environment,
    map: &mut Roadmap,
    start: Vec3,
    goal: Vec3,
    build_s: &mut f64,
    deadline: Option<Instant>,
) -> Result<PathResult, RoadmapError> {
    if let Some(e) = separated(set, env, map, start, goal) {
        return Err(e);
    }
    let mut query_s = 0.0;
    let mut rounds = 0;
    loop {
        let t = Instant::now();
        let q = map.query(env, start, goal);
        query_s += t.elapsed().as_secs_f64();
        match q {
            Ok(prepath) => return Ok(refined_result(set, env, prepath, *build_s, query_s, rounds)),
            Err(why) => {
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    return Err(RoadmapError::Timeout { nodes: map.nodes().len() });
                }
                let t = Instant::now();
                let _span = tracing::info_span!("densify", round = rounds + 1, nodes = map.nodes().len()).entered();
                tracing::info!(
                    round = rounds + 1,
                    nodes = map.nodes().len(),
                    "no pre-path yet ({why}); densifying the roadmap"
                );
                let added = map.densify(env, set.prm_nodes);
                *build_s += t.elapsed().as_secs_f64();
                if added == 0 {
                    return Err(RoadmapError::NoPath { nodes: map.nodes().len(), draws: map.draws(), why });
                }
                rounds += 1;
            }
        }
    }
}

/// A query of a roadmap shared read-only (a batch's): `map` as it is, and only if it has no path,
/// a private copy densified as [`query_densifying_in`] would.
pub fn query_shared(
    set: &ScenarioSettings,
    env: &Environment,
    map: &Roadmap,
    start: Vec3,
    goal: Vec3,
    deadline: Option<Instant>,
) -> Result<PathResult, RoadmapError> {
    if let Some(e) = separated(set, env, map, start, goal) {
        return Err(e);
    }
    let t = Instant::now();
    let first = map.query(env, start, goal);
    let query_s = t.elapsed().as_secs_f64();
    match first {
        Ok(prepath) => Ok(refined_result(set, env, prepath, 0.0, query_s, 0)),
        Err(_) => query_densifying_in(set, env, &mut map.clone(), start, goal, &mut 0.0, deadline),
    }
}

/// The no-path error when `same_region_only` and a closed mesh separates start from goal.
fn separated(
    set: &ScenarioSettings,
    env: &Environment,
    map: &Roadmap,
    start: Vec3,
    goal: Vec3,
) -> Option<RoadmapError> {
    (set.roadmap.same_region_only && !env.same_region(start, goal)).then(|| RoadmapError::NoPath {
        nodes: map.nodes().len(),
        draws: map.draws(),
        why: Disconnected::Separated,
    })
}

/// Algorithm 1 on a found pre-path, with the stage's timings so far.
/// A query of `map` whose search weighs height changes `climb` times ([`Roadmap::query_climbing`]),
/// refined; `None` when it finds no path (it densifies nothing).
pub fn query_climbing(
    set: &ScenarioSettings,
    env: &Environment,
    map: &Roadmap,
    start: Vec3,
    goal: Vec3,
    climb: f64,
) -> Option<PathResult> {
    let t = Instant::now();
    let prepath = map.query_climbing(env, start, goal, climb).ok()?;
    Some(refined_result(set, env, prepath, 0.0, t.elapsed().as_secs_f64(), 0))
}

fn refined_result(
    set: &ScenarioSettings,
    env: &Environment,
    prepath: PrePath,
    build_s: f64,
    query_s: f64,
    densify_rounds: usize,
) -> PathResult {
    let t = Instant::now();
    let refined = refine(env, &prepath.points, set.d_min, set.roadmap.d_incr(set.d_min));
    PathResult { prepath, refined, build_s, query_s, refine_s: t.elapsed().as_secs_f64(), densify_rounds }
}
