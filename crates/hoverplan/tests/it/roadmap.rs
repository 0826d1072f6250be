//! The roadmap: determinism across thread counts, lazy = eager on the found path, Algorithm 1's
//! invariants, densification and the NoPath report.

use hoverplan::env::{Environment, TriangleSoup, Vec3};
use hoverplan::polyline::path_length;
use hoverplan::roadmap::{refine, EdgeChecking, EdgeStatus, Roadmap, RoadmapError};
use hoverplan::scenario::{builtin, Scenario};

fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap().install(f)
}

fn scenario(name: &str, edges: EdgeChecking) -> Scenario {
    let mut s = Scenario::resolve(name).unwrap();
    s.settings.roadmap.edges = edges;
    s
}

type Fingerprint = (Vec<[f64; 3]>, Vec<(u32, u32, u64, EdgeStatus)>);

fn fingerprint(map: &Roadmap) -> Fingerprint {
    (
        map.nodes().iter().map(|p| p.to_array()).collect(),
        map.edges().iter().map(|e| (e.a.0, e.b.0, e.length.to_bits(), e.status())).collect(),
    )
}

#[test]
fn roadmap_is_identical_for_one_and_two_threads() {
    for name in ["maze", "cave"] {
        for edges in [EdgeChecking::Eager, EdgeChecking::Lazy] {
            let s = scenario(name, edges);
            let (m1, r1) = with_threads(1, || s.find_path(7));
            let (m2, r2) = with_threads(2, || s.find_path(7));
            assert_eq!(fingerprint(&m1), fingerprint(&m2), "{name} {edges:?}");
            let (r1, r2) = (r1.unwrap(), r2.unwrap());
            assert_eq!(r1.prepath, r2.prepath);
            assert_eq!(r1.refined, r2.refined);
        }
    }
}

#[test]
fn lazy_finds_the_path_eager_checking_would_accept() {
    for name in builtin::NAMES {
        for seed in 1..=5 {
            let (eager_map, eager) = scenario(name, EdgeChecking::Eager).find_path(seed);
            let (lazy_map, lazy) = scenario(name, EdgeChecking::Lazy).find_path(seed);
            let (eager, lazy) = (eager.unwrap(), lazy.unwrap());
            // Same nodes, same shortest length; lazy checked far fewer edges.
            assert_eq!(eager_map.nodes(), lazy_map.nodes());
            assert!((eager.prepath.length - lazy.prepath.length).abs() < 1e-9, "{name} seed {seed}");
            let checked = lazy_map.edges().iter().filter(|e| e.status() != EdgeStatus::Unchecked).count();
            assert!(checked < eager_map.edges().len(), "{name}: lazy checked {checked} edges");
            // Every edge of the lazy path is one the eager roadmap accepted.
            for w in lazy.prepath.nodes.windows(2) {
                let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
                let e = eager_map.edges().iter().find(|e| e.a == a && e.b == b).expect("edge in eager roadmap");
                assert_eq!(e.status(), EdgeStatus::Free);
            }
        }
    }
}

fn assert_path_ok(s: &Scenario, pre: &[Vec3], refined: &[Vec3], what: &str) {
    let d_min = s.settings.d_min;
    assert_eq!(refined.first(), pre.first(), "{what}");
    assert_eq!(refined.last(), pre.last(), "{what}");
    assert_eq!(refined[0], Vec3::from(s.settings.start), "{what}");
    assert_eq!(*refined.last().unwrap(), Vec3::from(s.settings.goal), "{what}");
    assert!(path_length(refined) <= path_length(pre) + 1e-9, "{what}: refined path is longer");
    for w in refined.windows(2).chain(pre.windows(2)) {
        let c = s.env.segment_clearance(w[0], w[1]).distance;
        assert!(c >= d_min - 1e-9, "{what}: segment clearance {c} < d_min {d_min}");
    }
}

#[test]
fn seeds_one_to_ten_find_clear_refined_paths() {
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        for seed in 1..=10 {
            let (_, r) = s.find_path(seed);
            let r = r.unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
            assert_path_ok(&s, &r.prepath.points, &r.refined, &format!("{name} seed {seed}"));
        }
    }
}

/// The acceptance run: seeds 1..100 on every built-in scenario (slow in debug builds).
#[test]
#[ignore]
fn seeds_one_to_hundred_find_clear_refined_paths() {
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let mut densified = 0;
        for seed in 1..=100 {
            let (_, r) = s.find_path(seed);
            let r = r.unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
            densified += usize::from(r.densify_rounds > 0);
            assert_path_ok(&s, &r.prepath.points, &r.refined, &format!("{name} seed {seed}"));
        }
        eprintln!("{name}: 100/100 with a path, {densified} needed densification");
    }
}

#[test]
fn refinement_keeps_its_invariants_on_random_polylines() {
    // Random walks through the roadmap of random scenes: any clear polyline is a valid Q.
    let s = Scenario::resolve("twostorey").unwrap();
    let map =
        Roadmap::build(&s.env, (s.settings.bounds_min, s.settings.bounds_max), None, 0.4, 300, &s.settings.roadmap, 3);
    let free: Vec<_> = map
        .edges()
        .iter()
        .filter(|e| s.env.line_of_sight(map.nodes()[e.a.0 as usize], map.nodes()[e.b.0 as usize], 0.4))
        .collect();
    let mut checked = 0;
    for (i, start) in free.iter().enumerate().step_by(7) {
        // Walk greedily along free edges from this one.
        let mut pts = vec![map.nodes()[start.a.0 as usize], map.nodes()[start.b.0 as usize]];
        let mut at = start.b;
        for step in 0..12 {
            let Some(e) = free.iter().filter(|e| e.a == at || e.b == at).nth((i + step) % 3) else { break };
            at = if e.a == at { e.b } else { e.a };
            pts.push(map.nodes()[at.0 as usize]);
        }
        for d_incr in [0.05, 0.2, 1.0] {
            let r = refine(&s.env, &pts, 0.4, d_incr);
            assert_eq!((r.first(), r.last()), (pts.first(), pts.last()));
            assert!(path_length(&r) <= path_length(&pts) + 1e-9);
            for w in r.windows(2) {
                assert!(s.env.segment_clearance(w[0], w[1]).distance >= 0.4 - 1e-9);
            }
        }
        checked += 1;
    }
    assert!(checked > 20);
}

#[test]
fn a_boxed_in_start_densifies_to_the_cap_then_reports_no_path() {
    let mut s = Scenario::resolve("simple").unwrap();
    // Close the start into a 1.2 m cube of its own: free space inside it is a 0.2 m cube.
    let mut soup: TriangleSoup = s.env.to_soup();
    let b = soup.vertices.len() as u64;
    let (c, h) = (s.settings.start, 0.6);
    for k in 0..8 {
        soup.vertices.push([
            c[0] + if k & 1 == 0 { -h } else { h },
            c[1] + if k & 2 == 0 { -h } else { h },
            c[2] + if k & 4 == 0 { -h } else { h },
        ]);
    }
    for f in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
        soup.triangles.push([b + f[0], b + f[1], b + f[2]]);
        soup.triangles.push([b + f[0], b + f[2], b + f[3]]);
    }
    s.env = Environment::from_soup(&soup, std::path::Path::new("boxed")).unwrap();
    s.settings.roadmap.max_nodes_factor = 4.0;
    // The mesh is closed, so the goal is provably on the other side: no densification at all.
    assert!(s.env.stats().closed);
    let (map, r) = s.find_path(1);
    assert!(matches!(r, Err(RoadmapError::NoPath { why: hoverplan::roadmap::Disconnected::Separated, .. })), "{r:?}");
    // Every sample accepted is in the start's pocket (here: none, the pocket is a 0.2 m cube).
    assert!(map.nodes().iter().all(|p| (*p - Vec3::from(s.settings.start)).abs().max_element() <= 0.1 + 1e-12));
    // Without it, the roadmap densifies to the cap outside the pocket and the start is cut off.
    s.settings.roadmap.same_region_only = false;
    let (map, r) = s.find_path(1);
    match r {
        Err(RoadmapError::NoPath { nodes, why, .. }) => {
            assert_eq!(nodes, 800);
            assert_eq!(map.nodes().len(), 800);
            assert_eq!(why, hoverplan::roadmap::Disconnected::Start);
            let msg = r.unwrap_err().to_string();
            assert!(msg.contains("800 roadmap nodes") && msg.contains("start"), "{msg}");
        }
        other => panic!("expected NoPath, got {other:?}"),
    }
}

#[test]
fn a_kept_roadmap_answers_other_queries() {
    let s = Scenario::resolve("maze").unwrap();
    let (map, _) = s.find_path(2);
    let n = map.nodes().len();
    let (a, b) = (Vec3::new(14.0, 14.0, 1.0), Vec3::new(2.0, 14.0, 2.0));
    let p = map.query(&s.env, a, b).unwrap();
    assert_eq!((p.points[0], *p.points.last().unwrap()), (a, b));
    assert_eq!(map.nodes().len(), n);
    for w in p.points.windows(2) {
        assert!(s.env.line_of_sight(w[0], w[1], s.settings.d_min));
    }
}

#[test]
fn region_test_rejects_points_inside_closed_obstacles_only() {
    let s = Scenario::resolve("simple").unwrap();
    assert!(s.env.stats().closed);
    let start = Vec3::from(s.settings.start);
    // Inside the closed 1.5 × 3 × 1.5 m block: on the other side of its surface.
    assert!(!s.env.same_region(start, Vec3::new(4.4, 6.9, 0.6)));
    // Regression: this segment enters the block exactly through a vertical edge (counted by two
    // triangles before crossings were re-aimed off edges).
    assert!(!s.env.same_region(start, Vec3::new(4.25, 6.5, 0.75)));
    // Behind the dividing wall, but reachable around it: same side of every surface.
    assert!(s.env.same_region(start, Vec3::new(14.0, 2.0, 1.5)));
    // Outside the room.
    assert!(!s.env.same_region(start, Vec3::new(8.0, 5.0, 5.0)));
}

/// A climb-averse search (height changes weighed 10 times) finds SIMPLE seed 0 a path that
/// climbs a third less than the shortest one (3.3 m of height changes against 5.1), which goes
/// over the low box; weighed once, it is the shortest path itself.
#[test]
fn a_climb_averse_query_climbs_less() {
    let s = Scenario::resolve("simple").unwrap();
    let (map, r) = s.find_path(0);
    let shortest = r.unwrap().prepath;
    let (a, b) = (Vec3::from(s.settings.start), Vec3::from(s.settings.goal));
    let climb = |p: &[Vec3]| p.windows(2).map(|w| (w[1].z - w[0].z).abs()).sum::<f64>();
    let averse = map.query_climbing(&s.env, a, b, 10.0).unwrap();
    assert!(
        climb(&averse.points) < 0.8 * climb(&shortest.points),
        "{} vs {}",
        climb(&averse.points),
        climb(&shortest.points)
    );
    assert!(averse.length >= shortest.length - 1e-9);
    assert!((averse.length - path_length(&averse.points)).abs() < 1e-9);
    assert_eq!(map.query_climbing(&s.env, a, b, 1.0).unwrap().points, shortest.points);
}

/// Doorways are narrow passages: in the generated rooms world (seed 2, the benchmark suite's
/// gen-rooms-5000-s2) with d_min 0.25 m each door leaves a 0.4 × 1.6 m window through a 0.2 m
/// wall. Densifying uniformly, seed 2's roadmap reaches its node cap with start and goal in
/// different components; with half of each round drawn by the bridge test it finds the path.
#[test]
fn the_bridge_test_finds_the_doorways_uniform_densification_misses() {
    use hoverplan::scenario::builtin::{generate_world, WorldKind};
    let (settings, soup) = generate_world(WorldKind::Rooms, 5000, 2);
    let env = Environment::from_soup(&soup, std::path::Path::new("rooms")).unwrap();
    let mut s = Scenario::from_parts(settings, env, "rooms".into(), "rooms".into(), "rooms").unwrap();
    assert!(s.settings.roadmap.bridge_fraction > 0.0, "bridges are on by default");
    let (map, found) = s.find_path(2);
    let found = found.expect("the bridge test finds the doors");
    assert!(found.densify_rounds > 0, "the first, uniform roadmap does not connect them");
    assert!(map.nodes().len() > s.settings.prm_nodes);
    s.settings.roadmap.bridge_fraction = 0.0;
    let (_, uniform) = s.find_path(2);
    assert!(
        matches!(uniform, Err(RoadmapError::NoPath { .. })),
        "uniform densification used to miss them: {:?}",
        uniform.map(|r| r.densify_rounds)
    );
}
