//! Receding-horizon flight (the paper's closing idea): plan a short horizon toward a sub-goal on
//! the refined path that always ends in a hover (the paper's y_f), fly the first few intervals,
//! replan from the state reached, until the goal hover is reached. The vehicle always holds a
//! verified, hover-terminated plan: a replan that fails (or does not verify) is dropped and the
//! held plan goes on, which at worst brings the vehicle to a safe hover at its sub-goal.

use super::guess::arc_length_guess;
use super::problem::Problem;
use crate::env::Vec3;
use crate::model::VehicleParams;
use crate::model::{hover_control, hover_state, position, rk4_states, rk4_states_until, speed, Control, State};
use crate::nlp::{solve, SolveOptions, SolverStatus, SqpState};
use crate::polyline::{nearest_arc_length, path_length, point_at_arc_length, sub_path};
use crate::scenario::Scenario;
use crate::verify::{self, hover_tolerances, END_POS_TOL, END_VEL_TOL};
use serde::Serialize;
use std::time::Instant;

/// The adaptive replan budget's floor, s (see [`FlyOptions::budget_iterations`]). Measured
/// (`hoverplan fly <name> --seeds 1..10 --threads 1 --time-limit 0.006`): a fixed 6 ms keeps the
/// MAZE replans' p99 at 8.1 ms and flies SIMPLE, MAZE and TWOSTOREY 10/10.
pub const MIN_REPLAN_BUDGET: f64 = 0.006;

/// The adaptive budget from the timed replans so far: total solve seconds and SQP iterations of
/// those that completed one, and how many replans in a row completed none.
#[derive(Debug, Default)]
struct Budget {
    seconds: f64,
    iterations: usize,
    empty: u32,
}

impl Budget {
    fn next(&self, opt: &FlyOptions) -> f64 {
        // An iteration cap is the deterministic budget: the clock then only bounds it.
        let Some(k) = opt.budget_iterations.filter(|_| opt.replan_iterations.is_none()) else {
            return opt.replan_budget;
        };
        let b = if self.iterations == 0 {
            MIN_REPLAN_BUDGET * 2f64.powi(self.empty.min(30) as i32)
        } else {
            k * self.seconds / self.iterations as f64
        };
        b.max(MIN_REPLAN_BUDGET).min(opt.replan_budget)
    }

    fn record(&mut self, solve_s: f64, iterations: usize) {
        if iterations == 0 {
            self.empty += 1;
        } else {
            self.seconds += solve_s;
            self.iterations += iterations;
            self.empty = 0;
        }
    }
}

/// Receding-horizon settings.
#[derive(Debug, Clone)]
pub struct FlyOptions {
    /// Intervals per short-horizon plan.
    pub horizon_steps: usize,
    /// Interval length, s.
    pub interval: f64,
    /// Intervals flown before each replan.
    pub execute_steps: usize,
    /// How far along the refined path each sub-goal lies: this speed times the horizon, m/s.
    pub lookahead_speed: f64,
    /// Wall-clock budget per replan, s (the solve stops by then; its result must still verify):
    /// the fixed budget, or with `budget_iterations` the adaptive budget's cap.
    pub replan_budget: f64,
    /// The adaptive budget (the default): each replan may take this many SQP iterations at the
    /// mean time per iteration measured over the flight's replans so far, at least
    /// [`MIN_REPLAN_BUDGET`] and at most `replan_budget`. Before any iteration has been timed it
    /// starts at the floor and doubles after each replan that completed none. `None`, or with
    /// `replan_iterations` set: the fixed `replan_budget`.
    pub budget_iterations: Option<f64>,
    /// SQP iterations per replan, if limited: the deterministic counterpart of the budget (a
    /// real-time iteration scheme). A cut-short solve is resumed by the next replan, like one
    /// that ran out of budget.
    pub replan_iterations: Option<usize>,
    /// Give up after this many replans.
    pub max_replans: usize,
    /// Initial elastic penalty of each replan's SQP, if not the scenario's `solver.penalty`. A
    /// replan starts from the held plan's rollout and must reach an iterate that verifies within
    /// its budget, and a large penalty closes the defects first. Measured (`fly <name> --seeds
    /// 1..10 --threads 1`): with `--replan-iterations 2`, at the plan's 0.03 SIMPLE, MAZE and
    /// TWOSTOREY reach the goal in 9, 9 and 8 of 10 flights, at 100 in 10 each; with the
    /// adaptive budget, at 0.03 all four 10/10 in each of three runs, at 100 TWOSTOREY 9/10 in
    /// two of four (seed 2: ten replans in a row failed at a hover). So it stays the plan's.
    pub replan_penalty: Option<f64>,
}

impl Default for FlyOptions {
    fn default() -> Self {
        FlyOptions {
            horizon_steps: 6,
            interval: 1.0,
            execute_steps: 2,
            lookahead_speed: 0.6,
            replan_budget: 0.5,
            budget_iterations: Some(2.0),
            replan_iterations: None,
            max_replans: 400,
            replan_penalty: None,
        }
    }
}

/// One replan.
#[derive(Debug, Clone, Serialize)]
pub struct Replan {
    /// Flight time at which it started, s.
    pub t: f64,
    /// Wall-clock solve time (NLP and verification), s.
    pub solve_s: f64,
    /// `accepted`, or why the held plan was kept (`not_converged`, `unsafe`, ...).
    pub status: String,
    /// SQP iterations.
    pub iterations: usize,
    /// It continued the previous replan's cut-short solve (see `FlyOptions::replan_iterations`).
    pub resumed: bool,
}

/// A flown receding-horizon flight.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Reached the goal hover.
    pub reached: bool,
    /// Why not, when not.
    pub message: Option<String>,
    /// The executed commands, each held for `interval` s.
    pub controls: Vec<Control>,
    /// The states at the interval boundaries (controls + 1).
    pub states: Vec<State>,
    /// Every replan.
    pub replans: Vec<Replan>,
    /// The refined path the sub-goals were taken from.
    pub refined: Vec<Vec3>,
    /// Interval length, s.
    pub interval: f64,
    /// Wall-clock seconds for the roadmap stage.
    pub roadmap_s: f64,
}

/// The flight of a vehicle that starts at its goal: one interval of hover commands, reached,
/// with no roadmap and no replan.
fn at_the_goal(scenario: &Scenario, opt: &FlyOptions) -> Flight {
    let p = &scenario.settings.vehicle;
    let y0 = hover_state(p, scenario.settings.start, 0.0);
    let u = hover_control(p);
    let substeps = scenario.settings.integrator.substeps(opt.interval);
    let end = *rk4_states(p, &y0, &u, opt.interval, substeps).last().expect("non-empty");
    Flight {
        reached: true,
        message: Some("the start is the goal: the vehicle holds its hover".into()),
        controls: vec![u],
        states: vec![y0, end],
        replans: Vec::new(),
        refined: vec![Vec3::from(scenario.settings.start), Vec3::from(scenario.settings.goal)],
        interval: opt.interval,
        roadmap_s: 0.0,
    }
}

/// Flies the scenario by receding horizon with `seed` for the roadmap.
pub fn fly(scenario: &Scenario, seed: u64, opt: &FlyOptions) -> Flight {
    let set = &scenario.settings;
    let p = &set.vehicle;
    let t0 = Instant::now();
    if (Vec3::from(set.start) - Vec3::from(set.goal)).length() <= END_POS_TOL {
        return at_the_goal(scenario, opt);
    }
    // The route to fly along; the scenario's `time_limit` bounds replans (see `FlyOptions`), not
    // this search.
    let path = crate::roadmap::find_path(&scenario.env, &set.roadmap, &set.path_query(), seed, None).1;
    let roadmap_s = t0.elapsed().as_secs_f64();
    let y0 = hover_state(p, set.start, 0.0);
    let mut flight = Flight {
        reached: false,
        message: None,
        controls: Vec::new(),
        states: vec![y0],
        replans: Vec::new(),
        refined: Vec::new(),
        interval: opt.interval,
        roadmap_s,
    };
    let refined = match path {
        Ok(r) => r.refined,
        Err(e) => {
            flight.message = Some(e.to_string());
            return flight;
        }
    };
    flight.refined = refined.clone();
    let total = path_length(&refined);
    let (n, h) = (opt.horizon_steps, opt.interval);
    let substeps = set.integrator.substeps(h);
    let goal = Vec3::from(set.goal);
    // The held plan: its remaining commands (it ends in a verified hover).
    let mut held: Vec<Control> = Vec::new();
    let mut failures = 0;
    let mut resume: Option<Resume> = None;
    let mut timing = Budget::default();
    for _ in 0..opt.max_replans {
        let y = *flight.states.last().expect("non-empty");
        let t_now = flight.controls.len() as f64 * h;
        if (position(&y) - goal).length() <= END_POS_TOL && speed(&y) <= END_VEL_TOL {
            flight.reached = true;
            return flight;
        }
        // Sub-goal: lookahead along the refined path from where the vehicle is.
        let s_now = nearest_arc_length(&refined, position(&y));
        let s_goal = (s_now + opt.lookahead_speed * n as f64 * h).min(total);
        let sub = if s_goal >= total { goal } else { point_at_arc_length(&refined, s_goal).0 };
        let yf = hover_state(p, sub.to_array(), 0.0);
        let t = Instant::now();
        let guide = sub_path(&refined, s_now, s_goal);
        let resumed = resume.take().filter(|r: &Resume| r.continues(&y, &yf)).map(|r| r.state);
        let was_resumed = resumed.is_some();
        let budget = timing.next(opt);
        // After a failed replan at a hover, the next starts at the planner's large
        // `fallback_penalty`: from the same hover the same small-penalty solve tends to fail the
        // same way (a numerical error) until ten in a row end the flight. `fly <name> --seeds
        // 1..10 --threads 1 --replan-iterations 2` (deterministic): SIMPLE, MAZE, TWOSTOREY,
        // CAVE reached 9, 9, 9, 10 of 10 without it, 10, 10, 9, 10 with it; with the adaptive
        // budget on a loaded machine 78/80 flights without, 80/80 with.
        let rescue = held.is_empty() && failures > 0;
        let (status, iterations, last) = replan(
            scenario,
            &y,
            &yf,
            &held,
            &guide,
            (n, h, substeps),
            (budget, rescue),
            opt,
            &refined,
            resumed.as_ref(),
        );
        let solve_s = t.elapsed().as_secs_f64();
        timing.record(solve_s, iterations);
        resume = last.map(|state| Resume { y, yf, state });
        let status = match status {
            Ok(controls) => {
                held = controls;
                failures = 0;
                "accepted".to_string()
            }
            Err(why) => {
                // A solve cut short by the budget after at least one iteration goes on in the
                // next replan: that is progress, not a failure (`max_replans` still bounds the
                // flight). A budget too short for even one iteration is a failure.
                if resume.is_none() || iterations == 0 {
                    failures += 1;
                }
                why
            }
        };
        flight.replans.push(Replan { t: t_now, solve_s, status, iterations, resumed: was_resumed });
        if held.is_empty() {
            // Nothing held: the vehicle is at a hover (start, or a reached sub-goal) and stays.
            if failures >= 10 {
                flight.message = Some("ten replans in a row failed at a hover; the vehicle stays there".into());
                return flight;
            }
            held = vec![hover_control(p)];
        }
        // Fly the first k commands of the held plan (all that is left of it, if fewer), with the
        // verifier's 1 ms integration standing in for the vehicle: the next replan starts from
        // the state it reaches, and the whole flight re-verifies exactly.
        let k = opt.execute_steps.min(held.len());
        for u in held.drain(..k) {
            let y = *flight.states.last().expect("non-empty");
            let end = *verify::dense_rollout(p, &y, &[u], h).last().expect("non-empty");
            flight.controls.push(u);
            flight.states.push(end);
        }
    }
    flight.message = Some(format!("goal not reached after {} replans", opt.max_replans));
    flight
}

/// Where a replan that was cut short stopped: the next replan continues from there when
/// it poses the same problem (the vehicle held its hover, so the start and sub-goal are
/// unchanged), so a budget too short for one whole solve still converges over several.
struct Resume {
    y: State,
    yf: State,
    state: SqpState,
}

impl Resume {
    /// Nearly the same problem: a start and a sub-goal that moved by at most the drift of a held
    /// hover that ended within the verifier's tolerances (the sub-goal follows the start's
    /// projection on the path), so its iterate is still a near-solution.
    fn continues(&self, y: &State, yf: &State) -> bool {
        let near = |a: &State, b: &State| a.iter().zip(b).all(|(a, b)| (a - b).abs() <= RESUME_DRIFT);
        near(&self.y, y) && near(&self.yf, yf)
    }
}

/// Does a plan ending in `end` leave the vehicle in a hover that hover commands keep? The
/// verifier checks the end position and speed; a plan cut short by the budget can also end at
/// rest but tilted, or off the hover thrust, and the hover commands that follow (while replans
/// fail) then accelerate it: MAZE seed 3 once drifted at 0.25 m/s from a 27 mrad tilt into a
/// wall. The attitude and thrust lag their commands (τ_att, τ_thr), so a tilt θ adds about
/// g θ τ_att of speed and a thrust error ΔT about ΔT τ_thr / m: both are held to the verifier's
/// 2 cm/s.
fn holds_hover(p: &VehicleParams, end: &State) -> bool {
    let (tilt, thrust) = hover_tolerances(p);
    end[6].abs() <= tilt && end[7].abs() <= tilt && (end[9] - p.hover_thrust()).abs() <= thrust
}

/// See [`Resume::continues`]: 5 cm, 5 cm/s, 0.05 rad, 0.05 N.
const RESUME_DRIFT: f64 = 0.05;

/// One short-horizon solve from `y` to the hover `yf`, warm-started from `resume` (the last
/// state of a cut-short solve of nearly this problem) or else the held plan. Returns its
/// commands if it converged, or ran out of budget at a point whose 1 ms rollout still verifies
/// (the solver's feasible iterate of lowest J, else its last), else why not; with the SQP
/// iterations, and the state to resume from when it was cut short.
#[allow(clippy::too_many_arguments)]
fn replan(
    scenario: &Scenario,
    y: &State,
    yf: &State,
    held: &[Control],
    guide: &[Vec3],
    (n, h, substeps): (usize, f64, usize),
    (budget, rescue): (f64, bool),
    opt: &FlyOptions,
    refined: &[Vec3],
    resume: Option<&SqpState>,
) -> (Result<Vec<Control>, String>, usize, Option<SqpState>) {
    let set = &scenario.settings;
    let p = &set.vehicle;
    let deadline = super::pipeline::deadline_after(Instant::now(), budget);
    // Warm start: the held commands, then hover; states by rollout from y (so the defects start
    // at zero), the last knot the sub-goal hover. Without a held plan: the paper's guess.
    let (controls, mut states) = if held.is_empty() {
        arc_length_guess(p, guide, n)
    } else {
        let uh = hover_control(p);
        let controls: Vec<Control> = (0..n).map(|i| held.get(i).copied().unwrap_or(uh)).collect();
        let mut states = vec![*y];
        for u in &controls {
            let last = *states.last().expect("non-empty");
            let Some(rolled) = rk4_states_until(p, &last, u, h, substeps, deadline) else {
                return (Err("timeout".into()), 0, None);
            };
            states.push(*rolled.last().expect("non-empty"));
        }
        (controls, states)
    };
    states[0] = *y;
    let (tr, x0) = Problem::new(set, &scenario.env).horizon(n, h, *y, *yf).build_from(refined, &controls, states);
    let mut solver = set.solver.clone();
    solver.penalty = opt.replan_penalty.unwrap_or(solver.penalty);
    if rescue && set.solver.fallback_penalty > 0.0 {
        solver.penalty = set.solver.fallback_penalty;
    }
    if let Some(k) = opt.replan_iterations {
        solver.max_iterations = k.max(1);
    }
    let mut rep = match solve(&tr, &x0, &solver, SolveOptions { deadline, resume }) {
        Ok(rep) => rep,
        Err(e) => return (Err(e.to_string()), 0, None),
    };
    let cut_short = rep.status == SolverStatus::Timeout
        || (rep.status == SolverStatus::MaxIterations && opt.replan_iterations.is_some());
    let last = if cut_short { rep.resume.take() } else { None };
    // Cut short, the solver returns its feasible iterate of lowest J if it met one, else its
    // last: not optimal, but commands whose 1 ms rollout the verification below accepts only if
    // they keep d_min and end in the sub-goal hover, like any other plan's.
    if !(matches!(rep.status, SolverStatus::Converged | SolverStatus::Acceptable) || cut_short) {
        return (Err(format!("{:?}", rep.status).to_lowercase()), rep.iterations, last);
    }
    let controls: Vec<Control> = (1..=n).map(|i| tr.control(&rep.x, i)).collect();
    // The verification runs whole, after the budget: a solve cut short by it counts only if its
    // commands verify (its size is in the CLI's memory budget, `budget::rollout`).
    let (rv, rollout) = verify::verify(&scenario.env, p, y, &controls, h, [yf[0], yf[1], yf[2]], set.d_min);
    let end = rollout.last().expect("non-empty");
    // (`verify` also checks that the hover commands held after the end, while replans fail,
    // keep d_min.)
    if !rv.safe || !holds_hover(p, end) {
        return (Err("unsafe".into()), rep.iterations, last);
    }
    (Ok(controls), rep.iterations, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_adaptive_budget_starts_at_its_floor_doubles_while_empty_and_follows_the_iteration_time() {
        let opt = FlyOptions::default();
        let mut b = Budget::default();
        assert_eq!(b.next(&opt), MIN_REPLAN_BUDGET);
        b.record(0.007, 0);
        b.record(0.013, 0);
        assert_eq!(b.next(&opt), 4.0 * MIN_REPLAN_BUDGET, "two empty replans in a row");
        // Two iterations at 30 ms each on average.
        b.record(0.09, 3);
        assert!((b.next(&opt) - 0.06).abs() < 1e-12, "{}", b.next(&opt));
        b.record(0.03, 1);
        assert!((b.next(&opt) - 0.06).abs() < 1e-12);
        // Within the floor and the cap.
        b.record(0.0, 1000);
        assert_eq!(b.next(&opt), MIN_REPLAN_BUDGET);
        let slow = Budget { seconds: 100.0, iterations: 1, empty: 0 };
        assert_eq!(slow.next(&opt), opt.replan_budget);
        let fixed = FlyOptions { budget_iterations: None, replan_budget: 0.3, ..opt.clone() };
        assert_eq!(b.next(&fixed), 0.3);
        let capped = FlyOptions { replan_iterations: Some(2), ..opt };
        assert_eq!(b.next(&capped), capped.replan_budget, "an iteration cap is the budget");
    }

    /// A plan's end at rest but tilted, or off the hover thrust, is no hover: held with hover
    /// commands it picks up speed. Within the tolerances a second of hover commands adds at most
    /// about the verifier's 2 cm/s; at MAZE seed 3's 27 mrad it added eight times that.
    #[test]
    fn only_a_level_hover_at_hover_thrust_holds() {
        let p = VehicleParams::default();
        let hover = hover_state(&p, [1.0, 2.0, 3.0], 0.0);
        assert!(holds_hover(&p, &hover));
        let speed_after_a_second =
            |y: &State| speed(verify::dense_rollout(&p, y, &[hover_control(&p)], 1.0).last().unwrap());
        let (tilt, thrust) = hover_tolerances(&p);
        for k in [6, 7] {
            let mut y = hover;
            y[k] = 0.99 * tilt;
            assert!(holds_hover(&p, &y));
            assert!(speed_after_a_second(&y) <= 1.5 * END_VEL_TOL, "{}", speed_after_a_second(&y));
            y[k] = 0.027;
            assert!(!holds_hover(&p, &y));
            assert!(speed_after_a_second(&y) > 5.0 * END_VEL_TOL, "{}", speed_after_a_second(&y));
        }
        let mut y = hover;
        y[9] += 1.0;
        assert!(!holds_hover(&p, &y));
        assert!(speed_after_a_second(&y) > END_VEL_TOL);
        y[9] = p.hover_thrust() + 0.99 * thrust;
        assert!(holds_hover(&p, &y));
        assert!(speed_after_a_second(&y) <= 1.5 * END_VEL_TOL, "{}", speed_after_a_second(&y));
    }
}
