//! The pipeline for one query: roadmap, the effort guess's choice of path, the attempts along
//! it, verification; the part after the roadmap ([`solve_path`]) is shared with batches.

use super::attempts::{self, AttemptSetup, Guesses};
use super::homotopy::cheaper_homotopy;
use super::problem::{Guess, Problem};
use super::report::{Plan, PlanStatus, RoadmapSketch, SolverSummary};
use crate::env::Environment;
use crate::model::{hover_state, position};
use crate::nlp::{self, InitialGuess, SolveOptions};
use crate::roadmap::{self, PathResult, RoadmapError};
use crate::scenario::{Scenario, ScenarioSettings};
use crate::verify;
use std::time::Instant;

/// When the solver must stop for a plan started at `t0`: 15 % of the time limit (5 to 200 ms)
/// before it, leaving time to verify what it has (a verification takes tens of milliseconds on
/// the built-ins; see `bench`).
pub(crate) fn solve_deadline(set: &ScenarioSettings, t0: Instant) -> Option<Instant> {
    set.time_limit.and_then(|t| deadline_after(t0, t - (0.15 * t).clamp(0.005, 0.2)))
}

pub(crate) use crate::scenario::deadline_after;

/// Plans the scenario with `seed`, within the scenario's own `time_limit` if it has one, on the
/// current rayon pool. [`Planner`](super::Planner) sets the seed, the time limit and the
/// threads as options; the plan is the same for any number of threads.
///
/// Not converging, no path and an unsafe result are statuses ([`PlanStatus`]), not errors: a
/// plan is always returned, and only [`PlanStatus::Success`] means verified safe to fly.
///
/// ```
/// let scenario = hoverplan::Scenario::builtin("simple").unwrap()?;
/// let plan = hoverplan::plan(&scenario, 1);
/// assert_eq!(plan.status, hoverplan::PlanStatus::Success);
/// assert_eq!(plan.controls.len(), scenario.settings.horizon_steps);
/// # Ok::<(), hoverplan::scenario::ScenarioError>(())
/// ```
pub fn plan(scenario: &Scenario, seed: u64) -> Plan {
    plan_with(scenario, &scenario.settings, seed)
}

/// [`plan`] with `set` in place of the scenario's settings (the planner's options applied to a
/// copy of them): the scenario's environment and name, everything else from `set`.
pub(crate) fn plan_with(scenario: &Scenario, set: &ScenarioSettings, seed: u64) -> Plan {
    let _span = tracing::info_span!("plan", scenario = %scenario.name, seed).entered();
    let t0 = Instant::now();
    let solve_deadline = solve_deadline(set, t0);
    let mut plan = Plan::empty(set, seed);
    let (map, path) = tracing::info_span!("roadmap")
        .in_scope(|| roadmap::find_path(&scenario.env, &set.roadmap, &set.path_query(), seed, solve_deadline));
    plan.roadmap = RoadmapSketch::of(&map);
    // The effort guess chooses its path by the guesses it makes along two (counted as NLP time,
    // where making a guess belongs); not once the time is up.
    let late = solve_deadline.is_some_and(|d| Instant::now() >= d);
    let (path, made) = match path {
        Ok(main) if set.solver.initial_guess == InitialGuess::Effort && !late => {
            let t = Instant::now();
            let (chosen, made) = cheaper_homotopy(set, &scenario.env, &map, main, solve_deadline);
            plan.timings.nlp += t.elapsed().as_secs_f64();
            (Ok(chosen), made)
        }
        other => (other, None),
    };
    drop(map);
    solve_path(set, &scenario.env, plan, t0, solve_deadline, path, made)
}

/// The rest of the pipeline after the roadmap: the attempts ([`AttemptSetup::schedule`]) from
/// their initial guesses, each verified, until one gives a verified plan. `plan` holds the seed,
/// the roadmap sketch and the defaults; `t0` is when planning started; `made` is the configured
/// guess if already made.
pub(crate) fn solve_path(
    set: &ScenarioSettings,
    env: &Environment,
    mut plan: Plan,
    t0: Instant,
    solve_deadline: Option<Instant>,
    path: Result<PathResult, RoadmapError>,
    made: Option<Guess>,
) -> Plan {
    let p = &set.vehicle;
    let n = set.horizon_steps;
    let h = set.final_time / n as f64;
    let y0 = hover_state(p, set.start, 0.0);
    let path = match path {
        Ok(r) => r,
        Err(e) => {
            if matches!(e, RoadmapError::Timeout { .. }) {
                plan.status = PlanStatus::Timeout;
            }
            plan.message = Some(e.to_string());
            plan.timings.total = t0.elapsed().as_secs_f64();
            plan.timings.roadmap = plan.timings.total;
            return plan;
        }
    };
    plan.timings.roadmap = path.build_s;
    plan.timings.query = path.query_s;
    plan.timings.refine = path.refine_s;
    plan.prepath = path.prepath.points.clone();
    plan.refined = path.refined.clone();

    let problem = Problem::new(set, env).guess_deadline(solve_deadline);
    let verify_deadline = set.time_limit.and_then(|t| deadline_after(t0, t));
    let mut guesses = Guesses::new(made.map(|m| (set.solver.initial_guess, m)));
    let mut report = None;
    let limit = set.time_limit.unwrap_or(f64::INFINITY);
    // What stands if the time runs out before the first solve.
    plan.status = PlanStatus::Timeout;
    plan.message = Some(format!("time limit of {limit} s reached after the roadmap, before the NLP"));
    for setup in AttemptSetup::schedule(&set.solver) {
        if solve_deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let t = Instant::now();
        let (controls, states) = guesses.get(&problem, &path.refined, setup.guess);
        let (tr, x0) = problem.gap_rows(setup.gap_rows).build_from(&path.refined, &controls, states);
        let rep = match nlp::solve(
            &tr,
            &x0,
            &setup.solver(&set.solver),
            SolveOptions { deadline: solve_deadline, resume: None },
        ) {
            Ok(rep) => rep,
            Err(e) => {
                // A backend that could not run at all would fail the same way from any guess.
                plan.timings.nlp += t.elapsed().as_secs_f64();
                plan.status = PlanStatus::NotConverged;
                plan.solver.attempts.push(setup.failed());
                plan.message = Some(e.to_string());
                plan.controls.clear();
                plan.states.clear();
                break;
            }
        };
        tracing::info!(guess = ?setup.guess, gap_rows = setup.gap_rows, penalty = setup.penalty, status = ?rep.status, iterations = rep.iterations, objective = rep.objective, "nlp solved");
        plan.timings.nlp += t.elapsed().as_secs_f64();
        plan.controls = (1..=n).map(|i| tr.control(&rep.x, i)).collect();
        plan.states = (0..=n).map(|j| tr.state(&rep.x, j)).collect();
        plan.solver = SolverSummary::of(&set.solver, &rep, setup.guess, std::mem::take(&mut plan.solver.attempts));
        let hopeless = attempts::hopeless(&rep, &set.solver);
        // Verification stops at the time limit itself (a long flight's 1 ms rollout takes
        // seconds): the plan is then a timeout, as unverified as any.
        let verified = (!hopeless).then(|| {
            let t = Instant::now();
            let rv = tracing::info_span!("verify").in_scope(|| {
                verify::verify_until(env, p, &y0, &plan.controls, h, set.goal, set.d_min, verify_deadline)
            });
            plan.timings.verify += t.elapsed().as_secs_f64();
            rv.map(|(rv, _)| rv)
        });
        if verified.as_ref().is_some_and(Option::is_none) {
            plan.status = PlanStatus::Timeout;
            plan.solver.attempts.push(setup.record(&rep, plan.status));
            plan.message = Some(format!("time limit of {limit} s reached while verifying the plan"));
            break;
        }
        let rv = verified.flatten();
        if let Some(rv) = &rv {
            tracing::info!(safe = rv.safe, min_clearance = rv.min_clearance, "verified");
        }
        let safe = rv.as_ref().is_some_and(|r| r.safe);
        plan.status = attempts::plan_status(rep.status, safe);
        plan.solver.attempts.push(setup.record(&rep, plan.status));
        plan.message = attempts::message(plan.status, &rep, rv.as_ref(), limit, set.d_min);
        if hopeless {
            break;
        }
        report = rv;
        if plan.status == PlanStatus::Success {
            break;
        }
    }
    plan.min_clearance_knot_chords = plan
        .states
        .windows(2)
        .map(|w| env.segment_clearance(position(&w[0]), position(&w[1])).distance)
        .fold(f64::INFINITY, f64::min);
    plan.verification = report;
    if plan.status == PlanStatus::Timeout {
        // Out of time without a verified plan: nothing unverified is handed out to be flown.
        plan.controls.clear();
        plan.states.clear();
    }
    plan.timings.total = t0.elapsed().as_secs_f64();
    tracing::info!(status = ?plan.status, total_s = plan.timings.total, "planned");
    plan
}
