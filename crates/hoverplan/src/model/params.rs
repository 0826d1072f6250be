//! Vehicle parameters (the paper's constants as defaults) and integrator settings.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A vehicle or integrator setting that cannot describe a real quadrotor.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A physical constant that must be strictly positive is not.
    #[error("{field} = {value} must be a positive, finite number")]
    NotPositive {
        /// The settings key.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The hover thrust `m g` is outside `[0, thrust_max]`, so the vehicle cannot hover.
    #[error("vehicle cannot hover: hover thrust m*g = {hover:.3} N exceeds thrust_max = {max} N")]
    CannotHover {
        /// `m g` in newtons.
        hover: f64,
        /// The thrust bound in newtons.
        max: f64,
    },
}

/// The quadrotor of the paper's eq. 1: a point mass with first-order attitude and thrust lags.
///
/// Defaults are the paper's constants (section III-A): g = 9.81 m/s², C_D = 0.1 N·s/m,
/// m = 1.826 kg, τ_att = 1.0 s, τ_thr = 0.1 s, T ∈ [0, 4·0.8·g] N and θ, φ ∈ [−0.3, 0.3] rad
/// (the same bounds hold for the commands u_θ, u_φ, u_T).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Gravity in m/s².
    pub gravity: f64,
    /// Linear drag coefficient C_D in N·s/m.
    pub drag: f64,
    /// Mass in kg.
    pub mass: f64,
    /// Attitude time constant τ_att in s.
    pub tau_att: f64,
    /// Thrust time constant τ_thr in s.
    pub tau_thr: f64,
    /// Upper thrust bound in N (the lower bound is 0).
    pub thrust_max: f64,
    /// Bound on |θ|, |φ| and on their commands, in rad.
    pub tilt_max: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            gravity: 9.81,
            drag: 0.1,
            mass: 1.826,
            tau_att: 1.0,
            tau_thr: 0.1,
            thrust_max: 4.0 * 0.8 * 9.81,
            tilt_max: 0.3,
        }
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ModelError::NotPositive { field, value })
    }
}

impl VehicleParams {
    /// Hover thrust `m g`, in N.
    pub fn hover_thrust(&self) -> f64 {
        self.mass * self.gravity
    }

    /// Rejects non-positive or non-finite constants and bounds that leave no hover.
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("vehicle.gravity", self.gravity)?;
        positive("vehicle.mass", self.mass)?;
        positive("vehicle.tau_att", self.tau_att)?;
        positive("vehicle.tau_thr", self.tau_thr)?;
        positive("vehicle.thrust_max", self.thrust_max)?;
        positive("vehicle.tilt_max", self.tilt_max)?;
        if !(self.drag.is_finite() && self.drag >= 0.0) {
            return Err(ModelError::NotPositive { field: "vehicle.drag", value: self.drag });
        }
        if self.hover_thrust() > self.thrust_max {
            return Err(ModelError::CannotHover { hover: self.hover_thrust(), max: self.thrust_max });
        }
        Ok(())
    }

    /// Lower and upper bounds on the 10-state: θ, φ within ±tilt_max, T within [0, thrust_max];
    /// everything else unbounded.
    pub fn state_bounds(&self) -> ([f64; 10], [f64; 10]) {
        let inf = f64::INFINITY;
        let mut lo = [-inf; 10];
        let mut hi = [inf; 10];
        lo[6] = -self.tilt_max;
        hi[6] = self.tilt_max;
        lo[7] = -self.tilt_max;
        hi[7] = self.tilt_max;
        lo[9] = 0.0;
        hi[9] = self.thrust_max;
        (lo, hi)
    }

    /// Lower and upper bounds on the command (u_θ, u_φ, u_T).
    pub fn control_bounds(&self) -> ([f64; 3], [f64; 3]) {
        ([-self.tilt_max, -self.tilt_max, 0.0], [self.tilt_max, self.tilt_max, self.thrust_max])
    }
}

/// How the shooting intervals are integrated.
///
/// The paper's intervals are tf/N ≈ 4 s while τ_thr = 0.1 s. Explicit RK4 on the thrust lag is
/// stable only for h·(1/τ_thr) < 2.785, i.e. h < 0.28 s, and its error on that mode per step is
/// about (h/τ_thr)^5/120. With the default 0.05 s sub-step that is 2.6e-4 relative per step on the
/// fastest mode, and the position error against a 1 ms reference stays far below 1 cm over a whole
/// built-in plan (`tests::rk4_matches_fine_reference`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorSettings {
    /// Longest RK4 sub-step in s; each interval of length h uses ceil(h / max_step) sub-steps.
    pub max_step: f64,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings { max_step: 0.05 }
    }
}

impl IntegratorSettings {
    /// Number of sub-steps for an interval of `h` seconds (at least one).
    pub fn substeps(&self, h: f64) -> usize {
        ((h / self.max_step).ceil() as usize).max(1)
    }

    /// Rejects a non-positive or non-finite step.
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("integrator.max_step", self.max_step)
    }
}
