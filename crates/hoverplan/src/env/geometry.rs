//! Exact closest-point primitives on points, segments and triangles.
//!
//! These are independent of parry: the brute-force checks in the tests and the verifier use them
//! to confirm what the BVH queries return.

use parry3d_f64::math::Vector as Vec3;

/// The closest point to `p` on segment `ab`, and its parameter `t ∈ [0, 1]`.
pub fn closest_on_segment(p: Vec3, a: Vec3, b: Vec3) -> (Vec3, f64) {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= f64::MIN_POSITIVE {
        return (a, 0.0);
    }
    let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
    (a + ab * t, t)
}

/// The distance from `p` to segment `ab`.
pub fn distance_to_segment(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    (closest_on_segment(p, a, b).0 - p).length()
}

/// The closest point to `p` on the triangle `(a, b, c)` (Ericson, Real-Time Collision Detection
/// §5.1.5, by Voronoi regions).
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    closest_on_triangle_face(p, a, b, c).0
}

/// [`closest_on_triangle`], and whether `p` lies in the face's Voronoi region (it projects
/// onto the interior, not onto an edge or a corner).
fn closest_on_triangle_face(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, bool) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, false);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, false);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, false);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, false);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, false);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, false);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, true)
}

/// Closest points between segments `p1q1` and `p2q2` (Ericson §5.1.9): `(c1, s, c2, t)`.
pub fn closest_segment_segment(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3) -> (Vec3, f64, Vec3, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    let eps = f64::MIN_POSITIVE;
    let (s, t);
    if a <= eps && e <= eps {
        return (p1, 0.0, p2, 0.0);
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 0.0 { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    (p1 + d1 * s, s, p2 + d2 * t, t)
}

/// Where segment `ab` crosses triangle `(p, q, r)`, as the segment parameter, if it does
/// (Möller–Trumbore restricted to `t ∈ [0, 1]`; coplanar overlaps report `None` here and are
/// caught by the edge distances in [`segment_triangle`]).
pub fn segment_crosses_triangle(a: Vec3, b: Vec3, p: Vec3, q: Vec3, r: Vec3) -> Option<f64> {
    segment_crossing(a, b, p, q, r).map(|(t, _)| t)
}

/// Like [`segment_crosses_triangle`], with the crossing's margin: the smallest barycentric
/// coordinate of the hit point (0 on an edge or a vertex, where two triangles may both report
/// the same crossing).
pub fn segment_crossing(a: Vec3, b: Vec3, p: Vec3, q: Vec3, r: Vec3) -> Option<(f64, f64)> {
    let dir = b - a;
    let e1 = q - p;
    let e2 = r - p;
    let h = dir.cross(e2);
    let det = e1.dot(h);
    let scale = e1.length() * e2.length() * dir.length();
    if det.abs() <= 1e-14 * scale {
        return None;
    }
    let inv = 1.0 / det;
    let s = a - p;
    let u = inv * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = s.cross(e1);
    let v = inv * dir.dot(qv);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = inv * e2.dot(qv);
    (0.0..=1.0).contains(&t).then_some((t, u.min(v).min(1.0 - u - v)))
}

/// How deep segment `ab` crosses triangle `tri`, with the gradient with respect to `a` and `b`;
/// `None` when it does not cross. The depth is how far the segment must move to stop crossing:
/// its nearer end point back to the triangle's plane, or the crossing point out through the
/// nearest edge, whichever is less. It is 0 exactly where the segment starts touching, so the
/// signed clearance "distance when clear, −depth when crossing" is continuous across contact,
/// and its gradient is never zero inside (the paper's dist_Lref jumps there, and its distβ
/// vanishes in the case of its Fig. 4). Per triangle, so it needs no closed mesh.
pub fn crossing_depth(a: Vec3, b: Vec3, tri: [Vec3; 3]) -> Option<(f64, Vec3, Vec3)> {
    let (t, _) = segment_crossing(a, b, tri[0], tri[1], tri[2])?;
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
    let (sa, sb) = (n.dot(a - tri[0]), n.dot(b - tri[0]));
    let x = a + (b - a) * t;
    let mut best = (sa.abs(), n * sa.signum(), Vec3::ZERO);
    if sb.abs() < best.0 {
        best = (sb.abs(), Vec3::ZERO, n * sb.signum());
    }
    let gap = sa - sb;
    for k in 0..3 {
        let (c, _) = closest_on_segment(x, tri[k], tri[(k + 1) % 3]);
        let e = (x - c).length();
        if e < best.0 && e > 0.0 && gap.abs() > 0.0 {
            // e = |x − c| with x = a + t (b − a), t = s_a / (s_a − s_b): ∂e/∂x = u, and x moves
            // with a and b along the segment and through t.
            let u = (x - c) / e;
            let along = (b - a).dot(u);
            let ga = u * (1.0 - t) + n * (-sb / (gap * gap) * along);
            let gb = u * t + n * (sa / (gap * gap) * along);
            best = (e, ga, gb);
        }
    }
    Some(best)
}

/// Can segment `ab` come within `bound` of triangle `tri`? A cheap necessary test, tried
/// before the exact [`segment_triangle`], whose three segment–segment and two point–triangle
/// problems cost several times more: `false` when both end points lie farther than `bound` on
/// one side of the triangle's plane, or the segment misses the triangle's bounding sphere
/// (about its centroid) inflated by `bound`. Most triangles a BVH traversal reaches fail it.
pub fn segment_may_reach_triangle(a: Vec3, b: Vec3, tri: [Vec3; 3], bound: f64) -> bool {
    // A margin for the rounding of both tests: they must never reject a triangle within bound.
    let bound = bound + 1e-9 * (1.0 + bound.abs());
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    let (da, db) = (n.dot(a - tri[0]), n.dot(b - tri[0]));
    if da * db > 0.0 && da.abs().min(db.abs()).powi(2) > bound * bound * n.length_squared() {
        return false;
    }
    let c = (tri[0] + tri[1] + tri[2]) * (1.0 / 3.0);
    let r2 = (tri[0] - c).length_squared().max((tri[1] - c).length_squared()).max((tri[2] - c).length_squared());
    let (q, _) = closest_on_segment(c, a, b);
    let reach = bound + r2.sqrt();
    (q - c).length_squared() <= reach * reach
}

/// [`segment_triangle`] when the pair may be within `bound` (see
/// [`segment_may_reach_triangle`]), `None` when it certainly is not.
pub fn segment_triangle_within(a: Vec3, b: Vec3, tri: [Vec3; 3], bound: f64) -> Option<(f64, Vec3, f64, Vec3)> {
    segment_may_reach_triangle(a, b, tri, bound).then(|| segment_triangle(a, b, tri))
}

/// Exact distance between segment `ab` and triangle `tri`, with the witness points
/// `(distance, on_segment, t, on_triangle)`.
pub fn segment_triangle(a: Vec3, b: Vec3, tri: [Vec3; 3]) -> (f64, Vec3, f64, Vec3) {
    if let Some(t) = segment_crosses_triangle(a, b, tri[0], tri[1], tri[2]) {
        let x = a + (b - a) * t;
        return (0.0, x, t, x);
    }
    let mut best = (f64::INFINITY, a, 0.0, a);
    let mut consider = |ps: Vec3, t: f64, pt: Vec3| {
        let d = (ps - pt).length();
        if d < best.0 {
            best = (d, ps, t, pt);
        }
    };
    let mut faces = 0;
    for (s, t) in [(a, 0.0), (b, 1.0)] {
        let (q, face) = closest_on_triangle_face(s, tri[0], tri[1], tri[2]);
        consider(s, t, q);
        faces += usize::from(face);
    }
    // Both ends over the face, and no crossing: the segment's projection lies inside the
    // triangle, the distance to the plane is linear along it without a sign change, so an end
    // point is closest and no edge can be nearer.
    if faces == 2 {
        return best;
    }
    for k in 0..3 {
        let (c1, s, c2, _) = closest_segment_segment(a, b, tri[k], tri[(k + 1) % 3]);
        consider(c1, s, c2);
    }
    best
}

/// Formats a point as `(x, y, z)` for messages.
pub fn fmt_point(p: [f64; 3]) -> String {
    let c = p.map(|x| {
        let s = format!("{x:.3}");
        let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    });
    format!("({}, {}, {})", c[0], c[1], c[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::math::Pose;
    use parry3d_f64::query;
    use parry3d_f64::shape::{Segment, Triangle};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn segment_triangle_agrees_with_parry_and_its_witnesses_realize_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut v = || Vec3::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let mut crossings = 0;
        for _ in 0..5000 {
            let (a, b, t0, t1, t2) = (v(), v(), v(), v(), v());
            let d = checked_against_parry(a, b, [t0, t1, t2]);
            crossings += usize::from(d == 0.0);
        }
        assert!(crossings > 100, "the sample must include crossing segments");
        // Short segments near a triangle's face (sub-step chords along a wall), where both ends
        // often lie over the face and the edges are skipped.
        let mut over_face = 0;
        for _ in 0..5000 {
            let (t0, t1, t2) = (v(), v(), v());
            let n = (t1 - t0).cross(t2 - t0).normalize();
            let (u, w): (f64, f64) = (rng_unit(&mut v), rng_unit(&mut v));
            let (u, w) = if u + w > 1.0 { (1.0 - u, 1.0 - w) } else { (u, w) };
            let a = t0 + (t1 - t0) * u + (t2 - t0) * w + n * (0.5 * rng_unit(&mut v) - 0.1);
            let b = a + v() * 0.05;
            let d = checked_against_parry(a, b, [t0, t1, t2]);
            let face = |p| closest_on_triangle_face(p, t0, t1, t2).1;
            over_face += usize::from(face(a) && face(b) && d > 0.0);
        }
        assert!(over_face > 1000, "the sample must hold segments over the face: {over_face}");
    }

    /// [`segment_triangle`] for `ab` and `tri`, checked: its distance is parry's, and its
    /// witnesses lie on the segment (at its parameter) and on the triangle, that distance apart.
    fn checked_against_parry(a: Vec3, b: Vec3, tri: [Vec3; 3]) -> f64 {
        let (d, ps, t, pt) = segment_triangle(a, b, tri);
        let id = Pose::IDENTITY;
        let reference =
            query::distance(&id, &Segment::new(a, b), &id, &Triangle::new(tri[0], tri[1], tri[2])).unwrap().distance;
        assert!((d - reference).abs() < 1e-7, "{d} vs parry {reference}");
        assert!(((ps - pt).length() - d).abs() < 1e-9);
        assert!((a + (b - a) * t - ps).length() < 1e-9);
        assert!((closest_on_triangle(pt, tri[0], tri[1], tri[2]) - pt).length() < 1e-9);
        d
    }

    /// A number in [0, 1) from the sampler of 3-vectors in [−2, 2)³.
    fn rng_unit(v: &mut impl FnMut() -> Vec3) -> f64 {
        (v().x + 2.0) / 4.0
    }

    #[test]
    fn the_reach_test_keeps_every_triangle_within_the_bound_and_rejects_most_far_ones() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut v = |s: f64| Vec3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s));
        let mut rejected = 0;
        for _ in 0..20000 {
            // Small triangles and short segments spread over a box, as a traversal meets them.
            let (c, a) = (v(3.0), v(3.0));
            let (b, tri) = (a + v(0.3), [c + v(0.2), c + v(0.2), c + v(0.2)]);
            let d = segment_triangle(a, b, tri).0;
            for bound in [d, d * (1.0 + 1e-12), d + 0.1] {
                assert!(segment_may_reach_triangle(a, b, tri, bound), "rejected at {bound}, distance {d}");
            }
            rejected += usize::from(!segment_may_reach_triangle(a, b, tri, 0.5 * d));
        }
        assert!(rejected > 10000, "only {rejected} of 20000 rejected at half the distance");
    }

    #[test]
    fn crossing_depth_vanishes_at_contact_and_its_gradient_matches_differences() {
        let tri = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 2.0, 0.0)];
        // Crossing near the middle, the lower end point nearer the plane: depth = its distance.
        let (d, ga, gb) = crossing_depth(Vec3::new(0.5, 0.5, -0.1), Vec3::new(0.5, 0.5, 1.0), tri).unwrap();
        assert!((d - 0.1).abs() < 1e-12 && (ga.z - -1.0).abs() < 1e-12 && gb == Vec3::ZERO, "{d} {ga:?} {gb:?}");
        // Crossing near an edge: the way out is sideways, through the edge y = 0.
        let (d, ..) = crossing_depth(Vec3::new(0.5, 0.05, -1.0), Vec3::new(0.5, 0.05, 1.0), tri).unwrap();
        assert!((d - 0.05).abs() < 1e-12, "{d}");
        // Leaving through the edge, the depth goes to 0 continuously and the crossing ends.
        let (d, ..) = crossing_depth(Vec3::new(0.5, 1e-9, -1.0), Vec3::new(0.5, 1e-9, 1.0), tri).unwrap();
        assert!(d < 1e-8);
        assert!(crossing_depth(Vec3::new(0.5, -1e-9, -1.0), Vec3::new(0.5, -1e-9, 1.0), tri).is_none());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut checked = 0;
        for _ in 0..2000 {
            let mut v =
                || Vec3::new(rng.random_range(-1.0..2.0), rng.random_range(-1.0..2.0), rng.random_range(-1.0..1.0));
            let (a, b) = (v(), v());
            let Some((d, ga, gb)) = crossing_depth(a, b, tri) else { continue };
            let eps = 1e-7;
            for k in 0..3 {
                let mut e = Vec3::ZERO;
                e[k] = eps;
                let f = |a: Vec3, b: Vec3| crossing_depth(a, b, tri).map(|r| r.0);
                let (Some(pa), Some(ma), Some(pb), Some(mb)) = (f(a + e, b), f(a - e, b), f(a, b + e), f(a, b - e))
                else {
                    continue;
                };
                // Skip points where the minimum switches between its three options.
                if ((pa - ma) / (2.0 * eps) - (pa - d) / eps).abs() > 1e-3 {
                    continue;
                }
                assert!(((pa - ma) / (2.0 * eps) - ga[k]).abs() < 1e-5, "∂/∂a{k} at {a:?} {b:?}");
                assert!(((pb - mb) / (2.0 * eps) - gb[k]).abs() < 1e-5, "∂/∂b{k} at {a:?} {b:?}");
                checked += 1;
            }
        }
        assert!(checked > 300, "only {checked} derivatives compared");
    }
}
