//! Time budgets: the planner stops early with a verified plan or status `timeout`, never hands
//! out an unverified plan, and a budget that is never reached changes nothing.

use hoverplan::nlp::SolverStatus;
use hoverplan::plan::{plan, PlanStatus};
use hoverplan::scenario::Scenario;

#[test]
fn a_tiny_budget_on_cave_stops_early_with_a_verified_plan_or_timeout() {
    let mut s = Scenario::resolve("cave").unwrap();
    let full = plan(&s, 1);
    assert_eq!(full.status, PlanStatus::Success);
    // Budgets well inside the unlimited plan's own time, so that each one is reached (how
    // tightly it is kept, 10 % or 20 ms in release, is measured by the benchmark notes, not
    // asserted here: tests do not time the machine).
    // The machine's speed can change between the unlimited run and these, so a larger share
    // may not be reached after all (the solve then converges in time): at least one must be.
    let mut stopped = 0;
    for share in [0.1, 0.25, 0.5] {
        let limit = share * full.timings.total;
        s.settings.time_limit = Some(limit);
        let p = plan(&s, 1);
        match p.status {
            PlanStatus::Timeout => {
                assert!(p.controls.is_empty() && p.states.is_empty(), "an unverified plan was handed out");
                assert!(p.message.as_deref().unwrap_or("").contains("time limit"), "{:?}", p.message);
                stopped += 1;
            }
            PlanStatus::Success => {
                // Stopped by the budget with the best verified iterate so far, or converged
                // within it: verified either way.
                assert!(p.verification.as_ref().is_some_and(|v| v.safe));
                match p.solver.status {
                    Some(SolverStatus::Timeout) => stopped += 1,
                    Some(SolverStatus::Converged | SolverStatus::Acceptable) => {}
                    other => panic!("budget {limit} s: success with solver status {other:?}"),
                }
            }
            other => panic!("budget {limit} s gave {other:?}"),
        }
    }
    assert!(stopped > 0, "no budget stopped the planner");
}

#[test]
fn a_budget_never_reached_gives_the_same_plan() {
    let mut s = Scenario::resolve("simple").unwrap();
    let free = plan(&s, 1);
    s.settings.time_limit = Some(600.0);
    let bounded = plan(&s, 1);
    assert_eq!(bounded.status, PlanStatus::Success);
    assert_eq!(bounded.controls, free.controls);
    assert_eq!(bounded.solver.iterations, free.solver.iterations);
}

#[test]
fn receding_horizon_flights_reach_the_goal_holding_hover_terminated_plans() {
    use hoverplan::plan::{fly, FlyOptions};
    use hoverplan::verify::verify;
    for name in ["simple", "twostorey"] {
        let s = Scenario::resolve(name).unwrap();
        // A budget no replan reaches, so the flight is reproducible.
        let opt = FlyOptions { replan_budget: 60.0, budget_iterations: None, ..FlyOptions::default() };
        let f = fly(&s, 1, &opt);
        assert!(f.reached, "{name}: {:?}", f.message);
        // Replans happen every `execute_steps` intervals while flying.
        assert!(f.replans.len() >= f.controls.len() / opt.execute_steps);
        let set = &s.settings;
        let y0 = hoverplan::model::hover_state(&set.vehicle, set.start, 0.0);
        let (rep, _) = verify(&s.env, &set.vehicle, &y0, &f.controls, f.interval, set.goal, set.d_min);
        assert!(rep.safe, "{name}: the whole flight fails verification: {rep:?}");
        // Same seed, same flight.
        assert_eq!(fly(&s, 1, &opt).controls, f.controls);
    }
}

/// Replans capped at two SQP iterations, with a wall-clock bound no replan reaches: flights
/// that are the same on any machine.
fn two_iterations_per_replan() -> hoverplan::plan::FlyOptions {
    hoverplan::plan::FlyOptions {
        replan_budget: 60.0,
        budget_iterations: None,
        replan_iterations: Some(2),
        ..hoverplan::plan::FlyOptions::default()
    }
}

/// A replan cut short (here by an iteration cap, the deterministic counterpart of the time
/// budget) still flies when its commands verify, and the next replan resumes its solve while
/// the vehicle holds its hover: two SQP iterations per replan still bring MAZE to its goal.
#[test]
fn replans_cut_to_two_iterations_resume_and_reach_the_goal() {
    use hoverplan::plan::fly;
    use hoverplan::verify::verify;
    let s = Scenario::resolve("maze").unwrap();
    let opt = two_iterations_per_replan();
    let f = fly(&s, 1, &opt);
    assert!(f.reached, "{:?}", f.message);
    assert!(f.replans.iter().all(|r| r.iterations <= 2));
    assert!(f.replans.iter().any(|r| r.resumed), "no replan resumed a cut-short solve");
    assert!(f.replans.iter().any(|r| r.resumed && r.status == "accepted"), "no resumed solve was flown");
    let set = &s.settings;
    let y0 = hoverplan::model::hover_state(&set.vehicle, set.start, 0.0);
    let (rep, _) = verify(&s.env, &set.vehicle, &y0, &f.controls, f.interval, set.goal, set.d_min);
    assert!(rep.safe, "the whole flight fails verification: {rep:?}");
    assert_eq!(fly(&s, 1, &opt).controls, f.controls, "same seed, same flight");
}

/// At two SQP iterations per replan, SIMPLE seed 1 comes to a sub-goal hover from which every
/// replan at the plan's small penalty stops with a numerical error, the same way each time, and
/// the flight gave up after ten. A replan after a failure at a hover starts at the large
/// `fallback_penalty` instead (the planner's own last resort), and the flight reaches its goal.
#[test]
fn a_replan_after_a_failure_at_a_hover_takes_the_large_penalty() {
    use hoverplan::plan::fly;
    let mut s = Scenario::resolve("simple").unwrap();
    let opt = two_iterations_per_replan();
    let f = fly(&s, 1, &opt);
    assert!(f.reached, "{:?}", f.message);
    s.settings.solver.fallback_penalty = 0.0;
    let without = fly(&s, 1, &opt);
    assert!(!without.reached, "without the large penalty the flight should stop at a hover");
    assert!(without.message.as_deref().unwrap_or("").contains("ten replans"), "{:?}", without.message);
}

/// A plan cut short at two SQP iterations can end within the verifier's tolerances but not at
/// rest (up to 2 cm/s). TWOSTOREY seed 2 accepted such a plan, ten replans then failed at its
/// end, and the hover commands held meanwhile let the vehicle climb to 0.20 m under the ceiling
/// (d_min 0.4). A replan whose end could drift that way while held is now refused, and this
/// flight reaches its goal, safe throughout.
#[test]
fn a_plan_whose_held_hover_would_drift_into_the_mesh_is_refused() {
    use hoverplan::plan::fly;
    use hoverplan::verify::verify;
    let s = Scenario::resolve("twostorey").unwrap();
    let f = fly(&s, 2, &two_iterations_per_replan());
    let set = &s.settings;
    let y0 = hoverplan::model::hover_state(&set.vehicle, set.start, 0.0);
    let (rep, _) = verify(&s.env, &set.vehicle, &y0, &f.controls, f.interval, set.goal, set.d_min);
    assert!(rep.min_clearance >= set.d_min, "the flight came to {} m of the mesh", rep.min_clearance);
    assert!(f.reached, "{:?}", f.message);
    assert!(rep.safe, "{rep:?}");
}
