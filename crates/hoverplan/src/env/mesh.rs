//! The environment: a triangle soup, its BVH (parry trees, see [`TriangleBvh`]) and its
//! statistics.
//!
//! No watertightness is assumed (the paper's environments are arbitrary soups); only the start
//! position decides what is free space.

use super::bvh::TriangleBvh;
use super::EnvError;
use parry3d_f64::math::Vector as Vec3;
use rayon::prelude::*;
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
    /// Degenerate (zero-area) triangles among them: slivers and collinear triangles, OBJ
    /// polylines and points. Each is kept as the segment (or point) it is, which still blocks
    /// space: a triangle `[a, b, b]` on its longest edge (`[a, a, a]` for a point).
    pub degenerate: usize,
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
    pub(crate) vertices: Vec<Vec3>,
    pub(crate) indices: Vec<[u32; 3]>,
    pub(crate) bvh: TriangleBvh,
    /// Connected component (by shared edges) of each triangle; used by the region test.
    pub(crate) component: Vec<u32>,
    stats: MeshStats,
    source: PathBuf,
    build_s: f64,
}

impl std::fmt::Debug for Environment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Environment").field("source", &self.source).field("stats", &self.stats).finish()
    }
}

/// A triangle is degenerate when twice its area is below this fraction of its longest edge
/// squared: a sliver whose height is 1e-12 of its length is its longest edge, for every query, to
/// within that height, and as that segment its queries are exact (a zero normal is never formed).
const DEGENERATE_RATIO: f64 = 1e-12;

impl Environment {
    /// Validates a soup (finite vertices, indices in range), keeps each degenerate triangle as
    /// its longest edge (see [`MeshStats::degenerate`]) and builds the BVH. `source` names the soup in errors (the file it came from).
    pub fn from_soup(soup: &TriangleSoup, source: &Path) -> Result<Self, EnvError> {
        Self::from_owned_soup(soup.clone(), source)
    }

    /// [`from_soup`](Self::from_soup) taking the soup, so that its buffers are freed or reused
    /// as soon as they are consumed (what a multi-million-triangle load needs to stay lean).
    pub fn from_owned_soup(soup: TriangleSoup, source: &Path) -> Result<Self, EnvError> {
        Self::build(soup, source, super::bvh::COMPACT_TRIANGLES)
    }

    /// [`from_owned_soup`](Self::from_owned_soup) with the compact BVH from `compact_triangles`
    /// triangles on (see [`TriangleBvh`]; small in tests).
    pub(crate) fn build(soup: TriangleSoup, source: &Path, compact_triangles: usize) -> Result<Self, EnvError> {
        let t0 = std::time::Instant::now();
        let path = || source.to_path_buf();
        // Checked and kept in parallel; the first bad vertex or triangle in file order is named.
        if let Some(i) = soup.vertices.par_iter().position_first(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(EnvError::NonFinite { path: path(), vertex: i, value: soup.vertices[i] });
        }
        let n = soup.vertices.len();
        if n > u32::MAX as usize {
            return Err(EnvError::Build { path: path(), message: format!("{n} vertices exceed the 2^32 limit") });
        }
        if let Some(i) = soup.triangles.par_iter().position_first(|t| t.iter().any(|&k| k >= n as u64)) {
            let bad = soup.triangles[i].into_iter().find(|&k| k >= n as u64).unwrap_or(n as u64);
            return Err(EnvError::IndexOutOfRange { path: path(), triangle: i, index: bad, vertex_count: n });
        }
        let kept: Vec<[u32; 3]> = soup.triangles.par_iter().map(|t| kept_triangle(&soup.vertices, *t)).collect();
        // Only a degenerate triangle is kept as `[a, b, b]` (equal indices are equal positions).
        let degenerate = kept.par_iter().filter(|t| t[1] == t[2]).count();
        drop(soup.triangles);
        if kept.is_empty() {
            return Err(EnvError::NoTriangles { path: path() });
        }
        // Topology first: its sort buffers are freed before the BVH is built, which lowers the
        // peak memory of a multi-million-triangle load.
        let t_validate = t0.elapsed().as_secs_f64();
        let (closed, component) = topology(&soup.vertices, &kept);
        let t_topology = t0.elapsed().as_secs_f64();
        // Same size and alignment: the collect reuses the soup's allocation.
        let vertices: Vec<Vec3> = soup.vertices.into_iter().map(Vec3::from).collect();
        let bvh = TriangleBvh::build(&vertices, &kept, compact_triangles);
        let t_bvh = t0.elapsed().as_secs_f64();
        tracing::debug!(
            triangles = kept.len(),
            bvh = bvh.kind(),
            validate_s = t_validate,
            topology_s = t_topology - t_validate,
            bvh_s = t_bvh - t_topology,
            "environment built"
        );
        let aabb = bvh.aabb();
        let stats = MeshStats {
            triangles: kept.len(),
            vertices: n,
            degenerate,
            closed: false,
            bounds_min: aabb.mins.to_array(),
            bounds_max: aabb.maxs.to_array(),
        };
        let stats = MeshStats { closed, ..stats };
        Ok(Environment {
            vertices,
            indices: kept,
            bvh,
            component,
            stats,
            source: source.to_path_buf(),
            build_s: t0.elapsed().as_secs_f64(),
        })
    }

    /// Loads a mesh file (by extension) and builds the environment.
    pub fn load(path: &Path) -> Result<Self, EnvError> {
        Self::from_owned_soup(super::load_mesh(path)?, path)
    }

    /// The mesh statistics.
    pub fn stats(&self) -> &MeshStats {
        &self.stats
    }

    /// Wall-clock seconds [`from_soup`](Self::from_soup) took: validation, the BVH and the
    /// topology (closedness, components), i.e. loading minus parsing the file.
    pub fn build_seconds(&self) -> f64 {
        self.build_s
    }

    /// Where the mesh came from (a file, or a built-in scenario's name).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The vertex positions.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The kept triangles as vertex index triples (a degenerate one as `[a, b, b]`).
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The triangles as vertex triples.
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [Vec3; 3]> + '_ {
        let v = &self.vertices;
        self.indices.iter().map(move |t| t.map(|k| v[k as usize]))
    }
}

impl Environment {
    /// The kept triangles as a soup (for export).
    pub fn to_soup(&self) -> TriangleSoup {
        TriangleSoup {
            vertices: self.vertices.iter().map(|v| v.to_array()).collect(),
            triangles: self.indices.iter().map(|t| t.map(u64::from)).collect(),
        }
    }
}

/// Triangle `t` as kept: itself, or when degenerate (see [`DEGENERATE_RATIO`]) its longest edge
/// as `[a, b, b]` (a point as `[a, a, a]`). The indices are in range.
fn kept_triangle(vertices: &[[f64; 3]], t: [u64; 3]) -> [u32; 3] {
    let [a, b, c] = t.map(|k| Vec3::from(vertices[k as usize]));
    let edges = [(b - a).length_squared(), (c - b).length_squared(), (a - c).length_squared()];
    let longest = edges[0].max(edges[1]).max(edges[2]);
    let t = t.map(|k| k as u32);
    if (b - a).cross(c - a).length() <= DEGENERATE_RATIO * longest || longest == 0.0 {
        // The longest edge k runs from corner k to corner k + 1.
        let k = edges.iter().position(|&e| e == longest).unwrap_or(0);
        [t[k], t[(k + 1) % 3], t[(k + 1) % 3]]
    } else {
        t
    }
}

/// Whether every edge is used by exactly two triangles (vertices identified by position, since
/// files often repeat a vertex per face), and the connected component of each triangle (the
/// smallest triangle index in it). Degenerate triangles (`[a, b, b]`) bound no volume: they
/// take no part in closedness and are each a component of their own (no segment crosses one).
/// Sort-based and parallel: at millions of triangles hashing
/// every vertex and edge took longer than building the BVH.
fn topology(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> (bool, Vec<u32>) {
    // Canonical vertex ids: equal positions (−0 and +0 alike) get the same id.
    let mut keyed: Vec<([u64; 3], u32)> =
        vertices.par_iter().enumerate().map(|(i, v)| (v.map(|c| (c + 0.0).to_bits()), i as u32)).collect();
    keyed.par_sort_unstable();
    let mut canon = vec![0u32; vertices.len()];
    let mut id = 0u32;
    for (k, (key, i)) in keyed.iter().enumerate() {
        if k > 0 && keyed[k - 1].0 != *key {
            id += 1;
        }
        canon[*i as usize] = id;
    }
    drop(keyed);
    // Every edge with the triangle using it, sorted so equal edges are adjacent.
    let mut edges: Vec<(u64, u32)> = triangles
        .par_iter()
        .enumerate()
        .filter(|(_, t)| t[1] != t[2])
        .flat_map_iter(|(ti, t)| {
            let canon = &canon;
            (0..3).map(move |k| {
                let (a, b) = (canon[t[k] as usize] as u64, canon[t[(k + 1) % 3] as usize] as u64);
                ((a.min(b) << 32) | a.max(b), ti as u32)
            })
        })
        .collect();
    edges.par_sort_unstable();
    // Union-find over triangles sharing an edge; the root is the smallest index.
    let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut closed = true;
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        closed &= run.len() == 2;
        for w in run.windows(2) {
            let (ra, rb) = (find(&mut parent, w[0].1), find(&mut parent, w[1].1));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let component = (0..triangles.len() as u32).map(|t| find(&mut parent, t)).collect();
    (closed, component)
}
