//! Property tests (proptest, fixed seeds so a run is reproducible): clearance equals brute force,
//! refined paths keep clearance, RK4 sensitivities match finite differences, scenario files
//! round-trip.

use hoverplan::env::geometry::segment_triangle;
use hoverplan::env::{Environment, Gather, TriangleSoup, Vec3};
use hoverplan::model::{hover_control, hover_state, rk4_interval, rk4_states, VehicleParams};
use hoverplan::roadmap::refine;
use hoverplan::scenario::{Scenario, ScenarioSettings};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use std::path::Path;

fn config(cases: u32) -> Config {
    Config { cases, rng_algorithm: RngAlgorithm::ChaCha, rng_seed: RngSeed::Fixed(0x40e2_91a1), ..Config::default() }
}

fn point(r: f64) -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-r..r)
}

/// CAVE, loaded once for the property tests that query its 65,536-triangle tube.
fn cave() -> &'static Scenario {
    static CAVE: std::sync::OnceLock<Scenario> = std::sync::OnceLock::new();
    CAVE.get_or_init(|| Scenario::resolve("cave").unwrap())
}

/// A segment from the draw `a` to a point between 1.2 m behind and 3 m ahead of it along the
/// tube's axis, at the drawn cross-section `(b[1], b[2] / 2)`.
fn cave_segment(a: [f64; 3], b: [f64; 3]) -> (Vec3, Vec3) {
    (Vec3::from(a), Vec3::new(a[0] + b[0] * 0.3, b[1], b[2] * 0.5))
}

proptest! {
    #![proptest_config(config(96))]

    /// The BVH-pruned segment clearance is the minimum over every triangle of the exact
    /// segment–triangle distance, for random soups and segments.
    #[test]
    fn segment_clearance_equals_brute_force(
        tris in prop::collection::vec(prop::array::uniform3(point(4.0)), 1..40),
        a in point(5.0),
        b in point(5.0),
    ) {
        let soup = TriangleSoup {
            vertices: tris.iter().flatten().copied().collect(),
            triangles: (0..tris.len() as u64).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect(),
        };
        let Ok(env) = Environment::from_soup(&soup, Path::new("proptest")) else {
            return Ok(()); // every triangle degenerate
        };
        let (a, b) = (Vec3::from(a), Vec3::from(b));
        let brute = env.triangles().map(|t| segment_triangle(a, b, t).0).fold(f64::INFINITY, f64::min);
        let got = env.segment_clearance(a, b).distance;
        prop_assert!((got - brute).abs() <= 1e-9 * (1.0 + brute), "bvh {got} vs brute force {brute}");
    }

    /// The shrinking-bound gather returns exactly the prefix of the full gather up to the
    /// nearest distance + band.
    #[test]
    fn near_nearest_gather_is_the_prefix_of_the_full_gather(
        a in prop::array::uniform3(-2.0..42.0f64),
        b in prop::array::uniform3(-4.0..10.0f64),
        reach in 0.1..3.0f64,
        band in 0.0..0.5f64,
        hint in 0u32..100_000,
    ) {
        let (s, (a, b)) = (cave(), cave_segment(a, b));
        let full = s.env.segment_triangles_within(a, b, reach);
        let cut = full.first().map(|f| f.1.distance + band).unwrap_or(0.0);
        let want: Vec<u32> = full.iter().take_while(|c| c.1.distance <= cut).map(|c| c.0).collect();
        let got: Vec<u32> = s.env.segment_triangles_near_nearest(a, b, reach, band).iter().map(|c| c.0).collect();
        prop_assert_eq!(&got, &want);
        // A hint (near, far or out of range) bounds the traversal but never changes the answer.
        let n = s.env.triangles().count() as u32;
        for hint in [want.first().copied(), Some(hint % n), Some(n + 5)] {
            let hinted: Vec<u32> = s
                .env
                .segment_triangles_gather(a, b, &Gather::band(reach, band), hint)
                .iter()
                .map(|c| c.0)
                .collect();
            prop_assert_eq!(&hinted, &want, "hint {:?}", hint);
        }
        // A cap keeps the prefix up to its cap-th distance (ties included), whatever the hint.
        for cap in [1, 5, 48] {
            let last = full.iter().take_while(|c| c.1.distance <= cut).nth(cap - 1).map_or(f64::INFINITY, |c| c.1.distance);
            let want: Vec<u32> =
                full.iter().take_while(|c| c.1.distance <= cut.min(last)).map(|c| c.0).collect();
            for hint in [want.first().copied(), Some(hint % n)] {
                let capped: Vec<u32> = s
                    .env
                    .segment_triangles_gather(a, b, &Gather { cap, ..Gather::band(reach, band) }, hint)
                    .iter()
                    .map(|c| c.0)
                    .collect();
                prop_assert_eq!(&capped, &want, "cap {} hint {:?}", cap, hint);
            }
        }
    }

    /// With the band only near the mesh: a segment whose nearest triangle is within
    /// `band_within` gets its capped band, a farther one its nearest alone (and its ties),
    /// whatever the hint.
    #[test]
    fn a_gather_counts_its_band_only_near_the_mesh(
        a in prop::array::uniform3(-2.0..42.0f64),
        b in prop::array::uniform3(-4.0..10.0f64),
        band_within in 0.0..1.5f64,
        band in 0.0..0.5f64,
        hint in 0u32..100_000,
    ) {
        let (s, (a, b)) = (cave(), cave_segment(a, b));
        let reach = 3.0;
        let full = s.env.segment_triangles_within(a, b, reach);
        let nearest = full.first().map_or(f64::INFINITY, |c| c.1.distance);
        let band_here = if nearest <= band_within { band } else { 0.0 };
        let last = full.iter().take_while(|c| c.1.distance <= nearest + band_here).nth(47);
        let cut = (nearest + band_here).min(last.map_or(f64::INFINITY, |c| c.1.distance));
        let want: Vec<u32> = full.iter().take_while(|c| c.1.distance <= cut).map(|c| c.0).collect();
        let n = s.env.triangles().count() as u32;
        let q = Gather { max_dist: reach, band, band_within, cap: 48 };
        for hint in [None, want.first().copied(), Some(hint % n), full.last().map(|c| c.0)] {
            let got: Vec<u32> = s.env.segment_triangles_gather(a, b, &q, hint).iter().map(|c| c.0).collect();
            prop_assert_eq!(&got, &want, "hint {:?}", hint);
        }
    }

    /// The existence query answers whether the full gather within the same distance is empty.
    #[test]
    fn segment_within_says_whether_any_triangle_is_that_near(
        a in prop::array::uniform3(-2.0..42.0f64),
        b in prop::array::uniform3(-4.0..10.0f64),
        reach in 0.0..3.0f64,
    ) {
        let (s, (a, b)) = (cave(), cave_segment(a, b));
        let any = !s.env.segment_triangles_within(a, b, reach).is_empty();
        prop_assert_eq!(s.env.segment_within(a, b, reach), any);
    }

    /// Algorithm 1 on a collision-free chord of SIMPLE keeps every refined segment at least
    /// d_min from the mesh and ends where the pre-path ends.
    #[test]
    fn refined_paths_keep_clearance(
        a in prop::array::uniform3(0.6..15.4f64),
        b in prop::array::uniform3(0.6..15.4f64),
    ) {
        let s = Scenario::resolve("simple").unwrap();
        let d = s.settings.d_min;
        let (a, b) = (Vec3::new(a[0], a[1] * 0.6, a[2] * 0.2), Vec3::new(b[0], b[1] * 0.6, b[2] * 0.2));
        prop_assume!(s.env.line_of_sight(a, b, d));
        let r = refine(&s.env, &[a, b], d, d / 2.0);
        prop_assert_eq!(r.first().copied(), Some(a));
        prop_assert_eq!(r.last().copied(), Some(b));
        for w in r.windows(2) {
            let c = s.env.segment_clearance(w[0], w[1]).distance;
            prop_assert!(c >= d - 1e-9, "refined segment at {c} m < d_min {d}");
        }
    }

    /// The interval map's exact Jacobians (∂y/∂y0, ∂y/∂u) match central finite differences at
    /// random states and commands.
    #[test]
    fn rk4_sensitivities_match_finite_differences(
        pos in point(3.0),
        vel in prop::array::uniform3(-1.5..1.5f64),
        att in prop::array::uniform2(-0.25..0.25f64),
        du in prop::array::uniform3(-0.2..0.2f64),
        h in 0.5..4.0f64,
    ) {
        let p = VehicleParams::default();
        let mut y = hover_state(&p, pos, 0.1);
        y[3..6].copy_from_slice(&vel);
        y[6..8].copy_from_slice(&att);
        let uh = hover_control(&p);
        let u = [du[0], du[1], uh[2] * (1.0 + du[2])];
        let substeps = (h / 0.05).ceil() as usize;
        let r = rk4_interval(&p, &y, &u, h, substeps);
        let jac = r.jacobians.last().unwrap();
        let end = |y: &[f64; 10], u: &[f64; 3]| *rk4_states(&p, y, u, h, substeps).last().unwrap();
        // Central differences of the end state along each of the 13 inputs (y0 then u).
        let eps = 1e-6;
        for c in 0..13 {
            let (mut yp, mut ym, mut up, mut um) = (y, y, u, u);
            if c < 10 {
                yp[c] += eps;
                ym[c] -= eps;
            } else {
                up[c - 10] += eps;
                um[c - 10] -= eps;
            }
            let (fp, fm) = (end(&yp, &up), end(&ym, &um));
            for row in 0..10 {
                let fd = (fp[row] - fm[row]) / (2.0 * eps);
                let exact = if c < 10 { jac.dy[row][c] } else { jac.du[row][c - 10] };
                prop_assert!((fd - exact).abs() <= 1e-5 * (1.0 + fd.abs()), "input {c}, row {row}: {exact} vs fd {fd}");
            }
        }
    }

    /// Scenario settings written as TOML or JSON read back unchanged.
    #[test]
    fn scenario_files_round_trip(
        lo in prop::array::uniform3(-50.0..0.0f64),
        size in prop::array::uniform3(1.0..50.0f64),
        fs in prop::array::uniform3(0.0..1.0f64),
        fg in prop::array::uniform3(0.0..1.0f64),
        d_min in 0.01..2.0f64,
        nodes in 1usize..5000,
        n in 2usize..60,
        tf in 0.5..500.0f64,
        seed in any::<u64>(),
        mass in 0.2..10.0f64,
        time_limit in prop::option::of(0.01..100.0f64),
    ) {
        let mut s = hoverplan::scenario::builtin::generate("simple").unwrap().0;
        let at = |f: [f64; 3]| std::array::from_fn(|k| lo[k] + f[k] * size[k]);
        s.bounds_min = lo;
        s.bounds_max = std::array::from_fn(|k| lo[k] + size[k]);
        s.start = at(fs);
        s.goal = at(fg);
        s.d_min = d_min;
        s.prm_nodes = nodes;
        s.horizon_steps = n;
        s.final_time = tf;
        s.seed = seed;
        s.time_limit = time_limit;
        s.vehicle.mass = mass;
        s.vehicle.thrust_max = 3.0 * mass * s.vehicle.gravity;
        let toml = toml::to_string(&s).unwrap();
        prop_assert_eq!(&ScenarioSettings::parse(&toml, false, Path::new("p.toml")).unwrap(), &s);
        let json = serde_json::to_string(&s).unwrap();
        prop_assert_eq!(&ScenarioSettings::parse(&json, true, Path::new("p.json")).unwrap(), &s);
    }
}
