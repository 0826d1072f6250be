//! What `hoverplan inspect` counts in a mesh beyond [`MeshStats`](super::MeshStats): vertices
//! and triangles that repeat earlier ones, and the point primitives among the triangles.

use super::TriangleSoup;
use rayon::prelude::*;

/// Repeats and points in a [`TriangleSoup`], by exact position (−0 and +0 are one position).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Census {
    /// Vertices at the position of an earlier vertex.
    pub duplicate_vertices: usize,
    /// Triangles whose three corner positions (in any order) are an earlier triangle's.
    pub duplicate_triangles: usize,
    /// Triangles whose three corners are one position (OBJ `p` elements, collapsed triangles).
    pub points: usize,
}

/// Counts the repeats and points of `soup`; a triangle naming a vertex that does not exist (which
/// loading refuses) is not counted.
pub fn census(soup: &TriangleSoup) -> Census {
    let key = |p: &[f64; 3]| p.map(|x| (x + 0.0).to_bits());
    let mut vertices: Vec<[u64; 3]> = soup.vertices.par_iter().map(key).collect();
    vertices.par_sort_unstable();
    let mut corners: Vec<[[u64; 3]; 3]> = soup
        .triangles
        .par_iter()
        .filter_map(|t| {
            let at = |i: u64| soup.vertices.get(usize::try_from(i).ok()?).map(key);
            let mut c = [at(t[0])?, at(t[1])?, at(t[2])?];
            c.sort_unstable();
            Some(c)
        })
        .collect();
    let points = corners.par_iter().filter(|c| c[0] == c[2]).count();
    corners.par_sort_unstable();
    Census { duplicate_vertices: repeats(&vertices), duplicate_triangles: repeats(&corners), points }
}

/// Entries of a sorted slice equal to the one before them.
fn repeats<T: PartialEq + Sync>(sorted: &[T]) -> usize {
    sorted.par_windows(2).filter(|w| w[0] == w[1]).count()
}
