//! Many queries on one world: answers equal single plans, do not depend on order or on the other
//! queries, and a bad query only fails itself.

use hoverplan::plan::{plan, Batch, PlanStatus, Query};
use hoverplan::scenario::Scenario;

fn queries() -> Vec<Query> {
    vec![
        Query { start: [2.0, 2.0, 1.5], goal: [14.0, 2.0, 1.5], seed: None },
        Query { start: [2.0, 8.0, 2.0], goal: [14.0, 8.0, 1.0], seed: Some(4) },
        // Inside SIMPLE's dividing wall: invalid, and must not stop the others.
        Query { start: [8.0, 5.0, 1.5], goal: [14.0, 2.0, 1.5], seed: None },
        Query { start: [14.0, 8.0, 1.5], goal: [3.0, 3.0, 1.0], seed: Some(4) },
    ]
}

#[test]
fn batch_answers_equal_single_plans_in_any_order() {
    let s = Scenario::resolve("simple").unwrap();
    let qs = queries();
    let batch = Batch::new(&s, &qs);
    let plans = batch.plan_all(&qs);
    assert_eq!(plans.len(), qs.len());
    assert_eq!(plans[2].status, PlanStatus::Invalid);
    assert!(plans[2].message.as_deref().unwrap().contains("start"), "{:?}", plans[2].message);
    for (q, p) in qs.iter().zip(&plans).filter(|(_, p)| p.status != PlanStatus::Invalid) {
        assert_eq!(p.status, PlanStatus::Success, "{q:?}: {:?}", p.message);
        // The same query planned alone from a scenario with that start and goal.
        let mut single = s.clone();
        single.settings.start = q.start;
        single.settings.goal = q.goal;
        let alone = plan(&single, q.seed.unwrap_or(s.settings.seed));
        assert_eq!(p.controls, alone.controls, "{q:?}");
    }
    // Reversed order, on a fresh batch: every answer unchanged.
    let rev: Vec<Query> = qs.iter().rev().cloned().collect();
    let again = Batch::new(&s, &rev).plan_all(&rev);
    for (a, b) in plans.iter().zip(again.iter().rev()) {
        assert_eq!(a.status, b.status);
        assert_eq!(a.controls, b.controls);
    }
}
