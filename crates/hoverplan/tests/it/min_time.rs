//! Minimum time: the fastest verified flight by bisection over tf, and the trade of flight time
//! against effort.

use hoverplan::plan::{min_time, MinTimeOptions, PlanStatus};
use hoverplan::scenario::Scenario;

/// One test for both searches: the weighted one is judged against the fastest, so the fastest
/// search (the slowest thing this file does) runs once.
#[test]
fn min_time_finds_a_shorter_verified_flight_and_a_time_weight_trades_it_for_effort() {
    let s = Scenario::resolve("simple").unwrap();
    let (fast, fast_s, probes) = min_time(&s, 1, &MinTimeOptions { rel_tol: 0.1, effort_weight: 0.0 });
    assert_eq!(fast.status, PlanStatus::Success);
    let tf_fast = fast_s.settings.final_time;
    assert!(tf_fast < s.settings.final_time, "{tf_fast}");
    assert_eq!(*fast.times.last().unwrap(), tf_fast);
    // The returned plan is the fastest probe that verified, and a faster one failed.
    let fastest_ok =
        probes.iter().filter(|q| q.status == PlanStatus::Success).map(|q| q.final_time).fold(f64::INFINITY, f64::min);
    assert_eq!(fastest_ok, tf_fast);
    assert!(probes.iter().any(|q| q.status != PlanStatus::Success && q.final_time < tf_fast));
    let v = fast.verification.as_ref().unwrap();
    assert!(v.safe && v.min_clearance >= s.settings.d_min);

    // With a weight on effort the search settles on a slower flight that costs less effort.
    let (p, found, probes) = min_time(&s, 1, &MinTimeOptions { rel_tol: 0.1, effort_weight: 2e4 });
    assert_eq!(p.status, PlanStatus::Success);
    assert!(p.verification.as_ref().unwrap().safe);
    let tf = found.settings.final_time;
    assert!(tf > tf_fast && tf <= s.settings.final_time, "weighted tf {tf} vs fastest {tf_fast}");
    assert!(p.solver.objective < fast.solver.objective, "a slower flight costs less effort");
    // The chosen plan has the best weighted score among the verified probes.
    let score = |tf: f64, j: f64| tf + 2e4 * j;
    let best = probes
        .iter()
        .filter(|q| q.status == PlanStatus::Success)
        .map(|q| score(q.final_time, q.objective.unwrap()))
        .fold(f64::INFINITY, f64::min);
    assert!((score(tf, p.solver.objective) - best).abs() < 1e-12);
}
