//! Clearance queries against the environment mesh: the quantities of the paper's collision
//! constraint (section III-D) and the line-of-sight test of its roadmap and Algorithm 1.
//!
//! - distα(L_ab): segment-to-mesh distance, with witness points and gradient;
//! - distβ(L_ab, L_ref): distance from the midpoint of L_ab to the reference segment;
//! - dist_Lref(L_ab) = distα if distα > 0, else −distβ.

use super::Environment;
use parry3d_f64::math::{Pose, Vector as Vec3};
use parry3d_f64::query::{self, ClosestPoints, PointQuery, Ray, RayCast};
use parry3d_f64::shape::Segment;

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

impl Environment {
    /// Distance from `p` to the nearest triangle.
    pub fn point_clearance(&self, p: Vec3) -> f64 {
        self.mesh.distance_to_local_point(p, false)
    }

    /// distα(L_ab) with its witness points.
    pub fn segment_clearance(&self, a: Vec3, b: Vec3) -> SegmentClearance {
        self.segment_clearance_within(a, b, f64::MAX).expect("an unbounded query always finds the mesh")
    }

    /// distα(L_ab) when it is at most `max_dist`, `None` when the segment is farther than that
    /// from every triangle. Small bounds make this the cheap screen for "far from everything".
    pub fn segment_clearance_within(&self, a: Vec3, b: Vec3, max_dist: f64) -> Option<SegmentClearance> {
        let id = Pose::IDENTITY;
        let seg = Segment::new(a, b);
        match query::closest_points(&id, &seg, &id, &self.mesh, max_dist).expect("segment vs trimesh is supported") {
            ClosestPoints::Disjoint => None,
            ClosestPoints::WithinMargin(ps, pm) => {
                let (on_segment, t) = super::geometry::closest_on_segment(ps, a, b);
                Some(SegmentClearance { distance: (ps - pm).length(), on_segment, t, on_mesh: pm })
            }
            ClosestPoints::Intersecting => {
                let t = self.first_hit(a, b).unwrap_or(0.0);
                let x = a + (b - a) * t;
                Some(SegmentClearance { distance: 0.0, on_segment: x, t, on_mesh: x })
            }
        }
    }

    /// The segment parameter of the first triangle that L_ab crosses, if any.
    fn first_hit(&self, a: Vec3, b: Vec3) -> Option<f64> {
        let dir = b - a;
        if dir.length_squared() <= f64::MIN_POSITIVE {
            return (self.point_clearance(a) == 0.0).then_some(0.0);
        }
        self.mesh.cast_local_ray(&Ray::new(a, dir), 1.0, false)
    }

    /// Does segment L_ab touch or cross any triangle?
    pub fn segment_intersects(&self, a: Vec3, b: Vec3) -> bool {
        self.first_hit(a, b).is_some()
    }

    /// Is every point of L_ab at least `d_min` from the mesh? (The roadmap's edge test and
    /// Algorithm 1's line of sight with margin.)
    pub fn line_of_sight(&self, a: Vec3, b: Vec3, d_min: f64) -> bool {
        match self.segment_clearance_within(a, b, d_min) {
            None => true,
            Some(c) => c.distance >= d_min,
        }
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
