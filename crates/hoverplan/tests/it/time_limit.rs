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
    for limit in [0.02, 0.1, 0.25] {
        s.settings.time_limit = Some(limit);
        let p = plan(&s, 1);
        match p.status {
            PlanStatus::Timeout => {
                assert!(p.controls.is_empty() && p.states.is_empty(), "an unverified plan was handed out");
                assert!(p.message.as_deref().unwrap_or("").contains("time limit"), "{:?}", p.message);
            }
            PlanStatus::Success => {
                assert!(p.verification.as_ref().is_some_and(|v| v.safe));
                assert_eq!(p.solver.status, Some(SolverStatus::Timeout));
            }
            other => panic!("budget {limit} s gave {other:?}"),
        }
        // Stopped well before the unlimited solve would have finished (the tight bound, 10 % or
        // 20 ms in release, is measured by the benchmark notes, not asserted here).
        assert!(
            p.timings.total < 0.5 * full.timings.total,
            "{limit} s budget: {} s vs {} s",
            p.timings.total,
            full.timings.total
        );
    }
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
