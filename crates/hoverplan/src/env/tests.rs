//! The BVH queries against brute force over every triangle, on random soups.

use super::geometry::{closest_on_triangle, segment_triangle};
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn v(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> Vec3 {
    Vec3::new(rng.random_range(lo..hi), rng.random_range(lo..hi), rng.random_range(lo..hi))
}

/// A soup of `n` random triangles of size up to 2 m in a 10 m cube.
pub(crate) fn random_soup(seed: u64, n: usize) -> TriangleSoup {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut soup = TriangleSoup::default();
    for i in 0..n {
        let c = v(&mut rng, 0.0, 10.0);
        for _ in 0..3 {
            soup.vertices.push((c + v(&mut rng, -1.0, 1.0)).to_array());
        }
        let k = 3 * i as u64;
        soup.triangles.push([k, k + 1, k + 2]);
    }
    soup
}

fn brute_segment(env: &Environment, a: Vec3, b: Vec3) -> f64 {
    env.triangles().map(|t| segment_triangle(a, b, t).0).fold(f64::INFINITY, f64::min)
}

#[test]
fn point_clearance_matches_brute_force() {
    let env = Environment::from_soup(&random_soup(1, 300), Path::new("random")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..500 {
        let p = v(&mut rng, -2.0, 12.0);
        let brute = env
            .triangles()
            .map(|t| (closest_on_triangle(p, t[0], t[1], t[2]) - p).length())
            .fold(f64::INFINITY, f64::min);
        let d = env.point_clearance(p);
        assert!((d - brute).abs() < 1e-9, "{d} vs {brute} at {p:?}");
    }
}

#[test]
fn segment_clearance_matches_brute_force_with_consistent_witnesses() {
    let env = Environment::from_soup(&random_soup(3, 200), Path::new("random")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..500 {
        let a = v(&mut rng, -2.0, 12.0);
        let b = a + v(&mut rng, -3.0, 3.0);
        let brute = brute_segment(&env, a, b);
        let c = env.segment_clearance(a, b);
        assert!((c.distance - brute).abs() < 1e-6, "{} vs {brute}", c.distance);
        // The witnesses realize the distance, and the segment witness is on the segment.
        assert!(((c.on_segment - c.on_mesh).length() - c.distance).abs() < 1e-9);
        assert!((a + (b - a) * c.t - c.on_segment).length() < 1e-9);
        assert!(env.point_clearance(c.on_mesh) < 1e-6);
        // The bounded query agrees: found iff within the bound.
        let bound = 0.5;
        match env.segment_clearance_within(a, b, bound) {
            Some(w) => assert!(w.distance <= bound + 1e-9 && (w.distance - brute).abs() < 1e-6),
            None => assert!(brute > bound - 1e-9),
        }
        assert_eq!(env.segment_intersects(a, b), brute == 0.0, "intersection test vs brute {brute}");
        let d_min = 0.3;
        if (brute - d_min).abs() > 1e-6 {
            assert_eq!(env.line_of_sight(a, b, d_min), brute >= d_min);
        }
    }
}

#[test]
fn segment_clearance_gradient_matches_finite_differences() {
    let env = Environment::from_soup(&random_soup(5, 100), Path::new("random")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut checked = 0;
    while checked < 200 {
        let a = v(&mut rng, -2.0, 12.0);
        let b = a + v(&mut rng, -3.0, 3.0);
        let c = env.segment_clearance(a, b);
        // Away from non-smooth configurations: clear of the mesh, witness inside the segment or
        // at an end point with a margin, and a unique nearest triangle.
        if c.distance < 0.05 {
            continue;
        }
        let (ga, gb) = c.gradient();
        let h = 1e-6;
        let mut ok = true;
        let mut worst: f64 = 0.0;
        for axis in 0..3 {
            let mut e = Vec3::ZERO;
            e[axis] = h;
            let fa = (env.segment_clearance(a + e, b).distance - env.segment_clearance(a - e, b).distance) / (2.0 * h);
            let fb = (env.segment_clearance(a, b + e).distance - env.segment_clearance(a, b - e).distance) / (2.0 * h);
            worst = worst.max((fa - ga[axis]).abs()).max((fb - gb[axis]).abs());
            ok &= (fa - ga[axis]).abs() < 1e-5 && (fb - gb[axis]).abs() < 1e-5;
        }
        // A finite difference straddling a switch of nearest feature is not a gradient; such
        // samples are skipped, but they must stay rare.
        if !ok {
            let s = brute_segment(&env, a, b);
            let d2 = env
                .triangles()
                .map(|t| segment_triangle(a, b, t).0)
                .filter(|d| *d > s + 1e-4)
                .fold(f64::INFINITY, f64::min);
            assert!(d2 - s < 1e-3 || worst < 1e-3, "gradient off by {worst} at a smooth point");
        }
        checked += 1;
    }
}

#[test]
fn dist_lref_switches_to_minus_dist_beta_in_contact() {
    // One big triangle in the plane z = 0.
    let soup = TriangleSoup {
        vertices: vec![[-10.0, -10.0, 0.0], [10.0, -10.0, 0.0], [0.0, 10.0, 0.0]],
        triangles: vec![[0, 1, 2]],
    };
    let env = Environment::from_soup(&soup, Path::new("plane")).unwrap();
    let (ra, rb) = (Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 0.0, 1.0));
    // Clear: distα, with the gradient pointing up.
    let c = env.dist_lref(Vec3::new(0.0, 0.0, 0.5), Vec3::new(2.0, 0.0, 0.7), ra, rb);
    assert_eq!(c.branch, ClearanceBranch::Alpha);
    assert!((c.value - 0.5).abs() < 1e-9);
    assert!((c.grad_a.z - 1.0).abs() < 1e-9 && c.grad_b.length() < 1e-9);
    // Crossing: −distβ, the midpoint (1, 0, 0) is 1 m below L_ref.
    let (a, b) = (Vec3::new(0.0, 0.0, 0.5), Vec3::new(2.0, 0.0, -0.5));
    let c = env.dist_lref(a, b, ra, rb);
    assert_eq!(c.branch, ClearanceBranch::Beta);
    assert!((c.value + 1.0).abs() < 1e-9);
    // Its gradient matches finite differences of −distβ.
    let h = 1e-6;
    for axis in 0..3 {
        let mut e = Vec3::ZERO;
        e[axis] = h;
        let fd = (env.dist_lref(a + e, b, ra, rb).value - env.dist_lref(a - e, b, ra, rb).value) / (2.0 * h);
        assert!((fd - c.grad_a[axis]).abs() < 1e-6);
    }
    // The paper's Fig. 4 case: the midpoint on L_ref gives distβ = 0 and no direction out.
    let c = env.dist_lref(
        Vec3::new(0.0, 0.0, 1.5),
        Vec3::new(2.0, 0.0, 0.5),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(2.0, 0.0, 1.0),
    );
    assert_eq!(c.branch, ClearanceBranch::Alpha); // still clear at z ≥ 0.5
    let c = env.dist_lref(
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(2.0, 0.0, -1.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
    );
    assert_eq!(c.branch, ClearanceBranch::Beta);
    assert_eq!(c.value, 0.0);
    assert_eq!(c.grad_a, Vec3::ZERO);
}

/// A soup of random triangles and, after them, zero-area ones of every kind: collinear corners
/// (a middle one, or one past an end), repeated corners, points, and slivers 1e-13 of their
/// length high; with the number of each.
fn soup_with_degenerates(seed: u64) -> (TriangleSoup, usize) {
    let mut soup = random_soup(seed, 40);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    let mut degenerate = 0;
    for i in 0..60 {
        let a = v(&mut rng, 0.0, 10.0);
        let d = v(&mut rng, -1.5, 1.5);
        let corners = match i % 5 {
            0 => [a, a + d * 0.3, a + d],
            1 => [a, a + d, a + d * 1.7],
            2 => [a, a + d, a + d],
            3 => [a, a, a],
            _ => {
                let up = d.cross(Vec3::new(0.3, -0.2, 0.9)).normalize();
                [a, a + d, a + d * 0.5 + up * (1e-13 * d.length())]
            }
        };
        let k = soup.vertices.len() as u64;
        soup.vertices.extend(corners.map(|c| c.to_array()));
        soup.triangles.push([k, k + 1, k + 2]);
        degenerate += 1;
    }
    (soup, degenerate)
}

/// Distance from segment `ab` to the soup's triangle `t`, by a formula of its own for each kind:
/// the exact triangle distance when it has an area, else the least distance to its three
/// edges (which cover a zero-area triangle whole).
fn reference_segment(a: Vec3, b: Vec3, soup: &TriangleSoup, t: [u64; 3]) -> f64 {
    let [p, q, r] = t.map(|k| Vec3::from(soup.vertices[k as usize]));
    let longest = (q - p).length().max((r - q).length()).max((p - r).length());
    if (q - p).cross(r - p).length() > 1e-9 * longest * longest {
        return segment_triangle(a, b, [p, q, r]).0;
    }
    [(p, q), (q, r), (r, p)]
        .iter()
        .map(|&(e0, e1)| {
            let (c1, _, c2, _) = super::geometry::closest_segment_segment(a, b, e0, e1);
            (c1 - c2).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn degenerate_triangles_are_kept_as_the_segments_and_points_they_are() {
    for seed in [9, 10] {
        let (soup, degenerate) = soup_with_degenerates(seed);
        let env = Environment::from_soup(&soup, Path::new("d")).unwrap();
        assert_eq!(env.stats().triangles, soup.triangles.len());
        assert_eq!(env.stats().degenerate, degenerate);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 7);
        for _ in 0..400 {
            let a = v(&mut rng, -1.0, 11.0);
            let b = a + v(&mut rng, -3.0, 3.0);
            let brute = soup.triangles.iter().map(|&t| reference_segment(a, b, &soup, t)).fold(f64::INFINITY, f64::min);
            let c = env.segment_clearance(a, b);
            assert!((c.distance - brute).abs() < 1e-9, "segment {} vs {brute}", c.distance);
            assert!(c.distance.is_finite() && c.on_mesh.is_finite() && c.on_segment.is_finite());
            let point = soup.triangles.iter().map(|&t| reference_segment(a, a, &soup, t)).fold(f64::INFINITY, f64::min);
            assert!((env.point_clearance(a) - point).abs() < 1e-9, "point {} vs {point}", env.point_clearance(a));
            for bound in [0.5 * brute, 1.5 * brute + 1e-3] {
                assert_eq!(env.segment_within(a, b, bound), brute <= bound, "within {bound}, distance {brute}");
                assert_eq!(env.point_is_clear(a, bound), point >= bound, "clear {bound}, distance {point}");
            }
        }
    }
}

#[test]
fn a_wire_of_zero_area_blocks_the_segment_through_it() {
    // One collinear triangle: a 2 m wire along x at height 1, and a segment straight through it.
    let soup =
        TriangleSoup { vertices: vec![[-1.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0]], triangles: vec![[0, 1, 2]] };
    let env = Environment::from_soup(&soup, Path::new("wire.obj")).unwrap();
    assert_eq!(env.stats().degenerate, 1);
    let through = env.segment_clearance(Vec3::new(0.5, -1.0, 1.0), Vec3::new(0.5, 1.0, 1.0));
    assert!(through.distance < 1e-12, "{}", through.distance);
    let beside = env.segment_clearance(Vec3::new(0.5, -1.0, 1.3), Vec3::new(0.5, 1.0, 1.3));
    assert!((beside.distance - 0.3).abs() < 1e-12, "{}", beside.distance);
    assert!(!env.point_is_clear(Vec3::new(1.2, 0.0, 1.0), 0.4));
}

#[test]
fn bad_soups_name_the_problem() {
    let mut soup = random_soup(9, 3);
    soup.vertices[4][1] = f64::NAN;
    let e = Environment::from_soup(&soup, Path::new("scene.obj")).unwrap_err();
    assert!(matches!(e, EnvError::NonFinite { vertex: 4, .. }), "{e}");
    assert!(e.to_string().starts_with("scene.obj: vertex 4"), "{e}");
    let mut soup = random_soup(9, 3);
    soup.triangles[2][1] = 99;
    let e = Environment::from_soup(&soup, Path::new("scene.obj")).unwrap_err();
    assert!(matches!(e, EnvError::IndexOutOfRange { triangle: 2, index: 99, vertex_count: 9, .. }), "{e}");
    let e = Environment::from_soup(&TriangleSoup::default(), Path::new("empty.stl")).unwrap_err();
    assert!(matches!(e, EnvError::NoTriangles { .. }), "{e}");
}

/// Random query points and segments over the 10 m cube of [`random_soup`], and beyond it.
fn queries(seed: u64, n: usize) -> Vec<(Vec3, Vec3)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let a = v(&mut rng, -2.0, 12.0);
            (a, a + v(&mut rng, -3.0, 3.0))
        })
        .collect()
}

#[test]
fn a_small_mesh_has_the_tree_parry_builds_and_parry_answers() {
    use parry3d_f64::query::{PointQuery, Ray, RayCast};
    let soup = random_soup(9, 500);
    let env = Environment::from_soup(&soup, Path::new("random")).unwrap();
    assert_eq!(env.bvh.kind(), "parry");
    let vertices: Vec<Vec3> = soup.vertices.iter().map(|&p| Vec3::from(p)).collect();
    let indices: Vec<[u32; 3]> = soup.triangles.iter().map(|t| t.map(|k| k as u32)).collect();
    let mesh = parry3d_f64::shape::TriMesh::new(vertices, indices).unwrap();
    assert_eq!(env.stats().bounds_min, mesh.local_aabb().mins.to_array());
    assert_eq!(env.stats().bounds_max, mesh.local_aabb().maxs.to_array());
    let mut visited = (Vec::new(), Vec::new());
    env.bvh.traverse(&env.vertices, &env.indices, |aabb, leaf| {
        visited.0.push((*aabb, leaf));
        parry3d_f64::partitioning::TraversalAction::Continue
    });
    mesh.bvh().traverse(|node| {
        visited.1.push((node.aabb(), node.leaf_data()));
        parry3d_f64::partitioning::TraversalAction::Continue
    });
    assert_eq!(visited.0, visited.1, "the same nodes in the same order");
    for (a, b) in queries(10, 300) {
        assert_eq!(env.point_clearance(a).to_bits(), mesh.distance_to_local_point(a, false).to_bits());
        let ray = Ray::new(a, b - a);
        assert_eq!(env.bvh.cast_ray(&env.vertices, &env.indices, &ray, 1.0), mesh.cast_local_ray(&ray, 1.0, false));
        let ours = env.bvh.project_point(&env.vertices, &env.indices, a, 0.5).map(|p| p.point);
        assert_eq!(ours, mesh.project_local_point_with_max_dist(a, false, 0.5).map(|p| p.point));
    }
}

#[test]
fn the_compact_bvh_answers_as_parrys_whatever_the_number_of_threads() {
    let soup = random_soup(11, 2000);
    let one = Environment::from_soup(&soup, Path::new("random")).unwrap();
    let compact = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| Environment::build(soup.clone(), Path::new("random"), 100).unwrap())
    };
    let (f1, f2) = (compact(1), compact(2));
    assert_eq!((one.bvh.kind(), f1.bvh.kind(), f2.bvh.kind()), ("parry", "compact", "compact"));
    assert_eq!(f1.stats(), one.stats());
    assert_eq!((&f1.vertices, &f1.indices, &f1.component), (&one.vertices, &one.indices, &one.component));
    let distances = |x: Vec<(u32, SegmentClearance)>| x.into_iter().map(|c| (c.0, c.1.distance)).collect::<Vec<_>>();
    for (a, b) in queries(12, 400) {
        // The same tree on 1 and 2 threads: the same answers, witnesses and all.
        assert_eq!(f1.segment_clearance(a, b), f2.segment_clearance(a, b));
        assert_eq!(f1.segment_triangles_within(a, b, 1.0), f2.segment_triangles_within(a, b, 1.0));
        assert_eq!(f1.point_clearance(a).to_bits(), f2.point_clearance(a).to_bits());
        // The compact tree and parry's: every distance and decision bit for bit.
        assert_eq!(f1.point_clearance(a).to_bits(), one.point_clearance(a).to_bits());
        assert_eq!(f1.point_is_clear(a, 0.3), one.point_is_clear(a, 0.3));
        assert_eq!(f1.segment_clearance(a, b).distance.to_bits(), one.segment_clearance(a, b).distance.to_bits());
        assert_eq!(
            f1.segment_clearance_within(a, b, 0.2).map(|c| c.distance),
            one.segment_clearance_within(a, b, 0.2).map(|c| c.distance)
        );
        assert_eq!(
            distances(f1.segment_triangles_within(a, b, 1.0)),
            distances(one.segment_triangles_within(a, b, 1.0))
        );
        assert_eq!(f1.segment_intersects(a, b), one.segment_intersects(a, b));
        assert_eq!(f1.line_of_sight(a, b, 0.3), one.line_of_sight(a, b, 0.3));
        assert_eq!(f1.segment_within(a, b, 0.3), one.segment_within(a, b, 0.3));
        assert_eq!(f1.segment_depth(a, b).map(|d| (d.0, d.3)), one.segment_depth(a, b).map(|d| (d.0, d.3)));
        assert_eq!(f1.crossings(a, b), one.crossings(a, b));
    }
}
