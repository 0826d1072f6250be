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

/// Runs `f` on its own thread and waits for it at most 10 s (a generous bound: the point is
/// that it returns at all, not how fast).
fn returns<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    returns_within(10, what, f)
}

/// [`returns`] with a bound of `seconds`.
fn returns_within<T: Send + 'static>(seconds: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(seconds))
        .unwrap_or_else(|_| panic!("{what}: no answer within {seconds} s"))
}

/// SIMPLE with `edit` applied to its settings and a time limit of 50 ms (the settings are set
/// directly, past the memory budget's check: these are the long runs the deadline must stop).
fn simple_with(edit: impl FnOnce(&mut hoverplan::ScenarioSettings)) -> Scenario {
    let mut s = Scenario::resolve("simple").unwrap();
    s.settings.time_limit = Some(0.05);
    edit(&mut s.settings);
    s
}

fn assert_timeout(what: &str, s: Scenario) {
    let p = returns(what, move || plan(&s, 1));
    assert_eq!(p.status, PlanStatus::Timeout, "{what}: {:?}", p.message);
    assert!(p.controls.is_empty(), "{what}: an unverified plan was handed out");
}

/// An interval of two million RK4 sub-steps (tf = 10⁶ s): the NLP's first evaluation (with
/// sensitivities) took 8 s, the deadline was looked at only after it.
#[test]
fn a_million_substep_interval_stops_at_the_deadline_in_the_nlp() {
    use hoverplan::nlp::InitialGuess;
    for guess in [InitialGuess::Paper, InitialGuess::Tracking, InitialGuess::Effort] {
        assert_timeout(
            &format!("{guess:?}"),
            simple_with(|s| {
                s.final_time = 1e6;
                s.solver.initial_guess = guess;
            }),
        );
    }
}

/// 10⁸ sub-steps per interval (tf = 10⁴ s, max_step 10 µs): the tracking guess's linear maps
/// alone took half a minute.
#[test]
fn the_tracking_guess_stops_at_the_deadline() {
    use hoverplan::nlp::InitialGuess;
    assert_timeout(
        "tracking",
        simple_with(|s| {
            s.final_time = 1e4;
            s.integrator.max_step = 1e-5;
            s.solver.initial_guess = InitialGuess::Tracking;
        }),
    );
}

/// A million roadmap nodes took 38 s to sample and connect, whatever the time limit.
#[test]
fn a_million_node_roadmap_stops_at_the_deadline() {
    assert_timeout("prm_nodes 1e6", simple_with(|s| s.prm_nodes = 1_000_000));
}

/// Algorithm 1 over a pre-path subdivided every micrometre (16 million points, each step a
/// line-of-sight query).
#[test]
fn the_refinement_stops_at_the_deadline() {
    assert_timeout("d_incr 1e-6", simple_with(|s| s.roadmap.d_incr = Some(1e-6)));
}

/// A solve that stops at its iteration limit is verified; a 50 000 s flight's 1 ms rollout
/// (5·10⁷ steps) took seconds past the time limit.
#[test]
fn the_verification_stops_at_the_time_limit() {
    assert_timeout(
        "tf 5e4",
        simple_with(|s| {
            s.final_time = 5e4;
            s.integrator.max_step = 1e3;
            s.solver.max_iterations = 1;
        }),
    );
}

/// min-time's search built the roadmap once more without the deadline.
#[test]
fn min_time_stops_at_its_time_limit() {
    let s = simple_with(|s| s.final_time = 1e6);
    let (p, _, _) =
        returns("min-time", move || hoverplan::plan::min_time(&s, 1, &hoverplan::plan::MinTimeOptions::default()));
    assert_eq!(p.status, PlanStatus::Timeout, "{:?}", p.message);
    let s = simple_with(|s| s.prm_nodes = 1_000_000);
    let (p, _, _) = returns("min-time, 1e6 nodes", move || {
        hoverplan::plan::min_time(&s, 1, &hoverplan::plan::MinTimeOptions::default())
    });
    assert_eq!(p.status, PlanStatus::Timeout, "{:?}", p.message);
}

/// A flight whose intervals have ten million sub-steps each: every replan's first evaluation
/// ran for minutes past its 50 ms budget; now each stops there, ten fail at the start hover and
/// the flight ends. Each failed replan's commands are still verified over a 100 s interval (7 s
/// in all in a debug build on an idle core), so the bound is 120 s, against the tens of minutes
/// ten such replans took.
#[test]
fn a_flight_of_huge_intervals_stops_each_replan_at_its_budget() {
    use hoverplan::plan::{fly, FlyOptions};
    let mut s = Scenario::resolve("simple").unwrap();
    s.settings.integrator.max_step = 1e-5;
    let opt = FlyOptions { interval: 100.0, replan_budget: 0.05, budget_iterations: None, ..FlyOptions::default() };
    let f = returns_within(120, "fly", move || fly(&s, 1, &opt));
    assert!(!f.reached);
    assert!(f.replans.iter().all(|r| r.status != "accepted"), "{:?}", f.replans);
}
