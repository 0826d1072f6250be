//! IPOPT (feature `ipopt`) on the same NLP: it must reach the SQP's optimum where both
//! converge, and its failures must be statuses with reasons, not panics. Built with the feature
//! only: `cargo test -p hoverplan --features ipopt --test it -- ipopt::`.

use crate::nlp::tiny;
use hoverplan::env::Vec3;
use hoverplan::nlp::{ipopt, solve, Backend, CollisionMode, IpoptOption, SolveOptions, SolverStatus};
use hoverplan::plan::{plan, PlanStatus, Problem};
use hoverplan::scenario::Scenario;

#[test]
fn ipopt_reaches_the_sqp_optimum_of_a_tiny_problem() {
    // N = 4: IPOPT needs at least as many variables (42) as equalities (40); N = 3 has 29
    // for 30, which it rejects as Not_Enough_Degrees_Of_Freedom.
    let mut s = tiny();
    s.settings.horizon_steps = 4;
    let path = [Vec3::from(s.settings.start), Vec3::from(s.settings.goal)];
    let (tr, x0) = Problem::of(&s).build(&path);
    let sqp = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
    let rep = ipopt::solve_until(&tr, &x0, &s.settings.solver, None).unwrap();
    assert_eq!(rep.status, SolverStatus::Converged, "{rep:?}");
    assert!(rep.max_violation <= 1e-6, "{}", rep.max_violation);
    // Within the SQP's own J tolerance: it stops once its QP's model would change J by less
    // than `tol_objective` (0.3 %); 2 · 10⁻⁴ apart, IPOPT the lower (within 10⁻⁴ before that test).
    assert!(
        (rep.objective - sqp.objective).abs() <= s.settings.solver.tol_objective * sqp.objective,
        "{} vs {}",
        rep.objective,
        sqp.objective
    );
}

#[test]
fn ipopt_plans_simple_in_paper_mode_and_the_plan_verifies() {
    let mut s = Scenario::resolve("simple").unwrap();
    s.settings.solver.backend = Backend::Ipopt;
    s.settings.solver.collision = CollisionMode::Paper;
    let p = plan(&s, 1);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    assert_eq!(p.solver.name, "ipopt");
    assert!(p.verification.as_ref().unwrap().min_clearance >= s.settings.d_min);
}

#[test]
fn an_option_ipopt_rejects_is_named_in_the_plan_message() {
    let mut s = Scenario::resolve("simple").unwrap();
    s.settings.solver.backend = Backend::Ipopt;
    s.settings.solver.ipopt_options.insert("no_such_option".into(), IpoptOption::Int(3));
    let p = plan(&s, 1);
    assert_ne!(p.status, PlanStatus::Success);
    let m = p.message.unwrap_or_default();
    assert!(m.contains("no_such_option"), "{m}");
    // Not retried from the other guesses: it would fail the same way.
    assert_eq!(p.solver.attempts.len(), 1, "{:?}", p.solver.attempts);
}
