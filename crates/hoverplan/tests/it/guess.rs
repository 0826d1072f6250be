//! The effort guess: it starts near the NLP's optimum, it chooses the cheaper of two paths, and
//! its descent keeps its deadline.

use hoverplan::env::Vec3;
use hoverplan::model::position;
use hoverplan::nlp::{solve, InitialGuess, SolveOptions, SolverStatus};
use hoverplan::plan::{plan, PlanStatus, Problem};
use hoverplan::scenario::Scenario;

/// The effort guess starts near the NLP's optimum: on TWOSTOREY seed 1 the fitted tracking
/// guess's J is 50 times the optimum's, the effort guess's within 10 % of it (6 %), its knots
/// clear of the mesh by d_min, and the solve from it takes under half the iterations of the
/// solve from the paper's guess, to a J no higher (2.8 % lower).
#[test]
fn the_effort_guess_starts_near_the_optimum() {
    let s = Scenario::resolve("twostorey").unwrap();
    let set = &s.settings.solver;
    let (_, r) = s.find_path(1);
    let refined = r.unwrap().refined;
    let solve_from = |g: InitialGuess| {
        let (tr, x0) = Problem::of(&s).with_guess(g).build(&refined);
        let start = tr.evaluate(&x0, false);
        let knots: Vec<Vec3> = (0..=tr.n).map(|i| position(&tr.state(&x0, i))).collect();
        (start, knots, solve(&tr, &x0, set, SolveOptions::default()).expect("the SQP backend runs"))
    };
    let (_, _, paper) = solve_from(InitialGuess::Paper);
    let (tracking, _, _) = solve_from(InitialGuess::Tracking);
    let (effort, knots, rep) = solve_from(InitialGuess::Effort);
    assert_eq!(paper.status, SolverStatus::Converged);
    assert_eq!(rep.status, SolverStatus::Converged);
    let optimum = paper.objective.min(rep.objective);
    assert!(tracking.cost > 10.0 * optimum, "tracking {} vs {}", tracking.cost, optimum);
    assert!((effort.cost - optimum).abs() < 0.1 * optimum, "effort {} vs {}", effort.cost, optimum);
    let clear = knots.iter().map(|&k| s.env.point_clearance(k)).fold(f64::INFINITY, f64::min);
    assert!(clear >= s.settings.d_min, "a knot {clear} m from the mesh");
    assert!(2 * rep.iterations < paper.iterations, "{} vs {} iterations", rep.iterations, paper.iterations);
    assert!(rep.objective <= paper.objective * 1.02, "{} vs {}", rep.objective, paper.objective);
}

/// SIMPLE seed 0 (the README's first command) has a shortest roadmap path over the low box, and
/// from the effort guess along it the plan flew over it at J ≈ 1.0 · 10⁻³. The effort guess
/// also descends along the path of a climb-averse search and keeps the cheaper one: the plan
/// passes beside the box at the J the other seeds reach (7.1 · 10⁻⁵).
#[test]
fn the_effort_guess_takes_the_cheaper_of_two_paths() {
    let mut s = Scenario::resolve("simple").unwrap();
    s.settings.solver.initial_guess = InitialGuess::Effort;
    let p = plan(&s, 0);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    assert!(p.solver.objective < 1e-4, "J = {}", p.solver.objective);
    // The shortest path alone leads over the box.
    let (_, r) = s.find_path(0);
    let (tr, x0) = Problem::of(&s).with_guess(InitialGuess::Effort).build(&r.unwrap().refined);
    let over = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
    assert!(over.objective > 5e-4, "J = {}", over.objective);
}

/// The effort descent starts no round after its deadline: with one already past it returns the
/// tracking guess unchanged, without one it moves it.
#[test]
fn the_effort_descent_starts_no_round_after_its_deadline() {
    let s = Scenario::resolve("twostorey").unwrap();
    let (_, r) = s.find_path(1);
    let refined = r.unwrap().refined;
    let effort =
        |deadline| Problem::of(&s).with_guess(InitialGuess::Effort).guess_deadline(deadline).initial_guess(&refined);
    let fitted = Problem::of(&s).with_guess(InitialGuess::Tracking).initial_guess(&refined);
    assert_eq!(effort(Some(std::time::Instant::now())), fitted);
    assert_ne!(effort(None).0, fitted.0);
}
