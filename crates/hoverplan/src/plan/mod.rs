//! The pipeline: scenario → roadmap → pre-path → refined path → initial guess → NLP → verified
//! plan.
//!
//! One concept per file:
//! - `pipeline.rs`: [`plan`], the whole pipeline for one scenario and seed, and the part after
//!   the roadmap that batches share;
//! - `planner.rs`: [`Planner`], the same pipeline with options (seed, time limit, threads);
//! - `report.rs`: what it returns: [`Plan`], [`PlanStatus`], [`Timings`], [`SolverSummary`],
//!   [`Attempt`], [`RoadmapSketch`];
//! - `problem.rs`: [`Problem`], the one builder of a plan's NLP and its first iterate;
//! - `guess.rs`: the paper's guess and the tracking guess; `axis.rs`: the hover-linearized axis
//!   model they are fitted on; `descent.rs`: the effort guess's descent;
//! - `homotopy.rs`: the effort guess's choice between the shortest and a climb-averse path;
//! - `attempts.rs`: the solves tried in turn (fallback guess, gap rows, large penalty) and what
//!   each outcome says;
//! - `batch.rs`, `min_time.rs`, `fly.rs`: many queries on shared roadmaps ([`Batch`]), minimum
//!   time ([`min_time`]), receding-horizon flight ([`fly`]);
//! - `export.rs`: plan.json ([`plan_json`]) and the trajectory CSV.
//!
//! Within `plan/` dependencies run one way too: `axis` ← `descent` ← `guess` ← `problem` ←
//! `homotopy`, `attempts` ← `pipeline` ← `planner`, `batch`, `min_time`; `fly` builds on
//! `problem` and `guess`, `export` reads `report` (checked by `tests/it/layers.rs`).

mod attempts;
mod axis;
mod batch;
mod descent;
mod export;
mod fly;
mod guess;
mod homotopy;
mod min_time;
mod pipeline;
mod planner;
mod problem;
mod report;

pub use batch::{Batch, Query};
pub use export::{plan_json, sample_flight, write_csv};
pub use fly::{fly, Flight, FlyOptions, Replan, MIN_REPLAN_BUDGET};
pub use min_time::{min_time, MinTimeOptions, Probe};
pub use pipeline::plan;
pub use planner::Planner;
pub use problem::{Guess, Problem};
pub use report::{Attempt, Plan, PlanStatus, RoadmapSketch, SolverSummary, Timings};
