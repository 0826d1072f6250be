//! Minimum time: the smallest tf for which a verified plan exists, by bisection over tf.
//!
//! An outer search rather than tf as a decision variable: every probe is an ordinary plan with
//! the ordinary verification, so the answer is a plan that passed it, and the transcription (fixed
//! intervals h = tf/N) stays the paper's. The roadmap and refined path do not depend on tf and
//! are rebuilt identically from the seed at each probe (milliseconds).

use super::{plan, Plan, PlanStatus};
use crate::roadmap::{find_path, path_length};
use crate::scenario::Scenario;
use serde::Serialize;

/// One probe of the search.
#[derive(Debug, Clone, Serialize)]
pub struct Probe {
    /// The flight time tried, s.
    pub final_time: f64,
    /// What planning at that tf gave.
    pub status: PlanStatus,
}

/// The fastest verified plan found, the scenario with its tf set to that time, and every probe.
/// `rel_tol` is the bracket's relative width at which the search stops. When even the scenario's
/// own tf gives no verified plan, that plan is returned as it is.
///
/// With `time_limit` set, it bounds the whole search: each probe gets what remains, and the
/// search ends with the best verified plan so far when it runs out.
pub fn min_time(scenario: &Scenario, seed: u64, rel_tol: f64) -> (Plan, Scenario, Vec<Probe>) {
    let t0 = std::time::Instant::now();
    let remaining = || scenario.settings.time_limit.map(|t| t - t0.elapsed().as_secs_f64());
    let mut probes = Vec::new();
    let at = |tf: f64, probes: &mut Vec<Probe>| {
        let mut s = scenario.clone();
        s.settings.final_time = tf;
        s.settings.time_limit = remaining().map(|r| r.max(1e-3));
        let p = plan(&s, seed);
        tracing::info!(final_time = tf, status = ?p.status, "min-time probe");
        probes.push(Probe { final_time: tf, status: p.status });
        (p, s)
    };
    let (mut best, mut best_s) = at(scenario.settings.final_time, &mut probes);
    if best.status != PlanStatus::Success {
        return (best, best_s, probes);
    }
    // A rest-to-rest flight of length L at most |a| = g tan(tilt_max) takes at least 2 √(L/a).
    let v = &scenario.settings.vehicle;
    let length = find_path(scenario, seed).1.map(|r| path_length(&r.refined)).unwrap_or(0.0);
    let a_max = v.gravity * v.tilt_max.tan();
    let mut lo = (2.0 * (length / a_max).sqrt()).min(scenario.settings.final_time);
    let mut hi = scenario.settings.final_time;
    while hi - lo > rel_tol * hi && remaining().is_none_or(|r| r > 0.0) {
        let mid = 0.5 * (lo + hi);
        let (p, s) = at(mid, &mut probes);
        if p.status == PlanStatus::Success {
            hi = mid;
            best = p;
            best_s = s;
        } else {
            lo = mid;
        }
    }
    (best, best_s, probes)
}
