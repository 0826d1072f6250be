//! The probabilistic roadmap (section III-B), its query (III-C) and Algorithm 1's refinement.
//!
//! [`find_path`] is the whole first half of the planner: build (or reuse) a roadmap, query it,
//! densify on failure, refine the pre-path. It is asked by a [`PathQuery`] (box, d_min, nodes,
//! start, goal) with [`RoadmapSettings`], on an environment: this layer knows no scenario.
//!
//! - `settings.rs`: the `[roadmap]` section ([`RoadmapSettings`], [`EdgeChecking`]);
//! - `sampler.rs`: seeded sampling with clearance and same-region rejection;
//! - `graph.rs`: the graph ([`Roadmap`], typed [`NodeId`]), kNN connection, eager or lazy edge
//!   checks, densification, [`PrePath`];
//! - `search.rs`: A*;
//! - `refine.rs`: Algorithm 1 ([`refine`], [`subdivide`]);
//! - `query.rs`: the stage as the pipeline runs it ([`find_path`], shared and climb-averse
//!   queries, [`PathResult`]);
//! - `error.rs`: [`RoadmapError`].

mod error;
mod graph;
mod query;
mod refine;
mod sampler;
mod search;
mod settings;

pub use error::RoadmapError;
pub use graph::{Disconnected, Edge, EdgeStatus, NodeId, PrePath, Roadmap};
pub use query::{build_roadmap, find_path, PathQuery, PathResult};
pub(crate) use query::{query_climbing, query_shared};
pub use refine::{refine, subdivide};
pub use settings::{EdgeChecking, RoadmapSettings};
