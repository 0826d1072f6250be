//! The hold after a plan: once its commands run out the vehicle holds hover commands (in
//! receding-horizon flight, for as long as replans fail), and whatever speed, tilt and thrust
//! error its end still has carry it on under the drag. A plan is safe only if that drift keeps
//! d_min too.

use crate::env::geometry::distance_to_segment;
use crate::env::Environment;
use crate::model::{hover_control, position, rk4_states, State, VehicleParams};
use crate::verify::END_VEL_TOL;

/// How far the vehicle can drift from a plan's end state `end` while it holds hover commands
/// (as it does until a replan is accepted, for as long as they fail), m: a bound on the whole
/// drift, not only where it settles. A plan within the verifier's end tolerances can still end
/// at 2 cm/s, and the drag alone (time constant m / C_D, 18 s for the paper's vehicle) lets that
/// carry it 0.37 m: TWOSTOREY seed 2 with two SQP iterations per replan climbed from such an
/// end to 0.20 m under the ceiling (d_min 0.4) while ten replans failed.
///
/// Per axis the speed obeys v' = a − v / τ_v with τ_v = m / C_D, so the distance flown is at
/// most τ_v (|v₀| + ∫|a|): the tilt decays with τ_att and pushes sideways with at most
/// T θ₀ e^(−t/τ_att) / m; the thrust error decays with τ_thr, and with the tilt's cosine loss
/// lifts or sinks by at most |ΔT₀| e^(−t/τ_thr) / m + g (θ₀² + φ₀²) e^(−2t/τ_att) / 2.
pub fn hold_drift(p: &VehicleParams, end: &State) -> f64 {
    let m = p.mass;
    let thrust = end[9].abs().max(p.hover_thrust());
    let (theta, phi) = (end[6].abs(), end[7].abs());
    let push = [thrust * theta * p.tau_att / m, thrust * phi * p.tau_att / m];
    let lift =
        (end[9] - p.hover_thrust()).abs() * p.tau_thr / m + p.gravity * (theta * theta + phi * phi) * p.tau_att / 4.0;
    let scale = [end[3].abs() + push[0], end[4].abs() + push[1], end[5].abs() + lift];
    let s = scale.iter().map(|v| v * v).sum::<f64>().sqrt();
    if s == 0.0 {
        return 0.0;
    }
    if p.drag > 0.0 {
        m / p.drag * s
    } else {
        f64::INFINITY // without drag any speed left carries on
    }
}

/// Does the vehicle keep `d_min` from the mesh while it holds hover commands from `end`, for
/// as long as it holds them? Cheaply when the end's clearance exceeds d_min by the whole
/// [`hold_drift`] (a bound in every direction); otherwise by flying the hold for
/// `HOLD_CHECK` drag time constants in one-second pieces, each checked as its chord with the
/// arc's deviation from it as margin, and bounding what drift remains after that the same way.
pub fn hold_keeps_clear(env: &Environment, p: &VehicleParams, end: &State, d_min: f64) -> bool {
    let clearance = env.point_clearance(position(end));
    if clearance >= d_min + hold_drift(p, end) {
        return true;
    }
    if clearance < d_min || p.drag <= 0.0 {
        return false;
    }
    let seconds = (HOLD_CHECK * p.mass / p.drag).ceil().min(1e4) as usize;
    let u = hover_control(p);
    let mut y = *end;
    for _ in 0..seconds {
        let states = rk4_states(p, &y, &u, 1.0, HOLD_SUBSTEPS);
        let next = *states.last().expect("non-empty");
        let (a, b) = (position(&y), position(&next));
        let deviation = states.iter().map(|s| distance_to_segment(position(s), a, b)).fold(0.0, f64::max);
        if env.segment_clearance(a, b).distance + HOLD_SLACK < d_min + 2.0 * deviation {
            return false;
        }
        y = next;
    }
    env.point_clearance(position(&y)) >= d_min + hold_drift(p, &y)
}

/// The largest tilt (rad) and thrust error (N) whose lag adds at most the verifier's end speed
/// tolerance: the attitude and thrust lag their commands (τ_att, τ_thr), so a tilt θ adds about
/// g θ τ_att of speed and a thrust error ΔT about ΔT τ_thr / m (`plan::fly`'s hover check).
pub(crate) fn hover_tolerances(p: &VehicleParams) -> (f64, f64) {
    (END_VEL_TOL / (p.gravity * p.tau_att), END_VEL_TOL * p.mass / p.tau_thr)
}

/// How many drag time constants [`hold_keeps_clear`] flies the hold for before bounding the
/// rest: after five, e⁻⁵ (under 1 %) of the drift is left.
const HOLD_CHECK: f64 = 5.0;

/// How far a flown hold may come inside d_min, m: a nanometre, so that an end exactly at d_min
/// (the verifier accepts it) whose drift is a rounding error still holds.
const HOLD_SLACK: f64 = 1e-9;

/// RK4 steps per second of the flown hold in [`hold_keeps_clear`].
const HOLD_SUBSTEPS: usize = 20;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::TriangleSoup;
    use crate::model::hover_state;

    /// One large triangle in the plane z = 0.
    fn floor() -> Environment {
        let soup = TriangleSoup {
            vertices: vec![[-100.0, -100.0, 0.0], [100.0, -100.0, 0.0], [0.0, 100.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        Environment::from_soup(&soup, std::path::Path::new("floor")).unwrap()
    }

    /// The drift bound holds for ends within and beyond the hover tolerances: hover commands
    /// from each end, flown for ten drag time constants, never take the vehicle farther from
    /// where the plan ended than `hold_drift`; and a bare speed's bound is its exact coast.
    #[test]
    fn held_hover_commands_drift_no_farther_than_the_bound() {
        use rand::{Rng, SeedableRng};
        let p = VehicleParams::default();
        let hover = hover_state(&p, [0.0, 0.0, 2.0], 0.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (tilt, thrust) = hover_tolerances(&p);
        let tau_v = p.mass / p.drag;
        for trial in 0..40 {
            let scale = if trial < 20 { 1.0 } else { 20.0 };
            let mut y = hover;
            for k in 3..6 {
                y[k] = rng.random_range(-END_VEL_TOL..END_VEL_TOL) * scale;
            }
            y[6] = rng.random_range(-tilt..tilt) * scale;
            y[7] = rng.random_range(-tilt..tilt) * scale;
            y[9] = p.hover_thrust() + rng.random_range(-thrust..thrust) * scale;
            let bound = hold_drift(&p, &y);
            let states = rk4_states(&p, &y, &hover_control(&p), 10.0 * tau_v, 20_000);
            let far = states.iter().map(|s| (position(s) - position(&y)).length()).fold(0.0, f64::max);
            assert!(far <= bound, "trial {trial}: drifted {far} m, bound {bound} m");
        }
        let mut y = hover;
        y[5] = 0.02;
        let coast = 0.02 * tau_v * (1.0 - (-10.0f64).exp());
        let flown = position(rk4_states(&p, &y, &hover_control(&p), 10.0 * tau_v, 20_000).last().unwrap()).z - 2.0;
        assert!(
            (flown - coast).abs() < 1e-4 && (hold_drift(&p, &y) - 0.02 * tau_v).abs() < 1e-12,
            "{flown} vs {coast}"
        );
        assert_eq!(hold_drift(&p, &hover), 0.0);
    }

    /// A floor (z = 0) and a hover 0.45 m above it, d_min 0.4: sinking at 1 cm/s the hold would
    /// coast 0.18 m and is refused; sliding along the floor at the same speed it keeps its
    /// height, which the worst-direction bound alone cannot tell, and flying the hold accepts it;
    /// climbing away it is accepted too.
    #[test]
    fn a_hold_is_clear_when_its_drift_keeps_d_min_whichever_way_it_goes() {
        let env = floor();
        let p = VehicleParams::default();
        let hover = hover_state(&p, [0.0, 0.0, 0.45], 0.0);
        assert!(hold_keeps_clear(&env, &p, &hover, 0.4));
        let with_velocity = |v: [f64; 3]| {
            let mut y = hover;
            y[3..6].copy_from_slice(&v);
            y
        };
        let (sink, slide, climb) =
            (with_velocity([0.0, 0.0, -0.01]), with_velocity([0.01, 0.0, 0.0]), with_velocity([0.0, 0.0, 0.01]));
        for y in [&sink, &slide] {
            assert!(0.45 < 0.4 + hold_drift(&p, y), "the bound alone would refuse it");
        }
        assert!(!hold_keeps_clear(&env, &p, &sink, 0.4));
        assert!(hold_keeps_clear(&env, &p, &slide, 0.4));
        assert!(hold_keeps_clear(&env, &p, &climb, 0.4));
        // Already inside d_min: refused whatever the drift.
        assert!(!hold_keeps_clear(&env, &p, &hover_state(&p, [0.0, 0.0, 0.39], 0.0), 0.4));
    }

    /// Through the verifier: one second a little under the hover thrust from a hover 0.45 m over
    /// a floor ends sinking at about 1 cm/s, within the end tolerances, with the whole flown
    /// curve above d_min = 0.4; held, the sink would carry it under d_min, so the plan is not
    /// safe. The same second a little over the hover thrust climbs away and is.
    #[test]
    fn a_plan_is_safe_only_if_the_hover_held_after_it_keeps_d_min() {
        use crate::verify::{dense_rollout, verify, END_POS_TOL};
        let env = floor();
        let p = VehicleParams::default();
        let y0 = hover_state(&p, [0.0, 0.0, 0.45], 0.0);
        for (dt, safe) in [(-0.02, false), (0.02, true)] {
            let mut u = hover_control(&p);
            u[2] += dt;
            let end = *dense_rollout(&p, &y0, &[u], 1.0).last().unwrap();
            let goal = position(&end).to_array();
            let (rep, _) = verify(&env, &p, &y0, &[u], 1.0, goal, 0.4);
            assert!(rep.min_clearance >= 0.4 && rep.end_position_error <= END_POS_TOL, "{rep:?}");
            assert!(rep.end_speed > 0.005 && rep.end_speed <= END_VEL_TOL, "end speed {}", rep.end_speed);
            assert_eq!((rep.hold_clear, rep.safe), (safe, safe), "thrust {dt:+} N: {rep:?}");
        }
    }
}
