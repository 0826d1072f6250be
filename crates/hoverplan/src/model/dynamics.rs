//! Eq. 1 of the paper: the continuous-time vehicle model `ẏ = f(y, u)` and its Jacobians.
//!
//! The paper prints the attitude rows as (θ − u_θ)/τ_att, which is unstable; the first-order
//! tracking the text describes is (u_θ − θ)/τ_att, the same form as the thrust row. We follow that.

use super::VehicleParams;

/// Number of states: (x, y, z, v_x, v_y, v_z, θ, φ, ψ, T).
pub const NY: usize = 10;
/// Number of controls: (u_θ, u_φ, u_T).
pub const NU: usize = 3;

/// The 10-state (x, y, z, v_x, v_y, v_z, θ pitch, φ roll, ψ yaw, T thrust).
pub type State = [f64; NY];
/// The command (u_θ, u_φ, u_T).
pub type Control = [f64; NU];

/// `f(y, u)` of eq. 1 (attitude sign corrected).
pub fn derivative(p: &VehicleParams, y: &State, u: &Control) -> State {
    derivative_at(p, y, u, &Attitude::of(y))
}

/// sin and cos of pitch and roll: the only transcendental part of eq. 1, shared by f and its
/// linearization at the same state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Attitude {
    pub st: f64,
    pub ct: f64,
    pub sp: f64,
    pub cp: f64,
}

impl Attitude {
    pub(crate) fn of(y: &State) -> Self {
        let (st, ct) = y[6].sin_cos();
        let (sp, cp) = y[7].sin_cos();
        Attitude { st, ct, sp, cp }
    }
}

/// [`derivative`] with the attitude's sines and cosines given.
pub(crate) fn derivative_at(p: &VehicleParams, y: &State, u: &Control, a: &Attitude) -> State {
    let Attitude { st, ct, sp, cp } = *a;
    let t = y[9];
    let m = p.mass;
    [
        y[3],
        y[4],
        y[5],
        (t * st - p.drag * y[3]) / m,
        (t * sp - p.drag * y[4]) / m,
        (t * cp * ct - p.drag * y[5] - m * p.gravity) / m,
        (u[0] - y[6]) / p.tau_att,
        (u[1] - y[7]) / p.tau_att,
        0.0,
        (u[2] - t) / p.tau_thr,
    ]
}

/// The Jacobians ∂f/∂y (10×10, row-major) and ∂f/∂u (10×3) at (y, u).
pub fn derivative_jacobians(p: &VehicleParams, y: &State) -> ([[f64; NY]; NY], [[f64; NU]; NY]) {
    let Attitude { st, ct, sp, cp } = Attitude::of(y);
    let t = y[9];
    let m = p.mass;
    let mut a = [[0.0; NY]; NY];
    let mut b = [[0.0; NU]; NY];
    a[0][3] = 1.0;
    a[1][4] = 1.0;
    a[2][5] = 1.0;
    a[3][3] = -p.drag / m;
    a[3][6] = t * ct / m;
    a[3][9] = st / m;
    a[4][4] = -p.drag / m;
    a[4][7] = t * cp / m;
    a[4][9] = sp / m;
    a[5][5] = -p.drag / m;
    a[5][6] = -t * cp * st / m;
    a[5][7] = -t * sp * ct / m;
    a[5][9] = cp * ct / m;
    a[6][6] = -1.0 / p.tau_att;
    a[7][7] = -1.0 / p.tau_att;
    a[9][9] = -1.0 / p.tau_thr;
    b[6][0] = 1.0 / p.tau_att;
    b[7][1] = 1.0 / p.tau_att;
    b[9][2] = 1.0 / p.tau_thr;
    (a, b)
}

/// The hover trim u_h = (0, 0, m g).
pub fn hover_control(p: &VehicleParams) -> Control {
    [0.0, 0.0, p.hover_thrust()]
}

/// The position (x, y, z) of a state.
pub fn position(y: &State) -> crate::env::Vec3 {
    crate::env::Vec3::new(y[0], y[1], y[2])
}

/// The speed |(v_x, v_y, v_z)| of a state.
pub fn speed(y: &State) -> f64 {
    (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt()
}

/// The hover state at `pos` with yaw `psi`: at rest, level, thrust m g.
pub fn hover_state(p: &VehicleParams, pos: [f64; 3], psi: f64) -> State {
    [pos[0], pos[1], pos[2], 0.0, 0.0, 0.0, 0.0, 0.0, psi, p.hover_thrust()]
}
