//! Roadmap settings: the `[roadmap]` section of a scenario file.

use serde::{Deserialize, Serialize};

/// How roadmap edges are checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeChecking {
    /// Check every kNN edge while building (the paper's PRM).
    Eager,
    /// Check only edges on candidate paths, delete the bad ones and search again.
    Lazy,
}

/// Settings of the probabilistic roadmap and of Algorithm 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoadmapSettings {
    /// Each node is joined to its `k_neighbors` nearest neighbours.
    pub k_neighbors: usize,
    /// Optional connection radius in m: neighbours farther than this are not joined.
    pub radius: Option<f64>,
    /// Eager or lazy edge checking.
    pub edges: EdgeChecking,
    /// Densification stops once the roadmap holds this many times `prm_nodes` nodes.
    pub max_nodes_factor: f64,
    /// Sampling gives up after this many draws per wanted node (the box may be all obstacle).
    pub max_draws_per_node: usize,
    /// Algorithm 1's subdivision length d_incr in m; `None` means d_min / 2.
    pub d_incr: Option<f64>,
    /// On a closed mesh, reject samples on the other side of the surface from the start (they
    /// can never join its path). No effect on open triangle soups.
    pub same_region_only: bool,
    /// The share of each densification round's new nodes drawn by the bridge test (midpoints
    /// of short segments whose ends both lie within d_min of the mesh: doorways and gaps), the
    /// rest uniformly; 0 densifies uniformly. The first roadmap is always uniform, as the
    /// paper's. Measured in docs/performance.md ("The world suite").
    pub bridge_fraction: f64,
    /// The bridge test's longest bridge in m; `None` means 4 d_min (a wall of thickness up to
    /// about 2 d_min, fattened by d_min on each side, can be straddled).
    pub bridge_length: Option<f64>,
}

impl Default for RoadmapSettings {
    fn default() -> Self {
        RoadmapSettings {
            k_neighbors: 12,
            radius: None,
            edges: EdgeChecking::Lazy,
            max_nodes_factor: 8.0,
            max_draws_per_node: 1000,
            d_incr: None,
            same_region_only: true,
            bridge_fraction: 0.5,
            bridge_length: None,
        }
    }
}

impl RoadmapSettings {
    /// Checks each setting; the error names the key and the value.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if self.k_neighbors == 0 {
            return Err(("roadmap.k_neighbors", "0 (must be at least 1)".into()));
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(("roadmap.radius", format!("{r} (must be positive)")));
            }
        }
        if !(self.max_nodes_factor.is_finite() && self.max_nodes_factor >= 1.0) {
            return Err(("roadmap.max_nodes_factor", format!("{} (must be at least 1)", self.max_nodes_factor)));
        }
        if self.max_draws_per_node == 0 {
            return Err(("roadmap.max_draws_per_node", "0 (must be at least 1)".into()));
        }
        if let Some(d) = self.d_incr {
            if !(d.is_finite() && d > 0.0) {
                return Err(("roadmap.d_incr", format!("{d} (must be positive)")));
            }
        }
        if !(self.bridge_fraction.is_finite() && (0.0..=1.0).contains(&self.bridge_fraction)) {
            return Err(("roadmap.bridge_fraction", format!("{} (must be between 0 and 1)", self.bridge_fraction)));
        }
        if let Some(l) = self.bridge_length {
            if !(l.is_finite() && l > 0.0) {
                return Err(("roadmap.bridge_length", format!("{l} (must be positive)")));
            }
        }
        Ok(())
    }

    /// The bridge test's longest bridge for a given d_min.
    pub fn bridge_length(&self, d_min: f64) -> f64 {
        self.bridge_length.unwrap_or(4.0 * d_min)
    }

    /// Algorithm 1's d_incr for a given d_min.
    pub fn d_incr(&self, d_min: f64) -> f64 {
        self.d_incr.unwrap_or(0.5 * d_min)
    }
}
