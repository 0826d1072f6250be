//! One axis of eq. 1 linearized about hover, its RK4 maps (Φ, Γ) from an interval's start to
//! its sample points, and the 3 × 3 algebra on them: what the tracking guess's fit (`guess`) and
//! the effort descent (`descent`) are built on.
//!
//! About hover, eq. 1 separates into three copies of one linear system, one per axis:
//! p' = v, v' = k a − (C_D/m) v, a' = (u − a)/τ, where a is the pitch (x), the roll (y) or the
//! thrust's excess over m g (z), k is g or 1/m and τ is τ_att or τ_thr. Its RK4 map is exactly
//! linear in the interval's start state and command.

use crate::model::{late_at, VehicleParams};
use std::time::Instant;

/// Per axis (x, y, z) the linear model's maps from an interval's start to each of the sub-steps
/// `at`, by RK4 steps of `dt`; `None` once `deadline` has passed (an interval can have millions
/// of sub-steps).
pub(super) fn axis_maps(
    p: &VehicleParams,
    dt: f64,
    at: &[usize],
    deadline: Option<Instant>,
) -> Option<Vec<Vec<AxisMap>>> {
    (0..3)
        .map(|axis| {
            let lin = if axis < 2 {
                AxisModel { k: p.gravity, tau: p.tau_att, damping: p.drag / p.mass }
            } else {
                AxisModel { k: 1.0 / p.mass, tau: p.tau_thr, damping: p.drag / p.mass }
            };
            lin.maps_until(dt, at, deadline)
        })
        .collect()
}

/// One axis of eq. 1 linearized about hover: p' = v, v' = k a − damping v, a' = (u − a)/τ.
pub(super) struct AxisModel {
    /// g (x, y) or 1/m (z).
    pub(super) k: f64,
    /// τ_att (x, y) or τ_thr (z), s.
    pub(super) tau: f64,
    /// C_D / m.
    pub(super) damping: f64,
}

/// A linear map s ↦ Φ s + Γ u of one axis's state (p, v, a) under a constant command u.
pub(super) type AxisMap = (M3, [f64; 3]);

impl AxisModel {
    /// d(p, v, a)/dt.
    fn derivative(&self, s: &[f64; 3], u: f64) -> [f64; 3] {
        [s[1], self.k * s[2] - self.damping * s[1], (u - s[2]) / self.tau]
    }

    /// One RK4 step of `dt`: the solver's integrator on the linear model.
    fn rk4(&self, s: &[f64; 3], u: f64, dt: f64) -> [f64; 3] {
        let add = |a: &[f64; 3], b: &[f64; 3], q: f64| -> [f64; 3] { std::array::from_fn(|r| a[r] + q * b[r]) };
        let k1 = self.derivative(s, u);
        let k2 = self.derivative(&add(s, &k1, dt / 2.0), u);
        let k3 = self.derivative(&add(s, &k2, dt / 2.0), u);
        let k4 = self.derivative(&add(s, &k3, dt), u);
        std::array::from_fn(|r| s[r] + dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]))
    }

    /// The maps from an interval's start to each of the sub-steps `at` (ascending), by RK4
    /// steps of `dt` applied to the unit start states and to the unit command.
    #[cfg(test)]
    pub(super) fn maps(&self, dt: f64, at: &[usize]) -> Vec<AxisMap> {
        self.maps_until(dt, at, None).unwrap_or_default()
    }

    /// [`maps`](Self::maps), or `None` once `deadline` has passed.
    pub(super) fn maps_until(&self, dt: f64, at: &[usize], deadline: Option<Instant>) -> Option<Vec<AxisMap>> {
        let mut cols = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0; 3]];
        let mut out = Vec::with_capacity(at.len());
        let mut step = 0;
        for &k in at {
            while step < k {
                if late_at(step, deadline) {
                    return None;
                }
                for (c, col) in cols.iter_mut().enumerate() {
                    *col = self.rk4(col, if c == 3 { 1.0 } else { 0.0 }, dt);
                }
                step += 1;
            }
            out.push((std::array::from_fn(|r| std::array::from_fn(|c| cols[c][r])), cols[3]));
        }
        Some(out)
    }
}

/// Φ s + Γ u.
pub(super) fn apply(phi: &M3, gam: &[f64; 3], s: &[f64; 3], u: f64) -> [f64; 3] {
    let phi_s = mat_vec(phi, s);
    std::array::from_fn(|r| phi_s[r] + gam[r] * u)
}

/// A 3 × 3 matrix, row-major.
pub(super) type M3 = [[f64; 3]; 3];

/// A B.
pub(super) fn mul(a: &M3, b: &M3) -> M3 {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
}

/// Aᵀ B.
pub(super) fn t_mul(a: &M3, b: &M3) -> M3 {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| a[k][r] * b[k][c]).sum()))
}

/// A v.
pub(super) fn mat_vec(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| (0..3).map(|k| a[r][k] * v[k]).sum())
}

/// Aᵀ v.
pub(super) fn t_mat_vec(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| (0..3).map(|k| a[k][r] * v[k]).sum())
}

/// a · b.
pub(super) fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| a[k] * b[k]).sum()
}

/// x with A x = b by Gaussian elimination with partial pivoting; `None` when A is singular (a
/// pivot below 10⁻¹² of A's largest entry).
pub(super) fn solve3(mut a: M3, mut b: [f64; 3]) -> Option<[f64; 3]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        let pivot = a[p][c].abs();
        if pivot.is_nan() || pivot <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..3 {
            let f = a[r][c] / a[c][c];
            for k in c..3 {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        x[r] = (b[r] - (r + 1..3).map(|k| a[r][k] * x[k]).sum::<f64>()) / a[r][r];
    }
    Some(x)
}
