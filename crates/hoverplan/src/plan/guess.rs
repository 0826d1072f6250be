//! The paper's initial guess: knots spread along the refined path by arc length, at hover.
//! A replaceable function: a dynamically consistent guess can take its place.

use crate::env::Vec3;
use crate::model::{hover_control, hover_state, Control, State, VehicleParams};
use crate::roadmap::{path_length, point_at_arc_length};

/// N hover controls and N + 1 hover knots at arc-length fractions j / N of `path`.
pub fn arc_length_guess(p: &VehicleParams, path: &[Vec3], n: usize) -> (Vec<Control>, Vec<State>) {
    let total = path_length(path);
    let at = |s: f64| point_at_arc_length(path, s).0;
    let states = (0..=n).map(|j| hover_state(p, at(total * j as f64 / n as f64).to_array(), 0.0)).collect();
    (vec![hover_control(p); n], states)
}

/// A dynamically consistent guess: time-parametrize `path` with a minimum-jerk profile
/// s(τ) = L (10τ³ − 15τ⁴ + 6τ⁵) (at rest at both ends, within tf), then shoot forward interval by
/// interval, choosing each interval's command by a few Gauss–Newton steps on the exact
/// sensitivities so the interval ends near the profile's position and velocity. The knots are
/// the rollout's, so every defect but the last interval's is zero from the start.
pub fn tracking_guess(
    p: &VehicleParams,
    path: &[Vec3],
    n: usize,
    tf: f64,
    substeps: usize,
    y0: &State,
) -> (Vec<Control>, Vec<State>) {
    use crate::model::rk4_interval;
    let total = path_length(path);
    let at = |s: f64| point_at_arc_length(path, s.min(total));
    let profile = |t: f64| -> (Vec3, Vec3) {
        let tau = (t / tf).clamp(0.0, 1.0);
        let s = total * (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5));
        let sd = total / tf * (30.0 * tau.powi(2) - 60.0 * tau.powi(3) + 30.0 * tau.powi(4));
        let (pos, dir) = at(s);
        (pos, dir * sd)
    };
    let h = tf / n as f64;
    let (lo, hi) = p.control_bounds();
    let mut states = vec![*y0];
    let mut controls = Vec::with_capacity(n);
    let mut u = hover_control(p);
    for i in 1..=n {
        let (pt, vt) = profile(i as f64 * h);
        let y = *states.last().expect("non-empty");
        // Residual r = (p_end − p*, w (v_end − v*)), minimized over u with damping.
        let w = 2.0;
        for _ in 0..6 {
            let r = rk4_interval(p, &y, &u, h, substeps);
            let e = r.end();
            let j = r.end_jacobian();
            let res: [f64; 6] =
                [e[0] - pt.x, e[1] - pt.y, e[2] - pt.z, w * (e[3] - vt.x), w * (e[4] - vt.y), w * (e[5] - vt.z)];
            let jr = |row: usize, c: usize| if row < 3 { j.du[row][c] } else { w * j.du[row][c] };
            // Normal equations (JᵀJ + μ I) δ = −Jᵀ r on the 3 commands, scaled so tilt and
            // thrust weigh alike.
            let scale = [1.0, 1.0, 10.0];
            let mut a = [[0.0; 3]; 3];
            let mut b = [0.0; 3];
            for r6 in 0..6 {
                for c in 0..3 {
                    b[c] -= jr(r6, c) * scale[c] * res[r6];
                    for d in 0..3 {
                        a[c][d] += jr(r6, c) * scale[c] * jr(r6, d) * scale[d];
                    }
                }
            }
            for (c, row) in a.iter_mut().enumerate() {
                row[c] += 1e-6 + 1e-3 * row[c];
            }
            let Some(delta) = solve3(a, b) else { break };
            for c in 0..3 {
                u[c] = (u[c] + delta[c] * scale[c]).clamp(lo[c], hi[c]);
            }
        }
        let end = *rk4_interval(p, &y, &u, h, substeps).end();
        controls.push(u);
        states.push(end);
    }
    (controls, states)
}

/// Solves a 3 × 3 system by Cramer's rule; `None` when singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 || !d.is_finite() {
        return None;
    }
    Some(std::array::from_fn(|k| {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        det(m) / d
    }))
}
