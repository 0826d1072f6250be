//! Clearance queries against the environment mesh: the quantities of the paper's collision
//! constraint (section III-D) and the line-of-sight test of its roadmap and Algorithm 1.
//!
//! - distα(L_ab): segment-to-mesh distance, with witness points and gradient;
//! - distβ(L_ab, L_ref): distance from the midpoint of L_ab to the reference segment;
//! - dist_Lref(L_ab) = distα if distα > 0, else −distβ.

use super::Environment;
use parry3d_f64::math::Vector as Vec3;
use parry3d_f64::query::Ray;
use std::collections::BinaryHeap;

/// The closest pair between a segment and the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentClearance {
    /// distα: the segment-to-mesh distance in m (0 when the segment touches or crosses the mesh).
    pub distance: f64,
    /// The witness point on the segment.
    pub on_segment: Vec3,
    /// Its segment parameter in [0, 1] (a + t (b − a)).
    pub t: f64,
    /// The witness point on the mesh.
    pub on_mesh: Vec3,
}

impl From<(f64, Vec3, f64, Vec3)> for SegmentClearance {
    /// From the (distance, point on segment, its parameter, point on mesh) of
    /// [`geometry::segment_triangle`](super::geometry::segment_triangle).
    fn from((distance, on_segment, t, on_mesh): (f64, Vec3, f64, Vec3)) -> Self {
        SegmentClearance { distance, on_segment, t, on_mesh }
    }
}

impl SegmentClearance {
    /// ∂distα/∂a and ∂distα/∂b: with n the unit vector from the mesh witness to the segment
    /// witness, ∂d/∂a = n (1 − t) and ∂d/∂b = n t. Zero at contact, where distα is not
    /// differentiable (the paper switches to distβ there).
    pub fn gradient(&self) -> (Vec3, Vec3) {
        if self.distance <= 0.0 {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        let n = (self.on_segment - self.on_mesh) / self.distance;
        (n * (1.0 - self.t), n * self.t)
    }
}

/// Which branch of dist_Lref was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClearanceBranch {
    /// The segment is clear of the mesh: the value is distα.
    Alpha,
    /// The segment touches or crosses the mesh: the value is −distβ.
    Beta,
}

/// dist_Lref(L_ab) and its gradient with respect to the segment's end points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefClearance {
    /// The value in m (negative inside the mesh).
    pub value: f64,
    /// ∂/∂a.
    pub grad_a: Vec3,
    /// ∂/∂b.
    pub grad_b: Vec3,
    /// Which branch produced it.
    pub branch: ClearanceBranch,
}

/// distβ(L_ab, L_ref): the distance from the midpoint of `ab` to the segment `ref_a ref_b`, with
/// its gradient with respect to `a` and `b` (each half of the unit vector from the reference
/// point to the midpoint; zero when the midpoint lies on L_ref, the paper's Fig. 4 case).
pub fn dist_beta(a: Vec3, b: Vec3, ref_a: Vec3, ref_b: Vec3) -> (f64, Vec3, Vec3) {
    let mid = (a + b) * 0.5;
    let (q, _) = super::geometry::closest_on_segment(mid, ref_a, ref_b);
    let d = (mid - q).length();
    if d <= 0.0 {
        return (0.0, Vec3::ZERO, Vec3::ZERO);
    }
    let g = (mid - q) / d * 0.5;
    (d, g, g)
}

/// Which triangles [`Environment::segment_triangles_gather`] returns for a segment: those
/// within `max_dist` and within `band` of the nearest one, at most `cap` of them (the nearest,
/// and any tied with the last), when the nearest is within `band_within`; otherwise the nearest
/// alone (and its ties). One traversal decides which as it goes, so a segment far from the mesh
/// never pays for a band it does not keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gather {
    /// Only triangles within this distance of the segment, m.
    pub max_dist: f64,
    /// Triangles up to this much farther than the nearest one come too, m.
    pub band: f64,
    /// The band counts only when the nearest triangle is within this distance, m.
    pub band_within: f64,
    /// At most this many triangles of the band, its nearest ones.
    pub cap: usize,
}

impl Gather {
    /// The exact band query: every triangle within `band` of the nearest and `max_dist` of the
    /// segment, uncapped.
    pub fn band(max_dist: f64, band: f64) -> Self {
        Gather { max_dist, band, band_within: f64::INFINITY, cap: usize::MAX }
    }
}

/// The state of one gather: the triangles found so far, the `cap_len` smallest distances among
/// them (`smallest`, a max-heap of their bits: distances are non-negative, so bit order is
/// numeric order), and the nearest distance.
struct Gathered {
    out: Vec<(u32, SegmentClearance)>,
    smallest: BinaryHeap<u64>,
    cap_len: usize,
    best: f64,
}

impl Gathered {
    fn push(&mut self, id: u32, c: SegmentClearance) {
        self.best = self.best.min(c.distance);
        let bits = c.distance.to_bits();
        if self.smallest.len() < self.cap_len {
            self.smallest.push(bits);
        } else if self.smallest.peek().is_some_and(|&m| bits < m) {
            self.smallest.pop();
            self.smallest.push(bits);
        }
        self.out.push((id, c));
    }

    /// The `cap_len`-th smallest distance found so far, once that many are found: it bounds the
    /// `cap_len`-th smallest of all from above.
    fn cap_bound(&self) -> f64 {
        if self.smallest.len() < self.cap_len {
            f64::INFINITY
        } else {
            self.smallest.peek().map_or(f64::INFINITY, |&m| f64::from_bits(m))
        }
    }

    /// The traversal's bound: never below the answer's cut, so nothing it needs is pruned.
    fn bound(&self, q: &Gather) -> f64 {
        let band_bound = if self.best <= q.band_within {
            self.best + q.band
        } else {
            // The nearest may still turn out within `band_within`: keep every triangle its band
            // could hold.
            (q.band_within + q.band).max(self.best)
        };
        q.max_dist.min(band_bound).min(self.cap_bound())
    }

    /// The answer's cut, once every triangle it can hold is found.
    fn cut(&self, q: &Gather) -> f64 {
        let band = if self.best <= q.band_within { q.band } else { 0.0 };
        q.max_dist.min(self.best + band).min(self.cap_bound())
    }
}

impl Environment {
    /// Distance from `p` to the nearest triangle.
    pub fn point_clearance(&self, p: Vec3) -> f64 {
        self.bvh.distance_to_point(&self.vertices, &self.indices, p)
    }

    /// The exact clearance of segment `ab` from triangle `id` alone.
    pub fn segment_triangle_clearance(&self, a: Vec3, b: Vec3, id: u32) -> SegmentClearance {
        super::geometry::segment_triangle(a, b, self.triangle(id)).into()
    }

    /// distα(L_ab) with its witness points.
    pub fn segment_clearance(&self, a: Vec3, b: Vec3) -> SegmentClearance {
        // The mesh has at least one triangle, so an unbounded query always finds one.
        self.segment_clearance_within(a, b, f64::MAX).unwrap_or_else(|| {
            self.triangles()
                .map(|tri| super::geometry::segment_triangle(a, b, tri))
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .expect("an environment has at least one triangle")
                .into()
        })
    }

    /// distα(L_ab) when it is at most `max_dist`, `None` when the segment is farther than that
    /// from every triangle. Small bounds make this the cheap screen for "far from everything".
    ///
    /// A depth-first BVH traversal of our own: a node is pruned when the segment misses its box
    /// inflated by the best distance so far (a slab test), and leaves use the exact
    /// segment–triangle distance of [`geometry::segment_triangle`](super::geometry::segment_triangle).
    /// This is exact and much cheaper than GJK for long segments among many triangles.
    pub fn segment_clearance_within(&self, a: Vec3, b: Vec3, max_dist: f64) -> Option<SegmentClearance> {
        let mut best: Option<SegmentClearance> = None;
        // The end point's clearance bounds the segment's from above: starting from it prunes
        // most of the tree at once instead of descending it all with an infinite bound.
        let mut bound = if max_dist.is_finite() && max_dist < 1.0 {
            max_dist
        } else {
            // Slightly above the end point's clearance, so rounding cannot prune its triangle.
            max_dist.min(self.point_clearance(a).min(self.point_clearance(b)) * (1.0 + 1e-9) + 1e-12)
        };
        self.traverse_near_segment(a, b, &mut bound, |tri, _, bound| {
            let Some(c) = super::geometry::segment_triangle_within(a, b, tri, *bound).map(SegmentClearance::from)
            else {
                return false;
            };
            if c.distance <= *bound {
                *bound = c.distance;
                let touching = c.distance == 0.0;
                best = Some(c);
                if touching {
                    return true;
                }
            }
            false
        });
        best
    }

    /// Every triangle within `max_dist` of segment `ab`, with its own closest pair, sorted by
    /// distance then triangle index. The segment–mesh distance is the minimum of these smooth
    /// pieces; constraining each piece separately is what lets an optimizer move a segment past a
    /// kink where the nearest triangle changes.
    pub fn segment_triangles_within(&self, a: Vec3, b: Vec3, max_dist: f64) -> Vec<(u32, SegmentClearance)> {
        self.segment_triangles_near_nearest(a, b, max_dist, f64::INFINITY)
    }

    /// The triangles within `band` of the nearest one and within `max_dist` of segment `ab`: the
    /// prefix of [`segment_triangles_within`](Self::segment_triangles_within)`(a, b, max_dist)`
    /// up to the nearest distance + `band`, in the same order. One traversal whose bound shrinks
    /// to the best distance + `band` as it goes, so in a finely tessellated world it visits the
    /// few triangles near the closest point instead of every one within `max_dist`.
    pub fn segment_triangles_near_nearest(
        &self,
        a: Vec3,
        b: Vec3,
        max_dist: f64,
        band: f64,
    ) -> Vec<(u32, SegmentClearance)> {
        self.segment_triangles_gather(a, b, &Gather::band(max_dist, band), None)
    }

    /// The triangles of `q` for segment `ab`, sorted by distance then triangle index (see
    /// [`Gather`] for which). `hint` is the index of a triangle likely to be near the segment
    /// (the previous sub-step chord's nearest): it is taken first, so its distance bounds the
    /// traversal from the start and prunes most of the tree at once. The answer is the same
    /// whatever the hint (an exact bound, never a guess); an out-of-range hint is ignored.
    pub fn segment_triangles_gather(
        &self,
        a: Vec3,
        b: Vec3,
        q: &Gather,
        hint: Option<u32>,
    ) -> Vec<(u32, SegmentClearance)> {
        let mut g =
            Gathered { out: Vec::new(), smallest: BinaryHeap::new(), cap_len: q.cap.max(1), best: f64::INFINITY };
        let hint = hint.filter(|&id| (id as usize) < self.indices.len());
        if let Some(id) = hint {
            let c = self.segment_triangle_clearance(a, b, id);
            if c.distance <= q.max_dist {
                g.push(id, c);
            }
        }
        let mut bound = g.bound(q);
        self.traverse_near_segment(a, b, &mut bound, |tri, id, bound| {
            if Some(id) == hint {
                return false;
            }
            let Some(c) = super::geometry::segment_triangle_within(a, b, tri, *bound).map(SegmentClearance::from)
            else {
                return false;
            };
            if c.distance <= *bound {
                g.push(id, c);
                *bound = g.bound(q);
            }
            false
        });
        let cut = g.cut(q);
        let mut out = g.out;
        out.retain(|c| c.1.distance <= cut);
        out.sort_unstable_by(|x, y| x.1.distance.total_cmp(&y.1.distance).then(x.0.cmp(&y.0)));
        out
    }

    /// Is some triangle within `max_dist` of segment `ab`? Stops at the first one found.
    pub fn segment_within(&self, a: Vec3, b: Vec3, max_dist: f64) -> bool {
        let mut bound = max_dist;
        let mut hit = false;
        self.traverse_near_segment(a, b, &mut bound, |tri, _, bound| {
            hit = super::geometry::segment_triangle_within(a, b, tri, *bound).is_some_and(|c| c.0 <= *bound);
            hit
        });
        hit
    }

    /// The deepest crossing of segment `ab` through the mesh: the largest
    /// [`crossing_depth`](super::geometry::crossing_depth) over the triangles it crosses, with
    /// its gradient and the triangle's index; `None` when it crosses none.
    pub fn segment_depth(&self, a: Vec3, b: Vec3) -> Option<(f64, Vec3, Vec3, u32)> {
        let mut best: Option<(f64, Vec3, Vec3, u32)> = None;
        let mut bound = 0.0;
        self.traverse_near_segment(a, b, &mut bound, |tri, id, _| {
            if let Some((d, ga, gb)) = super::geometry::crossing_depth(a, b, tri) {
                if best.is_none_or(|x| d > x.0 || (d == x.0 && id < x.3)) {
                    best = Some((d, ga, gb, id));
                }
            }
            false
        });
        best
    }

    /// Triangle `id`'s corners.
    pub fn triangle(&self, id: u32) -> [Vec3; 3] {
        self.indices[id as usize].map(|k| self.vertices[k as usize])
    }

    /// Visits the triangles whose BVH boxes, inflated by `*bound`, the segment `ab` meets;
    /// `visit` may shrink the bound and returns `true` to stop the traversal.
    fn traverse_near_segment(
        &self,
        a: Vec3,
        b: Vec3,
        bound: &mut f64,
        mut visit: impl FnMut([Vec3; 3], u32, &mut f64) -> bool,
    ) {
        use parry3d_f64::partitioning::TraversalAction;
        let verts = &self.vertices;
        let idx = &self.indices;
        let dir = b - a;
        let inv = Vec3::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
        let len2 = dir.length_squared();
        let inv_len2 = if len2 > f64::MIN_POSITIVE { 1.0 / len2 } else { 0.0 };
        self.bvh.traverse(verts, idx, |bb, leaf| {
            if !segment_meets_box(a, dir, inv, bb.mins - Vec3::splat(*bound), bb.maxs + Vec3::splat(*bound)) {
                return TraversalAction::Prune;
            }
            // The slab test inflates the box by a cube, whose corners reach up to √3 · bound
            // away. For a box small against the bound (leaves of a fine mesh, far chords) the
            // box's bounding sphere inflated by the bound trims them; for a large box it would
            // rarely prune and only cost.
            let half = (bb.maxs - bb.mins).length() * 0.5;
            if half < *bound {
                let c = (bb.mins + bb.maxs) * 0.5;
                let t = ((c - a).dot(dir) * inv_len2).clamp(0.0, 1.0);
                let reach = *bound + half + 1e-9 * (1.0 + *bound);
                if (a + dir * t - c).length_squared() > reach * reach {
                    return TraversalAction::Prune;
                }
            }
            if let Some(leaf) = leaf {
                let t = idx[leaf as usize];
                let tri = [verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]];
                if visit(tri, leaf, bound) {
                    return TraversalAction::EarlyExit;
                }
            }
            TraversalAction::Continue
        });
    }

    /// The segment parameter of the first triangle that L_ab crosses, if any.
    fn first_hit(&self, a: Vec3, b: Vec3) -> Option<f64> {
        let dir = b - a;
        if dir.length_squared() <= f64::MIN_POSITIVE {
            return (self.point_clearance(a) == 0.0).then_some(0.0);
        }
        self.bvh.cast_ray(&self.vertices, &self.indices, &Ray::new(a, dir), 1.0)
    }

    /// Does segment L_ab touch or cross any triangle?
    pub fn segment_intersects(&self, a: Vec3, b: Vec3) -> bool {
        self.first_hit(a, b).is_some()
    }

    /// Is every point of L_ab at least `d_min` from the mesh? (The roadmap's edge test and
    /// Algorithm 1's line of sight with margin.)
    pub fn line_of_sight(&self, a: Vec3, b: Vec3, d_min: f64) -> bool {
        // Stop at the first triangle closer than d_min: no need for the nearest one.
        let mut blocked = false;
        let mut bound = d_min;
        self.traverse_near_segment(a, b, &mut bound, |tri, _, bound| {
            blocked = super::geometry::segment_triangle_within(a, b, tri, *bound).is_some_and(|c| c.0 < *bound);
            blocked
        });
        !blocked
    }

    /// The paper's dist_Lref(L_ab) with L_ref = `ref_a ref_b`: distα when the segment is clear,
    /// otherwise −distβ.
    pub fn dist_lref(&self, a: Vec3, b: Vec3, ref_a: Vec3, ref_b: Vec3) -> RefClearance {
        let c = self.segment_clearance(a, b);
        if c.distance > 0.0 {
            let (grad_a, grad_b) = c.gradient();
            RefClearance { value: c.distance, grad_a, grad_b, branch: ClearanceBranch::Alpha }
        } else {
            let (d, ga, gb) = dist_beta(a, b, ref_a, ref_b);
            RefClearance { value: -d, grad_a: -ga, grad_b: -gb, branch: ClearanceBranch::Beta }
        }
    }
}

impl Environment {
    /// Is `p` at least `d_min` from every triangle? Cheaper than [`Environment::point_clearance`]:
    /// the BVH search stops at `d_min`.
    pub fn point_is_clear(&self, p: Vec3, d_min: f64) -> bool {
        match self.bvh.project_point(&self.vertices, &self.indices, p, d_min) {
            None => true,
            Some(proj) => (proj.point - p).length() >= d_min,
        }
    }
}

/// Does the segment `a + t dir`, t ∈ [0, 1], meet the box `lo..hi`? (Slab test; `inv` is the
/// componentwise inverse of `dir`, infinite on axes the segment is parallel to.)
#[inline]
fn segment_meets_box(a: Vec3, dir: Vec3, inv: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        if dir[k] == 0.0 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return false;
            }
            continue;
        }
        let (mut ta, mut tb) = ((lo[k] - a[k]) * inv[k], (hi[k] - a[k]) * inv[k]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 > t1 {
            return false;
        }
    }
    true
}

impl Environment {
    /// How many times segment `ab` crosses the mesh (every triangle it passes through counts).
    pub fn crossings(&self, a: Vec3, b: Vec3) -> usize {
        self.crossings_by_component(a, b).iter().map(|c| c.1).sum()
    }

    /// Crossings of segment `ab` with each connected component of the mesh, as
    /// `(component, count)` sorted by component. A segment through an edge or a vertex would be
    /// counted by every triangle there, so such a segment is re-aimed at a point a few µm from
    /// `b` (deterministically) until every crossing is clean; `b` lies in free space, so the
    /// nudge never changes its side of any surface.
    fn crossings_by_component(&self, a: Vec3, b: Vec3) -> Vec<(u32, usize)> {
        const NUDGES: [[f64; 3]; 4] =
            [[0.0; 3], [3.1e-6, 1.7e-6, 2.3e-6], [-2.9e-6, 3.7e-6, -1.3e-6], [1.1e-6, -4.3e-6, 3.9e-6]];
        let mut hits: Vec<(u32, usize)> = Vec::new();
        for nudge in NUDGES {
            let b = b + Vec3::from(nudge);
            hits.clear();
            let mut clean = true;
            let mut bound = 0.0;
            self.traverse_near_segment(a, b, &mut bound, |tri, id, _| {
                if let Some((_, margin)) = super::geometry::segment_crossing(a, b, tri[0], tri[1], tri[2]) {
                    clean &= margin > 1e-9;
                    let c = self.component[id as usize];
                    match hits.iter_mut().find(|h| h.0 == c) {
                        Some(h) => h.1 += 1,
                        None => hits.push((c, 1)),
                    }
                }
                false
            });
            if clean {
                break;
            }
        }
        hits.sort_unstable();
        hits
    }

    /// Are `reference` and `p` on the same side of every closed component of the mesh? On a
    /// closed mesh, two points in one free region always are (each closed surface is crossed an
    /// even number of times between them), so a `false` proves `p` unreachable from `reference`.
    /// On an open soup nothing is proved and this is always `true`.
    pub fn same_region(&self, reference: Vec3, p: Vec3) -> bool {
        !self.stats().closed || self.crossings_by_component(reference, p).iter().all(|c| c.1 % 2 == 0)
    }
}
