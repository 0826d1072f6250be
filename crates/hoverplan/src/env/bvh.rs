//! The BVH over the mesh's triangles: parry's binned [`Bvh`] for a mesh of fewer than
//! [`COMPACT_TRIANGLES`] triangles, a compact tree of our own, built in parallel, above.
//!
//! parry builds its tree on one thread, one leaf per triangle, with two copies of the node array
//! on the way (4M triangles: about 2 s of its build, and 1.1 GB), and a parry `TriMesh` cannot
//! be handed a tree built elsewhere. So a large mesh gets a [`CompactBvh`]: median splits of the
//! triangles' box centres along the longest axis, down to leaves of at most [`LEAF_TRIANGLES`],
//! the two halves of every large node built in parallel into their own parts of one node array
//! laid out in advance. Its shape depends on the mesh alone, never on the number of threads. A
//! small mesh keeps the tree parry's `TriMesh` builds, node for node, so that everything it
//! answers stays what it was.
//!
//! Both answer through the same calls with parry's per-triangle primitives and exact bounds, so
//! every distance and every yes/no is the same on either; only where a query keeps the first
//! of two equally near triangles does the tree decide which.

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Vector as Vec3;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhLeafCost, TraversalAction};
use parry3d_f64::query::{PointProjection, PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::Triangle;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Meshes of at least this many triangles get the [`CompactBvh`]; smaller ones parry's tree.
pub const COMPACT_TRIANGLES: usize = 1 << 19;

/// A leaf of the [`CompactBvh`] holds at most this many triangles.
const LEAF_TRIANGLES: usize = 4;

/// Nodes with fewer triangles than this build their two halves on one thread.
const PARALLEL_TRIANGLES: usize = 1 << 14;

/// The triangles' BVH (see the module doc).
#[derive(Clone)]
pub enum TriangleBvh {
    /// parry's tree, as its `TriMesh` builds it: leaf `k` is triangle `k`.
    Parry(Bvh),
    /// Ours, for large meshes.
    Compact(CompactBvh),
}

/// A node of the [`CompactBvh`]: a leaf (`count > 0`) holds the triangles
/// `order[first..first + count]`; an inner node's children are the next node and node `first`.
#[derive(Clone, Copy)]
struct Node {
    aabb: Aabb,
    first: u32,
    count: u32,
}

/// A binary tree over the triangles, nodes in depth-first order (see the module doc).
#[derive(Clone)]
pub struct CompactBvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

#[inline]
fn triangle(vertices: &[Vec3], t: [u32; 3]) -> Triangle {
    Triangle::new(vertices[t[0] as usize], vertices[t[1] as usize], vertices[t[2] as usize])
}

/// Triangle `t`'s box, as parry's `TriMesh` computes it.
#[inline]
fn triangle_aabb(vertices: &[Vec3], t: [u32; 3]) -> Aabb {
    triangle(vertices, t).local_aabb()
}

impl TriangleBvh {
    /// Builds the tree over `indices` (at least one triangle) into `vertices`: the compact one
    /// from `compact_triangles` triangles on ([`COMPACT_TRIANGLES`] but in tests).
    pub fn build(vertices: &[Vec3], indices: &[[u32; 3]], compact_triangles: usize) -> Self {
        if indices.len() < compact_triangles {
            let leaves = indices.iter().enumerate().map(|(i, &t)| (i, triangle_aabb(vertices, t)));
            TriangleBvh::Parry(Bvh::from_iter(BvhBuildStrategy::Binned, leaves))
        } else {
            TriangleBvh::Compact(CompactBvh::build(vertices, indices))
        }
    }

    /// The box of every triangle.
    pub fn aabb(&self) -> Aabb {
        match self {
            TriangleBvh::Parry(tree) => tree.root_aabb(),
            TriangleBvh::Compact(tree) => tree.nodes[0].aabb,
        }
    }

    /// Which tree this is, for the load timings: `"parry"` or `"compact"`.
    pub fn kind(&self) -> &'static str {
        match self {
            TriangleBvh::Parry(_) => "parry",
            TriangleBvh::Compact(_) => "compact",
        }
    }

    /// Depth-first traversal, as parry's [`Bvh::traverse`] of a `TriMesh`: `check` sees every
    /// box it reaches, and a triangle's own box with the triangle's index; a pruned box's
    /// contents are skipped, [`TraversalAction::EarlyExit`] ends the traversal.
    pub fn traverse(
        &self,
        vertices: &[Vec3],
        indices: &[[u32; 3]],
        mut check: impl FnMut(&Aabb, Option<u32>) -> TraversalAction,
    ) {
        match self {
            TriangleBvh::Parry(tree) => tree.traverse(|node| check(&node.aabb(), node.leaf_data())),
            TriangleBvh::Compact(tree) => {
                let mut stack = vec![0u32];
                while let Some(i) = stack.pop() {
                    let node = tree.nodes[i as usize];
                    match check(&node.aabb, None) {
                        TraversalAction::Prune => continue,
                        TraversalAction::EarlyExit => return,
                        TraversalAction::Continue => {}
                    }
                    if node.count == 0 {
                        stack.push(node.first);
                        stack.push(i + 1);
                        continue;
                    }
                    for &id in &tree.order[node.first as usize..(node.first + node.count) as usize] {
                        let action = check(&triangle_aabb(vertices, indices[id as usize]), Some(id));
                        if let TraversalAction::EarlyExit = action {
                            return;
                        }
                    }
                }
            }
        }
    }

    /// Best-first search, as parry's [`Bvh::find_best`]: the triangle of least cost below
    /// `max_cost` (the first found among equals); `aabb_cost` bounds from below the cost of
    /// every triangle in a box.
    fn find_best<L: BvhLeafCost>(
        &self,
        vertices: &[Vec3],
        indices: &[[u32; 3]],
        max_cost: f64,
        aabb_cost: impl Fn(&Aabb, f64) -> f64,
        leaf_cost: impl Fn(u32, f64) -> Option<L>,
    ) -> Option<(u32, L)> {
        match self {
            TriangleBvh::Parry(tree) => tree.find_best(max_cost, |node, b| aabb_cost(&node.aabb(), b), leaf_cost),
            TriangleBvh::Compact(tree) => {
                let mut best: Option<(u32, L)> = None;
                let mut bound = max_cost;
                let mut stack = vec![(aabb_cost(&tree.nodes[0].aabb, bound), 0u32)];
                while let Some((cost, i)) = stack.pop() {
                    if cost >= bound || cost == f64::MAX {
                        continue;
                    }
                    let node = tree.nodes[i as usize];
                    if node.count == 0 {
                        // The nearer child is searched first.
                        let (l, r) = (i + 1, node.first);
                        let (cl, cr) = (
                            aabb_cost(&tree.nodes[l as usize].aabb, bound),
                            aabb_cost(&tree.nodes[r as usize].aabb, bound),
                        );
                        if cl <= cr {
                            stack.extend([(cr, r), (cl, l)]);
                        } else {
                            stack.extend([(cl, l), (cr, r)]);
                        }
                        continue;
                    }
                    for &id in &tree.order[node.first as usize..(node.first + node.count) as usize] {
                        let c = aabb_cost(&triangle_aabb(vertices, indices[id as usize]), bound);
                        if c >= bound || c == f64::MAX {
                            continue;
                        }
                        if let Some(val) = leaf_cost(id, bound) {
                            if val.cost() < bound {
                                bound = val.cost();
                                best = Some((id, val));
                            }
                        }
                    }
                }
                best
            }
        }
    }

    /// The nearest point of the mesh to `point` within `max_dist`, as parry's
    /// `TriMesh::project_local_point_with_max_dist(point, false, max_dist)` of a mesh without
    /// pseudo-normals.
    pub fn project_point(
        &self,
        vertices: &[Vec3],
        indices: &[[u32; 3]],
        point: Vec3,
        max_dist: f64,
    ) -> Option<PointProjection> {
        self.find_best(
            vertices,
            indices,
            max_dist,
            |aabb, _| aabb.distance_to_local_point(point, true),
            |id, _| {
                let proj = triangle(vertices, indices[id as usize]).project_local_point_and_get_location(point, false);
                Some(((proj.0.point - point).length(), proj))
            },
        )
        .map(|(id, (_, (proj, _)))| proj.with_subshape(id))
    }

    /// The distance from `point` to the mesh, as parry's `TriMesh::distance_to_local_point(point,
    /// false)`.
    pub fn distance_to_point(&self, vertices: &[Vec3], indices: &[[u32; 3]], point: Vec3) -> f64 {
        let proj = self.project_point(vertices, indices, point, f64::MAX).unwrap_or(PointProjection::new(false, point));
        let dist = (point - proj.point).length();
        if proj.is_inside {
            -dist
        } else {
            dist
        }
    }

    /// The first hit of `ray` before `max_toi`, as parry's `TriMesh::cast_local_ray(ray,
    /// max_toi, false)`.
    pub fn cast_ray(&self, vertices: &[Vec3], indices: &[[u32; 3]], ray: &Ray, max_toi: f64) -> Option<f64> {
        let hit = self.find_best(
            vertices,
            indices,
            max_toi,
            |aabb, best| aabb.cast_local_ray(ray, best, true).unwrap_or(f64::MAX),
            |id, best| triangle(vertices, indices[id as usize]).cast_local_ray(ray, best, false),
        )?;
        (hit.1 < max_toi).then_some(hit.1)
    }
}

/// How many nodes the tree over `n` triangles has (`memo` holds every inner size).
fn node_count(n: usize, memo: &BTreeMap<usize, usize>) -> usize {
    if n <= LEAF_TRIANGLES {
        1
    } else {
        memo[&n]
    }
}

/// Fills `memo` with the node count of every inner size the median splits of `n` reach.
fn count_nodes(n: usize, memo: &mut BTreeMap<usize, usize>) -> usize {
    if n <= LEAF_TRIANGLES {
        return 1;
    }
    if let Some(&c) = memo.get(&n) {
        return c;
    }
    let c = 1 + count_nodes(n / 2, memo) + count_nodes(n - n / 2, memo);
    memo.insert(n, c);
    c
}

impl CompactBvh {
    fn build(vertices: &[Vec3], indices: &[[u32; 3]]) -> Self {
        // Box centres with their triangle, permuted in place into leaf order.
        let mut items: Vec<([f64; 3], u32)> = indices
            .par_iter()
            .enumerate()
            .map(|(i, &t)| (triangle_aabb(vertices, t).center().to_array(), i as u32))
            .collect();
        let mut memo = BTreeMap::new();
        let total = count_nodes(items.len(), &mut memo);
        let empty = Node { aabb: Aabb::new_invalid(), first: 0, count: 0 };
        let mut nodes = vec![empty; total];
        let build = Build { vertices, indices, memo: &memo };
        build.node(&mut items, &mut nodes, 0, 0);
        let order = items.par_iter().map(|x| x.1).collect();
        CompactBvh { nodes, order }
    }
}

/// What every node of one build reads.
struct Build<'a> {
    vertices: &'a [Vec3],
    indices: &'a [[u32; 3]],
    memo: &'a BTreeMap<usize, usize>,
}

impl Build<'_> {
    /// Builds the subtree over `items` into `nodes` (exactly its node count), whose first node
    /// is node `base` of the tree and whose triangles start at `first` in the leaf order;
    /// returns its box.
    fn node(&self, items: &mut [([f64; 3], u32)], nodes: &mut [Node], base: u32, first: u32) -> Aabb {
        let n = items.len();
        if n <= LEAF_TRIANGLES {
            let aabb = items
                .iter()
                .map(|x| triangle_aabb(self.vertices, self.indices[x.1 as usize]))
                .reduce(|a, b| a.merged(&b))
                .unwrap_or(Aabb::new_invalid());
            nodes[0] = Node { aabb, first, count: n as u32 };
            return aabb;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (c, _) in items.iter() {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let extent: [f64; 3] = std::array::from_fn(|k| hi[k] - lo[k]);
        let axis = (0..3).fold(0, |best, k| if extent[k] > extent[best] { k } else { best });
        // Ties broken by triangle index: the halves depend on the mesh alone.
        let mid = n / 2;
        items.select_nth_unstable_by(mid, |x, y| x.0[axis].total_cmp(&y.0[axis]).then(x.1.cmp(&y.1)));
        let (left, right) = items.split_at_mut(mid);
        let left_nodes = node_count(mid, self.memo);
        let (head, rest) = nodes.split_at_mut(1);
        let (left_part, right_part) = rest.split_at_mut(left_nodes);
        let right_base = base + 1 + left_nodes as u32;
        let (a, b) = if n >= PARALLEL_TRIANGLES {
            rayon::join(
                || self.node(left, left_part, base + 1, first),
                || self.node(right, right_part, right_base, first + mid as u32),
            )
        } else {
            (self.node(left, left_part, base + 1, first), self.node(right, right_part, right_base, first + mid as u32))
        };
        let aabb = a.merged(&b);
        head[0] = Node { aabb, first: right_base, count: 0 };
        aabb
    }
}
