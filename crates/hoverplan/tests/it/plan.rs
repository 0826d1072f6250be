//! Whole plans, roadmap through verification: they verify, they are identical for any thread
//! count, seed 1 of each built-in hashes to its committed digest, and the verifier, not the
//! solver, has the last word.

use hoverplan::model::hover_state;
use hoverplan::plan::{plan, PlanStatus};
use hoverplan::scenario::{builtin, Scenario};
use hoverplan::verify::{dense_rollout, verify};

#[test]
fn simple_plans_verify_and_the_discrete_map_matches_a_1ms_reference() {
    let s = Scenario::resolve("simple").unwrap();
    let p = plan(&s, 1);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    let v = p.verification.as_ref().unwrap();
    assert!(v.safe && v.min_clearance >= s.settings.d_min);
    assert_eq!(p.states.len(), s.settings.horizon_steps + 1);
    assert_eq!(*p.states.last().unwrap(), hover_state(&s.settings.vehicle, s.settings.goal, 0.0));
    // The solver's knots against the independent 1 ms rollout of the same controls.
    let h = s.settings.final_time / s.settings.horizon_steps as f64;
    let dense = dense_rollout(&s.settings.vehicle, &p.states[0], &p.controls, h);
    let per = (dense.len() - 1) / p.controls.len();
    for (i, knot) in p.states.iter().enumerate() {
        let d = &dense[i * per];
        let err = ((d[0] - knot[0]).powi(2) + (d[1] - knot[1]).powi(2) + (d[2] - knot[2]).powi(2)).sqrt();
        assert!(err < 0.01, "knot {i}: discrete map {err} m from the 1 ms reference");
    }
}

#[test]
fn plans_are_identical_for_one_and_two_threads() {
    for name in ["twostorey", "cave"] {
        let s = Scenario::resolve(name).unwrap();
        let run = |t: usize| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap().install(|| plan(&s, 2));
        let (a, b) = (run(1), run(2));
        assert_eq!(a.status, b.status, "{name}");
        let bits = |p: &hoverplan::plan::Plan| p.controls.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "{name}");
        assert_eq!(a.solver.iterations, b.solver.iterations, "{name}");
    }
}

#[test]
fn the_verifier_catches_a_control_perturbed_into_a_wall() {
    let s = Scenario::resolve("simple").unwrap();
    let p = plan(&s, 1);
    assert_eq!(p.status, PlanStatus::Success);
    let h = s.settings.final_time / s.settings.horizon_steps as f64;
    let mut controls = p.controls.clone();
    // Full roll toward −y (the wall at y = 0) during the second interval.
    controls[1][1] = -0.3;
    let (rep, _) = verify(&s.env, &s.settings.vehicle, &p.states[0], &controls, h, s.settings.goal, s.settings.d_min);
    assert!(!rep.safe);
    assert!(rep.min_clearance < s.settings.d_min, "{rep:?}");
    assert!(rep.min_clearance_time > h, "the violation starts after the perturbed interval begins: {rep:?}");
}

#[test]
fn acceptable_stops_still_face_the_verifier() {
    use hoverplan::nlp::SolverStatus;
    let mut s = Scenario::resolve("simple").unwrap();
    // Absurdly loose acceptable tolerances and one iteration: the solver calls the point
    // acceptable, but one SQP step from the paper's guess is not a safe flight.
    s.settings.solver.max_iterations = 1;
    s.settings.solver.acceptable_violation = 1e9;
    s.settings.solver.acceptable_stationarity = 1e9;
    s.settings.solver.fallback_guess = false;
    let p = hoverplan::plan::plan(&s, 1);
    assert_eq!(p.solver.status, Some(SolverStatus::Acceptable));
    assert_eq!(p.status, PlanStatus::Unsafe, "{:?}", p.message);
    // Off (0): the same stop is reported as the iteration limit.
    s.settings.solver.acceptable_violation = 0.0;
    let p = hoverplan::plan::plan(&s, 1);
    assert_eq!(p.solver.status, Some(SolverStatus::MaxIterations));
    assert_eq!(p.status, PlanStatus::NotConverged);
}

/// The acceptance run (slow in debug builds): seeds 1..10 on all four scenarios.
#[test]
#[ignore]
fn seeds_one_to_ten_on_every_builtin() {
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let ok = (1..=10).filter(|&seed| plan(&s, seed).status == PlanStatus::Success).count();
        eprintln!("{name}: {ok}/10 verified");
        assert_eq!(ok, 10, "{name}");
    }
}

/// FNV-1a over the plan's status, iteration counts and controls rounded to 1e-6 (so the digest
/// names the plan, not the last bits of its floats).
fn digest(p: &hoverplan::plan::Plan) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(format!("{:?}", p.status).as_bytes());
    for a in &p.solver.attempts {
        eat(&(a.iterations as u64).to_le_bytes());
    }
    for u in &p.controls {
        for v in u {
            eat(&((v * 1e6).round() as i64).to_le_bytes());
        }
    }
    h
}

/// Seed 1's plan on each built-in with the QP backend `qp`, digested.
fn seed_one_digests(qp: hoverplan::nlp::QpBackend) -> Vec<(&'static str, u64)> {
    hoverplan::scenario::builtin::NAMES
        .iter()
        .map(|&name| {
            let mut s = Scenario::resolve(name).unwrap();
            s.settings.solver.qp = qp;
            let d = digest(&plan(&s, 1));
            eprintln!("(\"{name}\", 0x{d:016x}),");
            (name, d)
        })
        .collect()
}

/// A change to any of these is a change to the planner's output: make it deliberately and update
/// the digests (print them with `-- --nocapture`). Clarabel is the default QP backend.
#[test]
fn seed_one_plans_match_their_committed_digests() {
    let expected = [
        ("simple", 0x9cd64dd0b5b4b505),
        ("maze", 0xf408192f5cc4fc89),
        ("twostorey", 0xbbec73f42f45739d),
        ("cave", 0x62fcd10f3f966f23),
    ];
    assert_eq!(hoverplan::nlp::SolverSettings::default().qp, hoverplan::nlp::QpBackend::Clarabel);
    assert_eq!(seed_one_digests(hoverplan::nlp::QpBackend::Clarabel), expected);
}

/// The same with `qp = "stagewise"`: its plans are as deterministic, and a change to them is as
/// deliberate.
#[test]
fn seed_one_plans_with_the_stagewise_qp_match_their_committed_digests() {
    let expected = [
        ("simple", 0x235e2094646bee79),
        ("maze", 0xc6a4a650fdfe8284),
        ("twostorey", 0x9bdc8d9e14145ffb),
        ("cave", 0x2dc0500d87dbf7ca),
    ];
    assert_eq!(seed_one_digests(hoverplan::nlp::QpBackend::Stagewise), expected);
}

/// plan.json says how many triangles were read and how many of them are degenerate (kept as the
/// segments and points they are), and carries the plan's own start and goal.
#[test]
fn plan_json_counts_the_mesh_and_its_degenerate_triangles() {
    let s = crate::nlp::tiny_with(hoverplan::env::TriangleSoup {
        vertices: vec![[0.0, 0.0, -50.0], [1.0, 0.0, -50.0], [0.0, 1.0, -50.0], [2.0, 0.0, -50.0]],
        // A proper triangle, a collinear one and a point.
        triangles: vec![[0, 1, 2], [0, 1, 3], [2, 2, 2]],
    });
    let p = plan(&s, 1);
    let doc = hoverplan::plan::plan_json(&s, &p, 0.0);
    assert_eq!(doc["mesh_stats"]["triangles"], 3);
    assert_eq!(doc["mesh_stats"]["degenerate"], 2);
    assert_eq!(doc["scenario"]["start"], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(doc["scenario"]["goal"], serde_json::json!([3.0, 1.0, 1.0]));
}
