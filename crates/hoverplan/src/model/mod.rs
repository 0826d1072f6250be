//! The vehicle model of the paper (eq. 1, with the attitude rows' sign corrected), its hover trim,
//! and an RK4 integrator that carries exact forward sensitivities.
//!
//! The NLP needs the discrete map `y_i = Φ(y_{i-1}, u_i)` and its Jacobians; the flown-curve
//! collision constraints need the intermediate sub-step states too, so the integrator returns them
//! with their Jacobians as well.

mod dynamics;
mod params;
mod rk4;

pub use dynamics::{derivative, derivative_jacobians, hover_control, hover_state, position, speed, Control, State};
pub use dynamics::{NU, NY};
pub use params::{IntegratorSettings, ModelError, VehicleParams};
pub(crate) use rk4::late_at;
pub(crate) use rk4::CURVED;
pub use rk4::{rk4_adjoint, rk4_curvature, rk4_curvature_along, rk4_interval, rk4_states, rk4_step, Jac, Rollout};
pub(crate) use rk4::{rk4_interval_until, rk4_states_until};
