//! The environment: triangle meshes loaded from OBJ, STL or PLY, the BVH over them (parry's, or
//! for large meshes a compact tree built in parallel), and the clearance queries the roadmap and
//! the NLP are built on.

mod bvh;
mod census;
mod clearance;
mod error;
pub mod geometry;
mod load;
mod mesh;
mod obj;
mod ply;
mod stl;
mod write;

pub use census::{census, Census};
pub use clearance::{dist_beta, ClearanceBranch, Gather, RefClearance, SegmentClearance};
pub use error::EnvError;
pub use geometry::fmt_point;
pub use load::{load_mesh, parse_mesh, MeshFormat};
pub use mesh::{Environment, MeshStats, TriangleSoup};
pub use parry3d_f64::math::Vector as Vec3;
pub use write::{write_obj, write_ply, write_stl};

#[cfg(test)]
pub(crate) mod tests;
