//! Seed-pinned regressions: each test is a case that once failed (its doc names the world, the
//! seed and what went wrong), kept so that it cannot come back. Which seeds show a failure moves
//! with every change to the solver's path; when one stops showing it, pin another that does.

use hoverplan::nlp::{solve, Contact, InitialGuess, SolveOptions, SolveReport, SolverSettings, SolverStatus};
use hoverplan::plan::{plan, PlanStatus, Problem};
use hoverplan::scenario::Scenario;

/// MAZE seed 62 from the paper's guess, at the large initial penalty of 100, gets stuck: a chord
/// stays deep in a wall while the trust region collapses. The SQP stops there as infeasible
/// after three iterations at a collapsed radius instead of creeping on to its iteration limit,
/// and the planner's fallback guess plans the seed.
#[test]
fn a_collapsed_trust_region_far_from_feasible_ends_the_attempt() {
    let mut s = Scenario::resolve("maze").unwrap();
    // The case is the paper's contact measure; the default ramp plans this seed.
    s.settings.solver.contact = Contact::Guide;
    s.settings.solver.penalty = 100.0;
    s.settings.solver.initial_guess = hoverplan::nlp::InitialGuess::Paper;
    let (_, r) = s.find_path(62);
    let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
    let rep = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(rep.status, SolverStatus::Infeasible);
    assert!(rep.max_violation > s.settings.solver.acceptable_violation, "{}", rep.max_violation);
    assert!(rep.iterations < s.settings.solver.max_iterations);
    let last: Vec<f64> = rep.history.iter().rev().take(3).map(|h| h.radius).collect();
    assert!(last.len() == 3 && last.iter().all(|&r| r <= 1e-5), "{last:?}");
    let p = plan(&s, 62);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    assert!(p.solver.attempts.len() > 1);
}

/// MAZE seed 3 is one of the paper's "stuck crossing a wall" cases: in paper mode, from the
/// tracking guess, a knot chord cuts a corner through a wall, its L_ref is that chord itself, distβ
/// is 0 and the constraint gives no way out (the paper's Fig. 4), so the solver stops at once
/// with the violation equal to d_min. The default (flown) constraints plan the same seed to a
/// verified flight from either guess, and paper mode with the default contact measure
/// (`guide-ramp`) converges with its knot chords clear: its depth term gives the way out that
/// distβ does not. Kept as the
/// regression for that failure (seed 1 was the case for the earlier minimum-jerk tracking
/// guess; seeds 3, 6, 13, 20 and 32 of 1..40 are for the fitted one).
#[test]
fn a_seed_stuck_in_a_wall_in_paper_mode_plans_in_the_default_mode() {
    let mut s = Scenario::resolve("maze").unwrap();
    let flown = hoverplan::plan::plan(&s, 3);
    assert_eq!(flown.status, PlanStatus::Success, "{:?}", flown.message);
    s.settings.solver.fallback_guess = false;
    s.settings.solver.initial_guess = hoverplan::nlp::InitialGuess::Tracking;
    let tracked = hoverplan::plan::plan(&s, 3);
    assert_eq!(tracked.status, PlanStatus::Success, "{:?}", tracked.message);
    s.settings.solver.collision = hoverplan::nlp::CollisionMode::Paper;
    let ramp = hoverplan::plan::plan(&s, 3);
    // Paper mode constrains the knot chords only: its solve gets out of the wall and converges
    // with them clear, though the flight between knots may still pass millimetres inside d_min
    // (since the QP-model stop, 0.397 m at t = 8.63 s), which the verification reports.
    assert_eq!(ramp.solver.status, Some(SolverStatus::Converged), "{:?}", ramp.message);
    assert!(ramp.solver.max_violation <= s.settings.solver.tol_clearance, "{}", ramp.solver.max_violation);
    assert!(ramp.min_clearance_knot_chords >= s.settings.d_min - 1e-3, "{}", ramp.min_clearance_knot_chords);
    s.settings.solver.contact = Contact::Guide;
    let paper = hoverplan::plan::plan(&s, 3);
    assert_ne!(paper.status, PlanStatus::Success);
    assert!(
        (paper.solver.max_violation - s.settings.d_min).abs() < 1e-6,
        "stuck signature: violation {} = d_min {}",
        paper.solver.max_violation,
        s.settings.d_min
    );
}

/// Some MAZE seeds stop with a knot across a wall from where its interval ended: each side's
/// chords kept clear of the wall while the open defect between them tunnelled through it, and
/// the line search found no way to close it (seed 13: a numerical error from the paper's guess
/// with a defect of 0.69 left open, the flight touching the wall and ending 0.69 m from the
/// goal; the fallback guess is off here). The fallback attempt with rows on the gap segments
/// plans it to a verified flight. At the large initial penalty of 100 with the paper's `guide`
/// contact; seeds 11, 153, 15, 58, 66, 72, 74, 83 and 167 were such cases in earlier versions of
/// the solver (with these settings, 67 of seeds 1..300 are now), and at the default penalty
/// none of MAZE seeds 1..300 needs the gap rows: which seeds do changes with every change to
/// the solver's path.
#[test]
fn a_knot_across_a_wall_from_its_interval_end_is_pulled_back() {
    let mut s = Scenario::resolve("maze").unwrap();
    // The case is the paper's contact measure; the default ramp plans this seed.
    s.settings.solver.contact = Contact::Guide;
    s.settings.solver.penalty = 100.0;
    s.settings.solver.initial_guess = hoverplan::nlp::InitialGuess::Paper;
    s.settings.solver.fallback_guess = false;
    let p = plan(&s, 13);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    assert!(p.verification.as_ref().unwrap().min_clearance >= s.settings.d_min);
    assert!(p.solver.attempts.last().unwrap().gap_rows, "{:?}", p.solver.attempts);
    assert!(p.solver.attempts.iter().filter(|a| !a.gap_rows).all(|a| a.status != PlanStatus::Success));
    s.settings.solver.gap_fallback = false;
    assert_ne!(plan(&s, 13).status, PlanStatus::Success, "without the gap rows the seed fails");
}

/// CAVE seed 72 at the default small initial penalty drifts into the tube wall from the paper's
/// guess, with and without gap rows (each attempt stops with a numerical error, a chord still
/// deep in the wall); the last attempt, from the paper's guess at `fallback_penalty`, closes the
/// defects first and plans it to a verified flight. The fitted tracking guess plans this seed
/// at the small penalty (no seed of 1..100 needs the large penalty with it as the fallback), so
/// the fallback guess is off here.
#[test]
fn the_large_penalty_attempt_rescues_a_seed_the_small_one_lets_into_a_wall() {
    let mut s = Scenario::resolve("cave").unwrap();
    s.settings.solver.initial_guess = hoverplan::nlp::InitialGuess::Paper;
    s.settings.solver.fallback_guess = false;
    let p = plan(&s, 72);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    assert!(p.verification.as_ref().unwrap().min_clearance >= s.settings.d_min);
    let (last, rest) = p.solver.attempts.split_last().unwrap();
    assert_eq!(last.penalty, s.settings.solver.fallback_penalty);
    assert!(rest.iter().all(|a| a.penalty == s.settings.solver.penalty && a.status != PlanStatus::Success), "{rest:?}");
    s.settings.solver.fallback_penalty = 0.0;
    assert_ne!(plan(&s, 72).status, PlanStatus::Success, "without the large-penalty attempt the seed fails");
}

/// The second-order correction against the Maratos effect: on CAVE seed 16 the plain SQP creeps
/// through a tail of trust-region-limited steps; with the correction the trust region can grow,
/// and the same verified plan quality is reached in fewer iterations (29 → 19 when pinned;
/// which seeds show it moves with every change to the solver's path).
#[test]
fn the_second_order_correction_shortens_the_tail_on_cave() {
    let plain = Scenario::resolve("cave").unwrap();
    let mut soc = plain.clone();
    soc.settings.solver.second_order_correction = true;
    let (p0, p1) = (plan(&plain, 16), plan(&soc, 16));
    assert_eq!(p0.status, PlanStatus::Success);
    assert_eq!(p1.status, PlanStatus::Success);
    assert!(p1.solver.history.iter().any(|h| h.corrected), "no corrected step was accepted");
    assert!(!p0.solver.history.iter().any(|h| h.corrected));
    assert!(
        p1.solver.iterations < p0.solver.iterations,
        "{} iterations with the correction, {} without",
        p1.solver.iterations,
        p0.solver.iterations
    );
    // Not a worse optimum: J within 1 % of the uncorrected solve's.
    assert!(p1.solver.objective <= 1.01 * p0.solver.objective, "{} vs {}", p1.solver.objective, p0.solver.objective);
}

/// The solve of `name`'s `seed` with `project_stalled` (asserted on by default) and without,
/// after checking that the projected one converged at a point within the tolerances, and the
/// violation of the iterate the projection started from (both solves take the same iterates up
/// to there).
fn with_and_without_projection(name: &str, seed: u64) -> (SolveReport, SolveReport, f64) {
    let s = Scenario::resolve(name).unwrap();
    let set = &s.settings.solver;
    assert!(set.project_stalled, "on by default");
    let (_, r) = s.find_path(seed);
    let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
    let projected = solve(&tr, &x0, set, SolveOptions::default()).expect("the SQP backend runs");
    let mut off = set.clone();
    off.project_stalled = false;
    let crept = solve(&tr, &x0, &off, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(projected.status, SolverStatus::Converged, "{name} {seed}");
    let ev = tr.evaluate(&projected.x, false);
    assert!(ev.max_defect <= set.tol_violation && ev.max_collision <= set.tol_clearance);
    let from = crept.history[projected.iterations].max_violation;
    (projected, crept, from)
}

/// SIMPLE seed 1's J stalls while its defects are still above the tolerance: Newton steps onto
/// the constraints (`project_stalled`) end the solve there, at a point that meets the
/// tolerances, in fewer iterations than the solve that creeps on until an iterate is feasible
/// by itself, and the plan verifies.
#[test]
fn a_stalled_solve_ends_with_newton_steps_onto_the_constraints() {
    let (projected, crept, from) = with_and_without_projection("simple", 1);
    assert_eq!(crept.status, SolverStatus::Converged);
    assert!(projected.iterations < crept.iterations, "{} vs {}", projected.iterations, crept.iterations);
    // The iterate it started from was not feasible by itself.
    let s = Scenario::resolve("simple").unwrap();
    assert!(from > s.settings.solver.tol_violation, "{from}");
    assert!((projected.objective - crept.objective).abs() <= 0.05 * crept.objective);
    let p = plan(&s, 1);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
}

/// MAZE seed 13's J stalls while a violation of centimetres still creeps down (1.3 cm at the
/// stall): the projection starts there, not only once the violation is within
/// `acceptable_violation`, and takes the solve to the tolerances in 8 iterations instead of 14,
/// at a J at most 2 % above the creeping solve's. Without the J limit it projected an iteration
/// earlier, from 1.6 cm, to 227 times the J.
#[test]
fn a_solve_stalled_centimetres_from_feasible_is_projected_near_its_optimum() {
    let (projected, crept, from) = with_and_without_projection("maze", 13);
    assert!(projected.iterations < crept.iterations, "{} vs {}", projected.iterations, crept.iterations);
    let acceptable = SolverSettings::default().acceptable_violation;
    assert!(from > acceptable, "projected from {from}, within the acceptable violation");
    assert!(projected.objective <= 1.02 * crept.objective, "{} vs {}", projected.objective, crept.objective);
}

/// From the paper's hover guess J starts at 0 and climbs while the defects close; a climb is no
/// stall. TWOSTOREY seed 1 stopped after five iterations by the J-stall test when it counted any
/// rise as a stall, projected at a J 8 % above the tracking guess's.
#[test]
fn a_j_still_climbing_from_the_hover_guess_is_no_stall() {
    let s = Scenario::resolve("twostorey").unwrap();
    let set = &s.settings.solver;
    let (_, r) = s.find_path(1);
    let refined = r.unwrap().refined;
    let (tr, x0) = Problem::of(&s).with_guess(InitialGuess::Paper).build(&refined);
    let from_hover = solve(&tr, &x0, set, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(from_hover.status, SolverStatus::Converged);
    assert!(from_hover.iterations > 5, "{} iterations", from_hover.iterations);
    // J climbed over the first five iterations, and the solve went on past them.
    let h = &from_hover.history;
    assert!(h[0].objective == 0.0 && h[4].objective > 0.0);
    // It ends within 5 % of the J reached from the tracking guess on the same path.
    let (tr, x0) = Problem::of(&s).with_guess(InitialGuess::Tracking).build(&refined);
    let tracking = solve(&tr, &x0, set, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(tracking.status, SolverStatus::Converged);
    assert!(
        (from_hover.objective - tracking.objective).abs() <= 0.05 * tracking.objective,
        "{} vs {}",
        from_hover.objective,
        tracking.objective
    );
}

/// MAZE seed 101's first full step from the tracking guess lowered J 260-fold while taking its
/// largest collision violation from 0.23 to 0.53 m (d_min 0.4: a chord 0.13 m past a wall's
/// surface); its attempt never got the chord out (stopped as infeasible), and
/// the paper's guess had to take over. A step through a wall is now a failed trial: the first
/// attempt converges.
#[test]
fn a_step_that_drives_a_chord_through_a_wall_is_backtracked() {
    let s = Scenario::resolve("maze").unwrap();
    let p = plan(&s, 101);
    assert_eq!(p.status, PlanStatus::Success, "{:?}", p.message);
    assert_eq!(p.solver.attempts.len(), 1, "{:?}", p.solver.attempts);
    assert_eq!(p.solver.initial_guess, InitialGuess::Tracking);
    // The first full step was cut back, and no accepted iterate went 2 · d_min deep.
    let (_, r) = s.find_path(101);
    let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
    let rep = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
    assert!(rep.history[0].alpha < 1.0, "{:?}", rep.history[0]);
    assert!(rep.history.iter().all(|h| h.max_violation < 2.0 * s.settings.d_min), "{:?}", rep.history);
}

/// A solve started at a converged solution used to take exactly five iterations, the J-stall
/// test's window, whatever the guess. The test on the QP's model (its step, inside the trust
/// region, would change J by less than `tol_objective`) ends it at once. (From the tracking
/// guess TWOSTOREY seed 1 stops by the J-stall test where the QP still takes a long step, and a
/// restart there goes on: the solve from the effort guess ends by the model test.)
#[test]
fn a_solve_started_at_its_own_solution_ends_at_once() {
    let s = Scenario::resolve("twostorey").unwrap();
    let set = &s.settings.solver;
    let (_, r) = s.find_path(1);
    let (tr, x0) = Problem::of(&s).with_guess(InitialGuess::Effort).build(&r.unwrap().refined);
    let first = solve(&tr, &x0, set, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(first.status, SolverStatus::Converged);
    let again = solve(&tr, &first.x, set, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(again.status, SolverStatus::Converged);
    assert!(again.iterations <= 2, "{} iterations", again.iterations);
    assert!(again.objective <= first.objective * 1.02, "{} vs {}", again.objective, first.objective);
}
