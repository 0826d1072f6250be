//! Many start/goal queries on one world: the environment and one roadmap per seed are built
//! once and shared read-only (`Send + Sync`) by queries planned in parallel. Each query is
//! deterministic given its seed: its answer does not depend on the other queries, their order or
//! the thread count (a lazy roadmap's cached edge checks are pure functions of the geometry, and
//! a query that must densify does so on its own copy).
//!
//! A batch of any size runs in bounded memory: [`Batch::prepare`] builds the roadmaps a chunk of
//! queries needs and forgets the least recently used beyond a count (a roadmap is rebuilt
//! identically from its seed if a later query needs it again), so the CLI streams a million
//! queries chunk by chunk, writing each chunk's plans in input order as it finishes.

use super::pipeline::{solve_deadline, solve_path};
use super::report::{Plan, PlanStatus, RoadmapSketch};
use crate::roadmap::{build_roadmap, query_shared, Roadmap};
use crate::scenario::{validate_against, Scenario, ScenarioSettings};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

/// One query of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Query {
    /// Start hover position.
    pub start: [f64; 3],
    /// Goal hover position.
    pub goal: [f64; 3],
    /// Seed of the roadmap it is answered on (default: the scenario's).
    pub seed: Option<u64>,
}

/// What a batch shares, and how long building it took.
pub struct Batch<'a> {
    scenario: &'a Scenario,
    /// Each seed's roadmap, with the number of the [`prepare`](Batch::prepare) call that last
    /// needed it.
    roadmaps: BTreeMap<u64, (Roadmap, u64)>,
    /// Calls of `prepare` so far.
    round: u64,
    /// Seconds spent building the roadmaps.
    pub build_s: f64,
}

impl<'a> Batch<'a> {
    /// Builds one roadmap for each seed the queries use (sampled as for the scenario's own start,
    /// so the same-region rule of closed meshes refers to the scenario's start).
    pub fn new(scenario: &'a Scenario, queries: &[Query]) -> Self {
        let mut batch = Batch { scenario, roadmaps: BTreeMap::new(), round: 0, build_s: 0.0 };
        batch.prepare(queries, usize::MAX);
        batch
    }

    /// Builds the roadmaps `queries` need that the batch does not hold, then forgets the least
    /// recently needed ones beyond `keep` (never one these queries need).
    pub fn prepare(&mut self, queries: &[Query], keep: usize) {
        let t = Instant::now();
        self.round += 1;
        let set = &self.scenario.settings;
        for seed in queries.iter().map(|q| q.seed.unwrap_or(set.seed)) {
            let entry = self
                .roadmaps
                .entry(seed)
                .or_insert_with(|| (build_roadmap(&self.scenario.env, &set.roadmap, &set.path_query(), seed), 0));
            entry.1 = self.round;
        }
        if self.roadmaps.len() > keep {
            let mut ages: Vec<(u64, u64)> = self.roadmaps.iter().map(|(s, (_, r))| (*r, *s)).collect();
            ages.sort_unstable();
            let excess = self.roadmaps.len() - keep;
            for (round, seed) in ages.into_iter().take(excess) {
                if round < self.round {
                    self.roadmaps.remove(&seed);
                }
            }
        }
        self.build_s += t.elapsed().as_secs_f64();
    }

    /// The plan of a query that could not be read (a bad row of a queries file): status
    /// `invalid` with `reason`, the rest as for any plan of this batch.
    pub fn invalid(&self, seed: Option<u64>, reason: String) -> Plan {
        let set = &self.scenario.settings;
        let mut plan = Plan::empty(set, seed.unwrap_or(set.seed));
        plan.status = PlanStatus::Invalid;
        plan.message = Some(reason);
        plan
    }

    /// Plans every query, in parallel, returned in input order. A bad query (outside the box,
    /// too close to the mesh, not finite) gets status `invalid` with the reason; the others go
    /// on.
    pub fn plan_all(&self, queries: &[Query]) -> Vec<Plan> {
        queries.par_iter().map(|q| self.plan_one(q)).collect()
    }

    /// The scenario's settings with the query's start and goal: what its plan was made with.
    fn settings_for(&self, q: &Query) -> ScenarioSettings {
        let mut set = self.scenario.settings.clone();
        set.start = q.start;
        set.goal = q.goal;
        set
    }

    /// Plans one query on the shared roadmap of its seed.
    pub fn plan_one(&self, q: &Query) -> Plan {
        let t0 = Instant::now();
        let set = self.settings_for(q);
        let seed = q.seed.unwrap_or(self.scenario.settings.seed);
        let mut plan = Plan::empty(&set, seed);
        let env = &self.scenario.env;
        if let Err(e) = validate_against(&set, env, "query") {
            plan.status = PlanStatus::Invalid;
            plan.message = Some(e.to_string());
            return plan;
        }
        let Some((shared, _)) = self.roadmaps.get(&seed) else {
            plan.status = PlanStatus::Invalid;
            plan.message = Some(format!("seed {seed}: no roadmap was built for it (not among the batch's queries)"));
            return plan;
        };
        let deadline = solve_deadline(&set, t0);
        // The shared roadmap first; a private copy is densified only if it has no path.
        let path = query_shared(env, &set.roadmap, &set.path_query(), shared, deadline);
        plan.roadmap = RoadmapSketch::default();
        solve_path(&set, env, plan, t0, deadline, path, None)
    }
}
