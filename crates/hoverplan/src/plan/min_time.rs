//! Minimum time: the smallest tf for which a verified plan exists, by bisection over tf.
//!
//! An outer search rather than tf as a decision variable: every probe is an ordinary plan with
//! the ordinary verification, so the answer is a plan that passed it, and the transcription (fixed
//! intervals h = tf/N) stays the paper's. The roadmap and refined path do not depend on tf and
//! are rebuilt identically from the seed at each probe (milliseconds).

use super::pipeline::{deadline_after, plan};
use super::report::{Plan, PlanStatus};
use crate::polyline::path_length;
use crate::roadmap;
use crate::scenario::Scenario;
use serde::Serialize;

/// One probe of the search.
#[derive(Debug, Clone, Serialize)]
pub struct Probe {
    /// The flight time tried, s.
    pub final_time: f64,
    /// What planning at that tf gave.
    pub status: PlanStatus,
    /// The plan's J (null when no solve ran).
    pub objective: Option<f64>,
}

/// Plans at chosen flight times, recording every probe; one per search, so that a time limit
/// counts from the start of the whole search (the weighted search runs on after [`min_time`]'s).
struct Prober<'a> {
    scenario: &'a Scenario,
    seed: u64,
    t0: std::time::Instant,
    probes: Vec<Probe>,
}

impl<'a> Prober<'a> {
    fn new(scenario: &'a Scenario, seed: u64) -> Self {
        Prober { scenario, seed, t0: std::time::Instant::now(), probes: Vec::new() }
    }

    /// Seconds left of the scenario's time limit, if it has one.
    fn remaining(&self) -> Option<f64> {
        self.scenario.settings.time_limit.map(|t| t - self.t0.elapsed().as_secs_f64())
    }

    fn out_of_time(&self) -> bool {
        self.remaining().is_some_and(|r| r <= 0.0)
    }

    /// The plan at flight time `tf` (with what remains of the time limit), and its scenario.
    fn at(&mut self, tf: f64) -> (Plan, Scenario) {
        let mut s = self.scenario.clone();
        s.settings.final_time = tf;
        s.settings.time_limit = self.remaining().map(|r| r.max(1e-3));
        let p = plan(&s, self.seed);
        tracing::info!(final_time = tf, status = ?p.status, "min-time probe");
        self.probes.push(Probe {
            final_time: tf,
            status: p.status,
            objective: p.solver.objective.is_finite().then_some(p.solver.objective),
        });
        (p, s)
    }
}

/// How [`min_time`] searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinTimeOptions {
    /// The bracket's relative width at which a search stops.
    pub rel_tol: f64,
    /// Seconds of flight time one unit of J is worth (J is ~1e-4 on the built-ins, so weights
    /// around 1e4 to 1e5 matter); 0: the fastest verified flight, whatever its effort.
    pub effort_weight: f64,
}

impl Default for MinTimeOptions {
    /// The CLI's `--objective min-time`: a 2 % bracket, no effort weight.
    fn default() -> Self {
        MinTimeOptions { rel_tol: 0.02, effort_weight: 0.0 }
    }
}

/// The fastest verified plan found, the scenario with its tf set to that time, and every probe.
/// Bisection over tf down from the scenario's own; when even that tf gives no verified plan,
/// that plan is returned as it is.
///
/// With an `effort_weight` w > 0 it then trades flight time against control effort: the
/// verified plan minimizing tf + w · J over tf between the fastest verified time and the
/// scenario's tf, by a golden-section search (the score falls with J as tf grows, then rises
/// with tf; each probe is an ordinary verified plan).
///
/// With `time_limit` set, it bounds the whole search: each probe gets what remains, and the
/// search ends with the best verified plan so far when it runs out.
pub fn min_time(scenario: &Scenario, seed: u64, options: &MinTimeOptions) -> (Plan, Scenario, Vec<Probe>) {
    let MinTimeOptions { rel_tol, effort_weight: weight } = *options;
    let mut prober = Prober::new(scenario, seed);
    let (fast, fast_s) = fastest(&mut prober, rel_tol);
    if fast.status != PlanStatus::Success || weight <= 0.0 {
        return (fast, fast_s, prober.probes);
    }
    weighted(prober, fast, fast_s, rel_tol, weight)
}

/// The bisection of [`min_time`] on `prober`.
fn fastest(prober: &mut Prober, rel_tol: f64) -> (Plan, Scenario) {
    let scenario = prober.scenario;
    let (mut best, mut best_s) = prober.at(scenario.settings.final_time);
    if best.status != PlanStatus::Success {
        return (best, best_s);
    }
    // A rest-to-rest flight of length L at most |a| = g tan(tilt_max) takes at least 2 √(L/a).
    let v = &scenario.settings.vehicle;
    // The same roadmap as the probes', within what remains of the time limit (a roadmap of a
    // million nodes takes seconds to build again).
    let set = &scenario.settings;
    let deadline = prober.remaining().and_then(|r| deadline_after(std::time::Instant::now(), r));
    let (_, path) = roadmap::find_path(&scenario.env, &set.roadmap, &set.path_query(), prober.seed, deadline);
    let length = path.map(|r| path_length(&r.refined)).unwrap_or(0.0);
    let a_max = v.gravity * v.tilt_max.tan();
    let mut lo = (2.0 * (length / a_max).sqrt()).min(scenario.settings.final_time);
    let mut hi = scenario.settings.final_time;
    while hi - lo > rel_tol * hi && !prober.out_of_time() {
        let mid = 0.5 * (lo + hi);
        let (p, s) = prober.at(mid);
        if p.status == PlanStatus::Success {
            hi = mid;
            best = p;
            best_s = s;
        } else {
            lo = mid;
        }
    }
    (best, best_s)
}

/// The golden-section search of [`min_time`] with an effort weight, from the fastest verified
/// plan `fast`.
fn weighted(
    mut prober: Prober<'_>,
    fast: Plan,
    fast_s: Scenario,
    rel_tol: f64,
    weight: f64,
) -> (Plan, Scenario, Vec<Probe>) {
    let scenario = prober.scenario;
    let score = |p: &Plan, tf: f64| {
        if p.status == PlanStatus::Success {
            tf + weight * p.solver.objective
        } else {
            f64::INFINITY
        }
    };
    let at = |prober: &mut Prober, tf: f64| {
        let (p, s) = prober.at(tf);
        (score(&p, tf), p, s)
    };
    let mut best = (score(&fast, fast_s.settings.final_time), fast, fast_s);
    let (mut a, mut b) = (best.2.settings.final_time, scenario.settings.final_time);
    const G: f64 = 0.618_033_988_749_895;
    let (mut c, mut d) = (b - G * (b - a), a + G * (b - a));
    let (mut fc, pc, sc) = at(&mut prober, c);
    let (mut fd, pd, sd) = at(&mut prober, d);
    for (f, p, s) in [(fc, pc, sc), (fd, pd, sd)] {
        if f < best.0 {
            best = (f, p, s);
        }
    }
    while b - a > rel_tol * b && !prober.out_of_time() {
        // Keep the bracket around the better interior point and probe its new partner.
        let (f, p, s) = if fc <= fd {
            (b, d, fd) = (d, c, fc);
            c = b - G * (b - a);
            let r = at(&mut prober, c);
            fc = r.0;
            r
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + G * (b - a);
            let r = at(&mut prober, d);
            fd = r.0;
            r
        };
        if f < best.0 {
            best = (f, p, s);
        }
    }
    (best.1, best.2, prober.probes)
}
