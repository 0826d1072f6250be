//! Independent verification of a plan: re-simulate its controls from the start hover with a fine
//! fixed-step integrator (1 ms, not the solver's sub-steps), check the whole flown curve against
//! the mesh with exact segment clearance between consecutive states, the state and control
//! bounds, and the end hover at the goal.

mod hold;
mod plan_file;

pub use plan_file::{PlanFile, PlanFileError, PlanRoadmap, PlanScenario, STATE_TOLERANCE, TIME_TOLERANCE};

use crate::env::{Environment, Vec3};
use crate::model::{late_at, position, rk4_step, speed, Control, State, VehicleParams};
use serde::Serialize;
use std::time::Instant;

pub(crate) use hold::hover_tolerances;
pub use hold::{hold_drift, hold_keeps_clear};

/// Integration step of the verifier, s.
pub const VERIFY_DT: f64 = 1e-3;
/// End position tolerance, m.
pub const END_POS_TOL: f64 = 0.02;
/// End speed tolerance, m/s.
pub const END_VEL_TOL: f64 = 0.02;

/// What the verifier found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyReport {
    /// Smallest distance of the flown curve to the mesh, m.
    pub min_clearance: f64,
    /// When it occurs, s.
    pub min_clearance_time: f64,
    /// Where it occurs.
    pub min_clearance_at: [f64; 3],
    /// Largest violation of a state or control bound (0 when all hold).
    pub worst_bound_violation: f64,
    /// Which bound, e.g. "theta at t = 3.200 s".
    pub worst_bound: Option<String>,
    /// Length of the flown path, m.
    pub flown_length: f64,
    /// Distance of the end position from the goal, m.
    pub end_position_error: f64,
    /// End speed, m/s.
    pub end_speed: f64,
    /// Required clearance, m.
    pub d_min: f64,
    /// Hover commands held after the end (as a vehicle does once its plan runs out) keep d_min
    /// while whatever speed, tilt and thrust error the end has drifts it ([`hold_keeps_clear`]).
    pub hold_clear: bool,
    /// Every check passed.
    pub safe: bool,
}

/// Re-simulates piecewise-constant controls (each held for `h` seconds) from `y0` with 1 ms RK4
/// steps; returns the states at every millisecond, `y0` first.
pub fn dense_rollout(p: &VehicleParams, y0: &State, controls: &[Control], h: f64) -> Vec<State> {
    // Never `None` without a deadline.
    dense_rollout_until(p, y0, controls, h, None).unwrap_or_default()
}

/// [`dense_rollout`], or `None` once `deadline` has passed.
pub(crate) fn dense_rollout_until(
    p: &VehicleParams,
    y0: &State,
    controls: &[Control],
    h: f64,
    deadline: Option<Instant>,
) -> Option<Vec<State>> {
    let steps = (h / VERIFY_DT).round().max(1.0) as usize;
    let dt = h / steps as f64;
    let mut out = Vec::with_capacity(controls.len() * steps + 1);
    out.push(*y0);
    let mut y = *y0;
    for u in controls {
        for k in 0..steps {
            if late_at(k, deadline) {
                return None;
            }
            y = rk4_step(p, &y, u, dt);
            out.push(y);
        }
    }
    Some(out)
}

/// Segments per chunk of the verifier's screen.
const CHUNK: usize = 64;

/// The exact minimum over the segments of the polyline `pts` of the segment–mesh distance, and
/// the index of the segment attaining it.
///
/// The polyline is cut into chunks of 64 segments. A chunk's chord distance minus the largest
/// deviation of its points from the chord bounds all its segments from below (every point of a
/// segment is within that deviation of the chord), so a chunk whose chord is farther than the
/// best distance so far plus its deviation cannot hold the minimum and is skipped with one
/// bounded query; only the others are checked segment by segment.
pub fn polyline_clearance(env: &Environment, pts: &[Vec3]) -> (f64, usize) {
    // Never `None` without a deadline.
    polyline_clearance_until(env, pts, None).unwrap_or((f64::NAN, 0))
}

/// [`polyline_clearance`], or `None` once `deadline` has passed.
pub(crate) fn polyline_clearance_until(
    env: &Environment,
    pts: &[Vec3],
    deadline: Option<Instant>,
) -> Option<(f64, usize)> {
    if pts.len() < 2 {
        return Some((pts.first().map(|p| env.point_clearance(*p)).unwrap_or(f64::INFINITY), 0));
    }
    let segs = pts.len() - 1;
    // Chunks by increasing clearance of their first point; that clearance bounds the answer.
    let mut chunks: Vec<(f64, usize, usize)> = Vec::with_capacity(segs.div_ceil(CHUNK));
    for a in (0..segs).step_by(CHUNK) {
        if late_at(a / CHUNK, deadline) {
            return None;
        }
        chunks.push((env.point_clearance(pts[a]), a, (a + CHUNK).min(segs)));
    }
    chunks.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut best = (chunks[0].0, chunks[0].1);
    for (j, &(_, a, b)) in chunks.iter().enumerate() {
        if late_at(j, deadline) {
            return None;
        }
        let dev = pts[a + 1..b]
            .iter()
            .map(|p| crate::env::geometry::distance_to_segment(*p, pts[a], pts[b]))
            .fold(0.0f64, f64::max);
        match env.segment_clearance_within(pts[a], pts[b], best.0 + dev) {
            Some(c) if c.distance - dev < best.0 => {}
            _ => continue,
        }
        for k in a..b {
            if let Some(c) = env.segment_clearance_within(pts[k], pts[k + 1], best.0) {
                if c.distance < best.0 || (c.distance == best.0 && k < best.1) {
                    best = (c.distance, k);
                }
            }
        }
    }
    Some(best)
}

/// Verifies controls held for `h` seconds each from `y0`, against `goal` and `d_min`.
pub fn verify(
    env: &Environment,
    p: &VehicleParams,
    y0: &State,
    controls: &[Control],
    h: f64,
    goal: [f64; 3],
    d_min: f64,
) -> (VerifyReport, Vec<State>) {
    match verify_until(env, p, y0, controls, h, goal, d_min, None) {
        Some(r) => r,
        None => unreachable!("no deadline"),
    }
}

/// [`verify`], or `None` once `deadline` has passed (the rollout of a long flight and its
/// clearance take seconds).
pub(crate) fn verify_until(
    env: &Environment,
    p: &VehicleParams,
    y0: &State,
    controls: &[Control],
    h: f64,
    goal: [f64; 3],
    d_min: f64,
    deadline: Option<Instant>,
) -> Option<(VerifyReport, Vec<State>)> {
    let states = dense_rollout_until(p, y0, controls, h, deadline)?;
    let steps = (states.len() - 1) / controls.len().max(1);
    let pts: Vec<Vec3> = states.iter().map(position).collect();
    let (min_clearance, k) = polyline_clearance_until(env, &pts, deadline)?;
    let dt = h / steps.max(1) as f64;
    let (slo, shi) = p.state_bounds();
    let (ulo, uhi) = p.control_bounds();
    let names = ["x", "y", "z", "vx", "vy", "vz", "theta", "phi", "psi", "T"];
    // Worst bound violation, and what it was (formatted only when it is the worst so far).
    let mut worst: (f64, Option<String>) = (0.0, None);
    let mut note = |v: f64, what: &dyn Fn() -> String| {
        if v > worst.0 || (v.is_nan() && worst.0.is_finite()) {
            worst = (if v.is_nan() { f64::INFINITY } else { v }, Some(what()));
        }
    };
    for (i, s) in states.iter().enumerate() {
        for r in 0..10 {
            let v = (slo[r] - s[r]).max(s[r] - shi[r]);
            note(v, &|| format!("{} = {} at t = {:.3} s", names[r], s[r], i as f64 * dt));
        }
    }
    let unames = ["u_theta", "u_phi", "u_T"];
    for (i, u) in controls.iter().enumerate() {
        for r in 0..3 {
            let v = (ulo[r] - u[r]).max(u[r] - uhi[r]);
            note(v, &|| format!("{} = {} in interval {}", unames[r], u[r], i + 1));
        }
    }
    let end = states.last().expect("non-empty");
    let end_position_error = (position(end) - Vec3::from(goal)).length();
    let end_speed = speed(end);
    let finite = states.iter().all(|s| s.iter().all(|v| v.is_finite()));
    let hold_clear = finite && hold_keeps_clear(env, p, end, d_min);
    let safe = min_clearance >= d_min
        && worst.0 <= 1e-9
        && end_position_error <= END_POS_TOL
        && end_speed <= END_VEL_TOL
        && finite
        && hold_clear;
    let report = VerifyReport {
        min_clearance,
        min_clearance_time: k as f64 * dt,
        min_clearance_at: pts[k].to_array(),
        flown_length: pts.windows(2).map(|w| (w[1] - w[0]).length()).sum(),
        worst_bound_violation: worst.0,
        worst_bound: worst.1,
        end_position_error,
        end_speed,
        d_min,
        hold_clear,
        safe,
    };
    Some((report, states))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_scenario_budget_knows_the_verifiers_step() {
        assert_eq!(crate::budget::ROLLOUT_DT, super::VERIFY_DT);
    }
}
