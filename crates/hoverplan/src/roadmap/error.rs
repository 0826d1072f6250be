//! The roadmap layer's error.

use super::graph::Disconnected;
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
    /// The time limit ran out in the roadmap stage (building, densifying, searching or
    /// refining), before a refined path was found.
    #[error("time limit reached in the roadmap stage ({nodes} nodes, no path yet)")]
    Timeout {
        /// Nodes in the roadmap when time ran out.
        nodes: usize,
    },
}
