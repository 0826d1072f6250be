//! The environment: a triangle soup, its parry [`TriMesh`] with BVH, and its statistics.
//!
//! No watertightness is assumed (the paper's environments are arbitrary soups); only the start
//! position decides what is free space.

use super::EnvError;
use parry3d_f64::math::Vector as Vec3;
use parry3d_f64::shape::TriMesh;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Triangles as loaded from a file: vertex positions and index triples, not yet validated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleSoup {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Zero-based vertex indices, three per triangle.
    pub triangles: Vec<[u64; 3]>,
}

impl TriangleSoup {
    /// Appends another soup, shifting its indices.
    pub fn append(&mut self, other: &TriangleSoup) {
        let base = self.vertices.len() as u64;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
}

/// Facts about an environment mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshStats {
    /// Triangles kept.
    pub triangles: usize,
    /// Vertices.
    pub vertices: usize,
    /// Degenerate (zero-area) triangles dropped at load.
    pub dropped_degenerate: usize,
    /// Whether every edge is shared by exactly two triangles (by vertex position), so the mesh
    /// separates space into an inside and an outside.
    pub closed: bool,
    /// Smallest corner of the mesh's axis-aligned bounding box.
    pub bounds_min: [f64; 3],
    /// Largest corner of the mesh's axis-aligned bounding box.
    pub bounds_max: [f64; 3],
}

/// A triangle mesh with its BVH, ready for clearance queries. `Send + Sync`: queries take `&self`.
#[derive(Clone)]
pub struct Environment {
    pub(crate) mesh: TriMesh,
    /// Connected component (by shared edges) of each triangle; used by the region test.
    pub(crate) component: Vec<u32>,
    stats: MeshStats,
    source: PathBuf,
}

impl std::fmt::Debug for Environment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Environment").field("source", &self.source).field("stats", &self.stats).finish()
    }
}

/// A triangle is degenerate when twice its area is below this fraction of its longest edge
/// squared (a sliver whose height is 1e-12 of its length carries no geometry a planner can use).
const DEGENERATE_RATIO: f64 = 1e-12;

impl Environment {
    /// Validates a soup (finite vertices, indices in range), drops degenerate triangles and builds
    /// the BVH. `source` names the soup in errors (the file it came from).
    pub fn from_soup(soup: &TriangleSoup, source: &Path) -> Result<Self, EnvError> {
        let path = || source.to_path_buf();
        for (i, v) in soup.vertices.iter().enumerate() {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(EnvError::NonFinite { path: path(), vertex: i, value: *v });
            }
        }
        let n = soup.vertices.len();
        let mut kept: Vec<[u32; 3]> = Vec::with_capacity(soup.triangles.len());
        let mut dropped = 0;
        for (i, t) in soup.triangles.iter().enumerate() {
            if let Some(&bad) = t.iter().find(|&&k| k >= n as u64) {
                return Err(EnvError::IndexOutOfRange { path: path(), triangle: i, index: bad, vertex_count: n });
            }
            let [a, b, c] = t.map(|k| Vec3::from(soup.vertices[k as usize]));
            let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
            if (b - a).cross(c - a).length() <= DEGENERATE_RATIO * longest || longest == 0.0 {
                dropped += 1;
                continue;
            }
            kept.push(t.map(|k| k as u32));
        }
        if kept.is_empty() {
            return Err(EnvError::NoTriangles { path: path(), dropped });
        }
        if n > u32::MAX as usize {
            return Err(EnvError::Build { path: path(), message: format!("{n} vertices exceed the 2^32 limit") });
        }
        let vertices: Vec<Vec3> = soup.vertices.iter().map(|v| Vec3::from(*v)).collect();
        let mesh =
            TriMesh::new(vertices, kept).map_err(|e| EnvError::Build { path: path(), message: format!("{e:?}") })?;
        let aabb = mesh.local_aabb();
        let stats = MeshStats {
            triangles: mesh.indices().len(),
            vertices: n,
            dropped_degenerate: dropped,
            closed: false,
            bounds_min: aabb.mins.to_array(),
            bounds_max: aabb.maxs.to_array(),
        };
        let (closed, component) = topology(&soup.vertices, mesh.indices());
        let stats = MeshStats { closed, ..stats };
        Ok(Environment { mesh, component, stats, source: source.to_path_buf() })
    }

    /// Loads a mesh file (by extension) and builds the environment.
    pub fn load(path: &Path) -> Result<Self, EnvError> {
        Self::from_soup(&super::load_mesh(path)?, path)
    }

    /// The mesh statistics.
    pub fn stats(&self) -> &MeshStats {
        &self.stats
    }

    /// Where the mesh came from (a file, or a built-in scenario's name).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The parry mesh (vertices, indices and BVH).
    pub fn trimesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The triangles as vertex triples.
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [Vec3; 3]> + '_ {
        let v = self.mesh.vertices();
        self.mesh.indices().iter().map(move |t| t.map(|k| v[k as usize]))
    }
}

impl Environment {
    /// The kept triangles as a soup (for export).
    pub fn to_soup(&self) -> TriangleSoup {
        TriangleSoup {
            vertices: self.mesh.vertices().iter().map(|v| v.to_array()).collect(),
            triangles: self.mesh.indices().iter().map(|t| t.map(u64::from)).collect(),
        }
    }
}

/// Whether every edge is used by exactly two triangles (vertices identified by position, since
/// files often repeat a vertex per face), and the connected component of each triangle.
fn topology(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> (bool, Vec<u32>) {
    use std::collections::HashMap;
    let mut id: HashMap<[u64; 3], u32> = HashMap::with_capacity(vertices.len());
    let canon: Vec<u32> = vertices
        .iter()
        .map(|v| {
            let next = id.len() as u32;
            *id.entry(v.map(|c| (c + 0.0).to_bits())).or_insert(next)
        })
        .collect();
    // Union-find over triangles sharing an edge.
    let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(triangles.len() * 3 / 2);
    for (ti, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (canon[t[k] as usize], canon[t[(k + 1) % 3] as usize]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, ti as u32));
            e.0 += 1;
            let (ra, rb) = (find(&mut parent, e.1), find(&mut parent, ti as u32));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let closed = edges.values().all(|&(c, _)| c == 2);
    let component = (0..triangles.len() as u32).map(|t| find(&mut parent, t)).collect();
    (closed, component)
}
