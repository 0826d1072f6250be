//! Initial guesses for the NLP: the paper's hover knots spread along the refined path by arc
//! length, and a dynamically consistent one fitted to the same path in time.

use super::axis::{apply, axis_maps, dot, mat_vec, mul, solve3, t_mat_vec, t_mul, AxisMap, M3};
use super::descent::{descend, Axis, Clearance};
use crate::env::Vec3;
use crate::model::{hover_control, hover_state, Control, State, VehicleParams};
use crate::nlp::transcription::W;
use crate::polyline::{path_length, point_at_arc_length};
use std::time::Instant;

/// N hover controls and N + 1 hover knots at arc-length fractions j / N of `path`.
pub fn arc_length_guess(p: &VehicleParams, path: &[Vec3], n: usize) -> (Vec<Control>, Vec<State>) {
    let total = path_length(path);
    let at = |s: f64| point_at_arc_length(path, s).0;
    let states = (0..=n).map(|j| hover_state(p, at(total * j as f64 / n as f64).to_array(), 0.0)).collect();
    (vec![hover_control(p); n], states)
}

/// Points per interval at which the tracking guess's flown position is fitted to the path: the
/// knots alone leave the curve between them free to cut corners. `bench --initial-guess
/// tracking --seeds 1..10 --threads 1`, mean iterations MAZE / TWOSTOREY (measured while the
/// end conditions were heavily weighted rows, not yet exact): 2 samples 14.4 / 11.4, 4 samples
/// 13.7 / 11.3, 8 samples 14.6 / 11.4.
const FIT_SAMPLES: usize = 4;

/// Points per interval at which the effort descent (`descent`) keeps the flight clear: with 4
/// (the fit's) the chords between them cut corners by up to 5 cm (TWOSTOREY seed 1's guess
/// started 5.1 cm inside d, and took 10 iterations), with 8 by 1.2 cm (7 iterations), with 16
/// by 0.4 mm (8 iterations) in twice the QP rows.
const DESCENT_SAMPLES: usize = 8;

/// Weight of the commands' effort (times J's weights W) against the squared path error in m² at
/// each fitted point. Measured as [`FIT_SAMPLES`]: 10⁻³ gave 13.8 / 11.4 iterations, 10⁻² 13.7 /
/// 11.3, 10⁻¹ 14.1 / 11.8, 1 14.4 / 11.6, 10² 15.2 / 12.0 (CAVE 29–50 at every weight): the
/// fit is insensitive to it; it keeps each stage's command weight positive (the Riccati
/// recursion divides by it).
const FIT_EFFORT: f64 = 1e-2;

/// Intervals over which the tracking guess's time-parametrization accelerates from rest at the
/// start (and decelerates at the end) before and after its constant speed. `bench
/// --initial-guess tracking --seeds 1..100 --threads 2`, mean iterations SIMPLE / MAZE /
/// TWOSTOREY / CAVE: no ramp (constant speed from the first instant) 15.0 / 14.7 / 11.5 / 41.2,
/// two intervals 13.9 / 17.3 / 13.7 / 23.2, three 14.0 / 16.7 / 13.7 / 25.8; 100/100 on all
/// four in each. Without a ramp the fit cannot follow the start, and its first intervals'
/// flight in CAVE's tube runs along the wall.
const RAMP_INTERVALS: usize = 2;

/// Arc length at time t along a path of length `total` flown in tf: constant acceleration over
/// `ramp` s from rest, constant speed, constant deceleration over the last `ramp` s to rest.
fn arc_length_at(t: f64, tf: f64, total: f64, ramp: f64) -> f64 {
    let ramp = ramp.min(tf / 2.0);
    let v = total / (tf - ramp);
    let s = if ramp <= 0.0 {
        v * t
    } else if t <= ramp {
        v * t * t / (2.0 * ramp)
    } else if t >= tf - ramp {
        total - v * (tf - t).powi(2) / (2.0 * ramp)
    } else {
        v * (t - ramp / 2.0)
    };
    s.clamp(0.0, total)
}

/// A dynamically consistent guess: the refined path traversed in tf at constant speed between a
/// start and an end ramp (`RAMP_INTERVALS`), and the N commands whose flight follows it best.
///
/// About hover, eq. 1 separates into three copies of one linear system, one per axis:
/// p' = v, v' = k a − (C_D/m) v, a' = (u − a)/τ, where a is the pitch (x), the roll (y) or the
/// thrust's excess over m g (z), k is g or 1/m and τ is τ_att or τ_thr. Its RK4 map is exactly
/// linear in the interval's start state and command, so each axis is a least-squares problem in
/// its N commands: the flown position at `FIT_SAMPLES` points per interval against the path,
/// plus a small effort term (`FIT_EFFORT`), subject to ending at rest at the goal (three
/// equalities, met exactly through their multiplier in `fit_axis`'s Riccati recursion). The
/// knots are that model's states, so an interval's defect is only eq. 1's nonlinearity; the
/// thrust command is divided by cos θ cos φ so that its vertical part is the fitted one.
/// Commands are clamped to their bounds (the knots follow the clamped commands). With fewer
/// than three intervals (or should the fit fail) it is the paper's guess.
///
/// The paper suggests tracking the path with a closed-loop controller in simulation; an earlier
/// version of this guess did that with a minimum-jerk profile and forward shooting, and it needed
/// far more iterations than the paper's guess (MAZE 47.3 against 26.1): constant 4 s commands
/// cannot follow a profile that rounds a sharp corner at speed, and forward shooting carried
/// every miss into the next interval.
///
/// Made while `deadline` has not passed: when it passes while the linear model's maps are
/// integrated (millions of sub-steps per interval take seconds) it gives the paper's guess, made
/// at once. With `clear`, its commands are then moved by the effort descent (`descent`) clear of
/// `clear`'s mesh (the descent keeps `clear`'s own deadline).
pub(crate) fn tracking_guess(
    p: &VehicleParams,
    path: &[Vec3],
    n: usize,
    tf: f64,
    substeps: usize,
    y0: &State,
    clear: Option<Clearance<'_>>,
    deadline: Option<Instant>,
) -> (Vec<Control>, Vec<State>) {
    if n < 3 {
        // Each axis's end state (position, velocity, attitude or thrust) takes three commands.
        return arc_length_guess(p, path, n);
    }
    let total = path_length(path);
    let h = tf / n as f64;
    let goal = point_at_arc_length(path, total).0.to_array();
    let th = p.hover_thrust();
    let (lo, hi) = p.control_bounds();
    let mut controls = vec![hover_control(p); n];
    let mut knots = vec![*y0; n + 1];
    // The sub-steps at which the fit samples each interval, the last being its end, and the
    // path's point at each (the same for all three axes).
    let substeps = substeps.max(1);
    let at = sample_substeps(substeps, FIT_SAMPLES);
    let targets: Vec<Vec<[f64; 3]>> = (0..n)
        .map(|i| {
            at.iter()
                .map(|&k| {
                    let t = (i as f64 + k as f64 / substeps as f64) * h;
                    point_at_arc_length(path, arc_length_at(t, tf, total, RAMP_INTERVALS as f64 * h)).0.to_array()
                })
                .collect()
        })
        .collect();
    let Some(maps) = axis_maps(p, h / substeps as f64, &at, deadline) else {
        return arc_length_guess(p, path, n);
    };
    let s0s: [[f64; 3]; 3] = std::array::from_fn(|axis| {
        let a0 = if axis < 2 { y0[6 + axis] } else { y0[9] - th };
        [y0[axis], y0[3 + axis], a0]
    });
    let mut fits: [Vec<f64>; 3] = Default::default();
    for axis in 0..3 {
        let reference = |i: usize, j: usize| targets[i][j][axis];
        let Some(u) = fit_axis(&maps[axis], s0s[axis], [goal[axis], 0.0, 0.0], n, reference, FIT_EFFORT * W[axis])
        else {
            return arc_length_guess(p, path, n);
        };
        fits[axis] = u;
    }
    if let Some(clear) = clear {
        let dat = sample_substeps(substeps, DESCENT_SAMPLES);
        let Some(dmaps) = axis_maps(p, h / substeps as f64, &dat, deadline) else {
            return arc_length_guess(p, path, n);
        };
        let axes: [Axis; 3] = std::array::from_fn(|axis| Axis {
            maps: &dmaps[axis],
            s0: s0s[axis],
            end: [goal[axis], 0.0, 0.0],
            bounds: if axis < 2 { (lo[axis], hi[axis]) } else { (lo[2] - th, hi[2] - th) },
            weight: W[axis],
        });
        fits = descend(&clear, &axes, &fits);
    }
    for axis in 0..3 {
        let u = &fits[axis];
        let s0 = s0s[axis];
        // Clamp, then fly the linear model with the clamped commands to place the knots.
        let (phi, gam) = maps[axis].last().expect("at least one sample");
        let offset = if axis < 2 { 0.0 } else { th };
        let mut s = s0;
        for i in 0..n {
            let cmd = if axis < 2 { u[i].clamp(lo[axis], hi[axis]) } else { u[i] };
            s = apply(phi, gam, &s, cmd);
            controls[i][axis] = cmd + offset;
            knots[i + 1][axis] = s[0];
            knots[i + 1][3 + axis] = s[1];
            if axis < 2 {
                knots[i + 1][6 + axis] = s[2];
            } else {
                knots[i + 1][9] = s[2] + offset;
            }
        }
    }
    // The z fit is of the thrust's vertical part: tilt it back, within the thrust bound.
    for i in 0..n {
        let (u, y) = (&mut controls[i], &mut knots[i + 1]);
        u[2] = (u[2] / (u[0].cos() * u[1].cos())).clamp(lo[2], hi[2]);
        y[9] = (y[9] / (y[6].cos() * y[7].cos())).clamp(lo[2], hi[2]);
        y[8] = y0[8];
    }
    (controls, knots)
}

/// The sub-steps at which `samples` points per interval are taken, the last being its end.
fn sample_substeps(substeps: usize, samples: usize) -> Vec<usize> {
    let samples = samples.min(substeps);
    (1..=samples).map(|j| (j * substeps).div_ceil(samples)).collect()
}

/// The N commands of one axis minimizing Σ (p(sample) − reference)² + effort Σ u² subject to
/// the flight ending at `end`; `None` when the end conditions cannot be met (fewer than three
/// intervals) or the result is not finite. `maps[j]` takes an interval's start to its j-th
/// sample (the last to its end); `reference(i, j)` is the path's coordinate there.
///
/// A linear-quadratic problem in the interval start states s_i and commands u_i, solved by a
/// Riccati recursion in O(N): the end conditions s_N = e enter through their multiplier ν as
/// the terminal cost νᵀ s_N, so each cost-to-go is ½ sᵀ P s + (a + B ν)ᵀ s and each command is
/// affine in s and ν; the forward pass gives s_N = σ + Σ ν, and ν solves Σ ν = e − σ. The
/// normal equations of the same least squares are dense in the N commands (every sample depends
/// on all earlier commands): forming them took O(N³), 12 s at N = 1 000, and 80 GB at N = 10⁵.
fn fit_axis(
    maps: &[AxisMap],
    s0: [f64; 3],
    end: [f64; 3],
    n: usize,
    reference: impl Fn(usize, usize) -> f64,
    effort: f64,
) -> Option<Vec<f64>> {
    let last = maps.len() - 1;
    let (phi, gam) = maps[last];
    // Stage i's cost ½ zᵀ H z + hᵀ z in z = (s_i, u_i): H = 2 Σ_j w_j w_jᵀ + 2 effort e_u e_uᵀ,
    // h = −2 Σ_j r_ij w_j, with w_j = (Φ_j row 0, Γ_j row 0) the sample's position map.
    let stage = |i: usize| -> ([[f64; 4]; 4], [f64; 4]) {
        let mut hm = [[0.0; 4]; 4];
        let mut hv = [0.0; 4];
        for (j, (pj, gj)) in maps.iter().enumerate() {
            if i + 1 == n && j == last {
                break; // the end conditions fix the last point
            }
            let w = [pj[0][0], pj[0][1], pj[0][2], gj[0]];
            let r = reference(i, j);
            for a in 0..4 {
                hv[a] -= 2.0 * r * w[a];
                for b in 0..4 {
                    hm[a][b] += 2.0 * w[a] * w[b];
                }
            }
        }
        hm[3][3] += 2.0 * effort;
        (hm, hv)
    };
    // Backward: V_i(s) = ½ sᵀ P s + (a + B ν)ᵀ s; u_i = K s + k + kν ν.
    let mut pm: M3 = [[0.0; 3]; 3];
    let mut av = [0.0; 3];
    let mut bm: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut gains = vec![([0.0; 3], 0.0, [0.0; 3]); n];
    for i in (0..n).rev() {
        let (hm, hv) = stage(i);
        // P Φ and P Γ.
        let (p_phi, p_gam) = (mul(&pm, &phi), mat_vec(&pm, &gam));
        // The stage's Hessian in (s, u) with the cost-to-go: H + (Φ Γ)ᵀ P (Φ Γ).
        let (phi_p_phi, phi_p_gam) = (t_mul(&phi, &p_phi), t_mat_vec(&phi, &p_gam));
        let sss: M3 = std::array::from_fn(|r| std::array::from_fn(|c| hm[r][c] + phi_p_phi[r][c]));
        let ssu: [f64; 3] = std::array::from_fn(|r| hm[r][3] + phi_p_gam[r]);
        let ruu = hm[3][3] + dot(&gam, &p_gam);
        if ruu.is_nan() || ruu <= 0.0 {
            return None;
        }
        // Linear terms: s part hs + Φᵀ(a + Bν), u part hu + Γᵀ(a + Bν).
        let phi_a = t_mat_vec(&phi, &av);
        let ls: [f64; 3] = std::array::from_fn(|r| hv[r] + phi_a[r]);
        let lsb = t_mul(&phi, &bm);
        let lu = hv[3] + dot(&gam, &av);
        let lub = t_mat_vec(&bm, &gam);
        let gain: [f64; 3] = std::array::from_fn(|c| -ssu[c] / ruu);
        gains[i] = (gain, -lu / ruu, std::array::from_fn(|c| -lub[c] / ruu));
        pm = std::array::from_fn(|r| std::array::from_fn(|c| sss[r][c] - ssu[r] * ssu[c] / ruu));
        av = std::array::from_fn(|r| ls[r] - ssu[r] * lu / ruu);
        bm = std::array::from_fn(|r| std::array::from_fn(|c| lsb[r][c] - ssu[r] * lub[c] / ruu));
    }
    // Forward: s_i = σ + Σ ν.
    let mut sigma = s0;
    let mut sig_nu: M3 = [[0.0; 3]; 3];
    for &(gain, k0, knu) in &gains {
        let u0 = k0 + dot(&gain, &sigma);
        let gain_sig = t_mat_vec(&sig_nu, &gain);
        let unu: [f64; 3] = std::array::from_fn(|c| knu[c] + gain_sig[c]);
        sigma = apply(&phi, &gam, &sigma, u0);
        let phi_sig = mul(&phi, &sig_nu);
        sig_nu = std::array::from_fn(|r| std::array::from_fn(|c| phi_sig[r][c] + gam[r] * unu[c]));
    }
    let nu = solve3(sig_nu, std::array::from_fn(|r| end[r] - sigma[r]))?;
    let mut s = s0;
    let mut u = Vec::with_capacity(n);
    for &(gain, k0, knu) in &gains {
        let ui = k0 + (0..3).map(|c| gain[c] * s[c] + knu[c] * nu[c]).sum::<f64>();
        s = apply(&phi, &gam, &s, ui);
        u.push(ui);
    }
    u.iter().all(|v| v.is_finite()).then_some(u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{position, rk4_states};
    use crate::plan::axis::AxisModel;

    /// Largest position defect of a guess under eq. 1: knot i against the flight from knot i − 1
    /// with command i.
    fn worst_defect(p: &VehicleParams, (u, y): &(Vec<Control>, Vec<State>), h: f64, substeps: usize) -> f64 {
        (1..y.len())
            .map(|i| {
                let end = *rk4_states(p, &y[i - 1], &u[i - 1], h, substeps).last().unwrap();
                (position(&end) - position(&y[i])).length()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_tracking_guess_nearly_flies_and_ends_in_a_hover_at_the_goal() {
        let p = VehicleParams::default();
        let path = [Vec3::new(1.0, 1.0, 1.0), Vec3::new(9.0, 1.0, 1.0), Vec3::new(9.0, 7.0, 2.0)];
        let (n, tf, substeps) = (10, 40.0, 80);
        let y0 = hover_state(&p, path[0].to_array(), 0.0);
        let tracking = tracking_guess(&p, &path, n, tf, substeps, &y0, None, None);
        let paper = arc_length_guess(&p, &path, n);
        let (dt, dp) =
            (worst_defect(&p, &tracking, tf / n as f64, substeps), worst_defect(&p, &paper, tf / n as f64, substeps));
        assert!(dt < 0.05 * dp, "tracking guess defect {dt} m against the paper guess's {dp} m");
        let (u, y) = &tracking;
        let last = y[n];
        let goal = hover_state(&p, path[2].to_array(), 0.0);
        for k in 0..10 {
            assert!((last[k] - goal[k]).abs() < 1e-6, "end state {k}: {} vs {}", last[k], goal[k]);
        }
        let (lo, hi) = p.control_bounds();
        assert!(u.iter().all(|c| (0..3).all(|k| (lo[k]..=hi[k]).contains(&c[k]))));
        // It follows the path: every knot within 0.3 m of it (the paper's knots lie on it).
        for k in y {
            let q = position(k);
            let d = path
                .windows(2)
                .map(|w| crate::env::geometry::distance_to_segment(q, w[0], w[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 0.3, "knot {q:?} is {d} m from the path");
        }
    }

    #[test]
    fn the_time_parametrization_starts_and_ends_at_rest_and_covers_the_path() {
        let (tf, total) = (40.0, 12.0);
        for ramp in [0.0, 8.0, 20.0, 30.0] {
            let s = |t: f64| arc_length_at(t, tf, total, ramp);
            assert_eq!(s(0.0), 0.0);
            assert!((s(tf) - total).abs() < 1e-12, "ramp {ramp}: ends at {}", s(tf));
            let dt = 1e-4;
            let mut last_speed = if ramp > 0.0 { 0.0 } else { total / tf };
            for k in 1..400 {
                let t = k as f64 * tf / 400.0;
                let speed = (s(t + dt) - s(t - dt)) / (2.0 * dt);
                assert!(speed >= 0.0 && (speed - last_speed).abs() < 0.05, "ramp {ramp}: speed jumps at {t}");
                last_speed = speed;
            }
            if ramp > 0.0 {
                assert!((s(dt) - s(0.0)) / dt < 1e-3, "ramp {ramp}: starts at rest");
            }
        }
    }

    #[test]
    fn too_few_intervals_to_end_at_rest_give_the_papers_guess() {
        let p = VehicleParams::default();
        let path = [Vec3::new(0.0, 0.0, 1.0), Vec3::new(3.0, 0.0, 1.0)];
        let y0 = hover_state(&p, path[0].to_array(), 0.0);
        for n in 1..=2 {
            assert_eq!(
                tracking_guess(&p, &path, n, 8.0, 40, &y0, None, None),
                arc_length_guess(&p, &path, n),
                "N = {n}"
            );
        }
        let (_, y) = tracking_guess(&p, &path, 3, 12.0, 40, &y0, None, None);
        assert!((y[3][0] - 3.0).abs() < 1e-6, "three intervals end at the goal: {:?}", y[3]);
    }

    /// The same least squares by its dense normal equations (the fit before the Riccati
    /// recursion), as the reference.
    fn dense_fit(
        maps: &[AxisMap],
        s0: [f64; 3],
        end: [f64; 3],
        n: usize,
        reference: impl Fn(usize, usize) -> f64,
        effort: f64,
    ) -> Option<Vec<f64>> {
        // The state at the start of interval i as base + Σ_c sens[c] u_c.
        let mut base = s0;
        let mut sens = vec![[0.0; 3]; n];
        let mut normal = vec![0.0; n * n];
        let mut rhs = vec![0.0; n];
        let last = maps.len() - 1;
        for i in 0..n {
            for (j, (phi, gam)) in maps.iter().enumerate() {
                if i + 1 == n && j == last {
                    break; // the end conditions fix the last point
                }
                let row: Vec<f64> = (0..n)
                    .map(|c| (0..3).map(|r| phi[0][r] * sens[c][r]).sum::<f64>() + if c == i { gam[0] } else { 0.0 })
                    .collect();
                let target = reference(i, j) - (0..3).map(|r| phi[0][r] * base[r]).sum::<f64>();
                for (a, &ra) in row.iter().enumerate().filter(|(_, r)| **r != 0.0) {
                    rhs[a] += ra * target;
                    for (b, &rb) in row.iter().enumerate() {
                        normal[a * n + b] += ra * rb;
                    }
                }
            }
            let (phi, gam) = &maps[last];
            base = apply(phi, &[0.0; 3], &base, 0.0);
            for (c, sc) in sens.iter_mut().enumerate() {
                *sc = apply(phi, gam, sc, if c == i { 1.0 } else { 0.0 });
            }
        }
        for a in 0..n {
            normal[a * n + a] += effort;
        }
        let l = cholesky(normal, n)?;
        let z = cholesky_solve(&l, rhs, n);
        // X = M⁻¹ Cᵀ, column r for end row r (C's row r is sens[·][r]).
        let x: Vec<Vec<f64>> = (0..3).map(|r| cholesky_solve(&l, sens.iter().map(|sc| sc[r]).collect(), n)).collect();
        let dot = |r: usize, v: &[f64]| sens.iter().zip(v).map(|(sc, vi)| sc[r] * vi).sum::<f64>();
        let schur: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |q| (r, q))).map(|(r, q)| dot(r, &x[q])).collect();
        let resid: Vec<f64> = (0..3).map(|r| dot(r, &z) - (end[r] - base[r])).collect();
        let ls = cholesky(schur, 3)?;
        let nu = cholesky_solve(&ls, resid, 3);
        let u: Vec<f64> = (0..n).map(|c| z[c] - (0..3).map(|r| x[r][c] * nu[r]).sum::<f64>()).collect();
        u.iter().all(|v| v.is_finite()).then_some(u)
    }

    /// The lower Cholesky factor (row-major n × n) of a symmetric positive definite `a`; `None`
    /// when a pivot is not positive.
    fn cholesky(mut a: Vec<f64>, n: usize) -> Option<Vec<f64>> {
        for j in 0..n {
            let mut d = a[j * n + j];
            for k in 0..j {
                d -= a[j * n + k] * a[j * n + k];
            }
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let d = d.sqrt();
            a[j * n + j] = d;
            for i in j + 1..n {
                let mut v = a[i * n + j];
                for k in 0..j {
                    v -= a[i * n + k] * a[j * n + k];
                }
                a[i * n + j] = v / d;
            }
        }
        Some(a)
    }

    /// Solves L Lᵀ x = b for the factor of [`cholesky`].
    fn cholesky_solve(l: &[f64], mut b: Vec<f64>, n: usize) -> Vec<f64> {
        for i in 0..n {
            for k in 0..i {
                b[i] -= l[i * n + k] * b[k];
            }
            b[i] /= l[i * n + i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                b[i] -= l[k * n + i] * b[k];
            }
            b[i] /= l[i * n + i];
        }
        b
    }

    #[test]
    fn the_riccati_fit_is_the_least_squares_fit() {
        let p = VehicleParams::default();
        let axes = [
            AxisModel { k: p.gravity, tau: p.tau_att, damping: p.drag / p.mass },
            AxisModel { k: 1.0 / p.mass, tau: p.tau_thr, damping: p.drag / p.mass },
        ];
        for (m, lin) in axes.iter().enumerate() {
            for n in [3, 4, 7, 10, 22, 40] {
                let (h, substeps) = (3.0, 60);
                let maps = lin.maps(h / substeps as f64, &[15, 30, 45, 60]);
                let reference = |i: usize, j: usize| (0.3 * (i as f64 + 0.25 * j as f64)).sin() * 4.0 + m as f64;
                let (s0, end) = ([0.5, -0.2, 0.01], [2.0, 0.0, 0.0]);
                let fast = fit_axis(&maps, s0, end, n, reference, 1e-2).expect("a fit");
                let dense = dense_fit(&maps, s0, end, n, reference, 1e-2).expect("a fit");
                let scale = dense.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for (a, b) in fast.iter().zip(&dense) {
                    assert!((a - b).abs() <= 1e-8 * scale, "axis {m}, N = {n}: {a} vs {b}");
                }
            }
        }
    }
}
