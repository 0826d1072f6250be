//! The roadmap stage as the pipeline runs it: build (or reuse) a roadmap for a [`PathQuery`],
//! query it, densify on failure, refine the pre-path (Algorithm 1).
//!
//! It takes the environment, the roadmap settings and the query, never a scenario: the scenario
//! layer, above this one, turns its settings into a query (`ScenarioSettings::path_query`).

use super::error::RoadmapError;
use super::graph::{Disconnected, PrePath, Roadmap};
use super::refine::refine_until;
use super::settings::RoadmapSettings;
use crate::env::{Environment, Vec3};
use std::time::Instant;

/// What the roadmap stage is asked: the box it samples, the clearance its nodes, edges and
/// refined path keep, how many nodes it samples (and densifies by), and the start and goal it
/// joins. The roadmap's nodes are sampled in the region of `start` (closed meshes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathQuery {
    /// Smallest and largest corner of the sampling box, m.
    pub bounds: ([f64; 3], [f64; 3]),
    /// Minimum clearance, m.
    pub d_min: f64,
    /// Roadmap nodes to sample, and to add per densification round.
    pub nodes: usize,
    /// Start position.
    pub start: Vec3,
    /// Goal position.
    pub goal: Vec3,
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

/// Builds the query's roadmap from `seed`, finds and refines a path from start to goal,
/// densifying (doubling the nodes, up to `max_nodes_factor × nodes`) while no path exists and
/// `deadline` (if any) has not passed. The roadmap is returned too, for display or further
/// queries.
pub fn find_path(
    env: &Environment,
    set: &RoadmapSettings,
    q: &PathQuery,
    seed: u64,
    deadline: Option<Instant>,
) -> (Roadmap, Result<PathResult, RoadmapError>) {
    let t0 = Instant::now();
    let mut map = Roadmap::build_until(env, q.bounds, Some(q.start), q.d_min, q.nodes, set, seed, deadline);
    let mut build_s = t0.elapsed().as_secs_f64();
    let result = query_densifying(env, set, q, &mut map, &mut build_s, deadline);
    (map, result)
}

/// The roadmap a query asks for: its box, d_min and node count, the region of its start (for
/// closed meshes), the roadmap settings and `seed`.
pub fn build_roadmap(env: &Environment, set: &RoadmapSettings, q: &PathQuery, seed: u64) -> Roadmap {
    Roadmap::build(env, q.bounds, Some(q.start), q.d_min, q.nodes, set, seed)
}

/// Queries `map` for the query's start and goal, densifying it on failure (no further once
/// `deadline` has passed); `build_s` accumulates the densification time. See [`find_path`].
pub fn query_densifying(
    env: &Environment,
    set: &RoadmapSettings,
    q: &PathQuery,
    map: &mut Roadmap,
    build_s: &mut f64,
    deadline: Option<Instant>,
) -> Result<PathResult, RoadmapError> {
    if let Some(e) = separated(env, set, q, map) {
        return Err(e);
    }
    map.set_deadline(deadline);
    let mut query_s = 0.0;
    let mut rounds = 0;
    loop {
        let t = Instant::now();
        let found = map.query(env, q.start, q.goal);
        query_s += t.elapsed().as_secs_f64();
        match found {
            Ok(prepath) => {
                return refined_result(env, set, q, prepath, *build_s, query_s, rounds, deadline)
                    .ok_or(RoadmapError::Timeout { nodes: map.nodes().len() })
            }
            Err(why) => {
                if why == Disconnected::OutOfTime || map.out_of_time() {
                    return Err(RoadmapError::Timeout { nodes: map.nodes().len() });
                }
                let t = Instant::now();
                let _span = tracing::info_span!("densify", round = rounds + 1, nodes = map.nodes().len()).entered();
                tracing::info!(
                    round = rounds + 1,
                    nodes = map.nodes().len(),
                    "no pre-path yet ({why}); densifying the roadmap"
                );
                let added = map.densify(env, q.nodes);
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
/// a private copy densified as [`query_densifying`] would.
pub fn query_shared(
    env: &Environment,
    set: &RoadmapSettings,
    q: &PathQuery,
    map: &Roadmap,
    deadline: Option<Instant>,
) -> Result<PathResult, RoadmapError> {
    if let Some(e) = separated(env, set, q, map) {
        return Err(e);
    }
    let t = Instant::now();
    let first = map.query(env, q.start, q.goal);
    let query_s = t.elapsed().as_secs_f64();
    match first {
        Ok(prepath) => refined_result(env, set, q, prepath, 0.0, query_s, 0, deadline)
            .ok_or(RoadmapError::Timeout { nodes: map.nodes().len() }),
        Err(_) => query_densifying(env, set, q, &mut map.clone(), &mut 0.0, deadline),
    }
}

/// A query of `map` whose search weighs height changes `climb` times ([`Roadmap::query_climbing`]),
/// refined; `None` when it finds no path (it densifies nothing).
pub fn query_climbing(
    env: &Environment,
    set: &RoadmapSettings,
    q: &PathQuery,
    map: &Roadmap,
    climb: f64,
) -> Option<PathResult> {
    let t = Instant::now();
    let prepath = map.query_climbing(env, q.start, q.goal, climb).ok()?;
    refined_result(env, set, q, prepath, 0.0, t.elapsed().as_secs_f64(), 0, map.deadline())
}

/// The no-path error when `same_region_only` and a closed mesh separates start from goal.
fn separated(env: &Environment, set: &RoadmapSettings, q: &PathQuery, map: &Roadmap) -> Option<RoadmapError> {
    (set.same_region_only && !env.same_region(q.start, q.goal)).then(|| RoadmapError::NoPath {
        nodes: map.nodes().len(),
        draws: map.draws(),
        why: Disconnected::Separated,
    })
}

/// Algorithm 1 on a found pre-path, with the stage's timings so far; `None` when `deadline`
/// passed first.
fn refined_result(
    env: &Environment,
    set: &RoadmapSettings,
    q: &PathQuery,
    prepath: PrePath,
    build_s: f64,
    query_s: f64,
    densify_rounds: usize,
    deadline: Option<Instant>,
) -> Option<PathResult> {
    let t = Instant::now();
    let refined = refine_until(env, &prepath.points, q.d_min, set.d_incr(q.d_min), deadline)?;
    Some(PathResult { prepath, refined, build_s, query_s, refine_s: t.elapsed().as_secs_f64(), densify_rounds })
}
