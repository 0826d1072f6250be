//! The probabilistic roadmap (section III-B), its query and Algorithm 1's refinement (III-C).

mod settings;

pub use settings::{EdgeChecking, RoadmapSettings};
