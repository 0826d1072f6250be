//! Classic RK4 with exact forward sensitivities.
//!
//! The discrete map of one shooting interval is `K` RK4 sub-steps with the control held. Its
//! Jacobians are propagated stage by stage (the tangent of every RK4 stage, not a finite
//! difference and not the continuous variational equation integrated separately), so they are the
//! exact derivatives of the numbers the NLP sees.

use super::dynamics::{derivative_at, Attitude, Control, State, NU, NY};
use super::VehicleParams;
use std::time::Instant;

/// Jacobian of a state with respect to the interval's initial state (`dy`, 10×10) and its
/// control (`du`, 10×3), row-major: `dy[i][j] = ∂y_i/∂y0_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jac {
    /// ∂y/∂y0.
    pub dy: [[f64; NY]; NY],
    /// ∂y/∂u.
    pub du: [[f64; NU]; NY],
}

impl Jac {
    /// The Jacobian of the identity map (at the start of an interval).
    pub fn identity() -> Self {
        let mut dy = [[0.0; NY]; NY];
        for (i, row) in dy.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        Jac { dy, du: [[0.0; NU]; NY] }
    }
}

/// The states at every sub-step of one interval, with their Jacobians.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Sub-step states: `states[0]` is the initial state, `states[K]` the end of the interval.
    pub states: Vec<State>,
    /// `jacobians[k]` is the Jacobian of `states[k]` (`jacobians[0]` is the identity).
    pub jacobians: Vec<Jac>,
}

impl Rollout {
    /// The state at the end of the interval.
    pub fn end(&self) -> &State {
        self.states.last().expect("a rollout holds at least its initial state")
    }

    /// The Jacobian of the end state.
    pub fn end_jacobian(&self) -> &Jac {
        self.jacobians.last().expect("a rollout holds at least its initial Jacobian")
    }
}

/// The linearization of eq. 1 at one state: the few trigonometric terms ∂f/∂y needs.
struct Tangent {
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
    t: f64,
    inv_m: f64,
    drag: f64,
    inv_att: f64,
    inv_thr: f64,
}

impl Tangent {
    fn at(p: &VehicleParams, y: &State, a: &Attitude) -> Self {
        let Attitude { st, ct, sp, cp } = *a;
        Tangent {
            st,
            ct,
            sp,
            cp,
            t: y[9],
            inv_m: 1.0 / p.mass,
            drag: p.drag,
            inv_att: 1.0 / p.tau_att,
            inv_thr: 1.0 / p.tau_thr,
        }
    }

    /// ∂f/∂y · dy + ∂f/∂u · du, using the sparsity of eq. 1.
    #[inline]
    fn apply(&self, dy: &State, du: &Control) -> State {
        let Tangent { st, ct, sp, cp, t, inv_m, drag, inv_att, inv_thr } = *self;
        [
            dy[3],
            dy[4],
            dy[5],
            (t * ct * dy[6] + st * dy[9] - drag * dy[3]) * inv_m,
            (t * cp * dy[7] + sp * dy[9] - drag * dy[4]) * inv_m,
            (-t * cp * st * dy[6] - t * sp * ct * dy[7] + cp * ct * dy[9] - drag * dy[5]) * inv_m,
            (du[0] - dy[6]) * inv_att,
            (du[1] - dy[7]) * inv_att,
            0.0,
            (du[2] - dy[9]) * inv_thr,
        ]
    }
}

impl Tangent {
    /// The transpose: (∂f/∂y)ᵀ w and (∂f/∂u)ᵀ w, accumulated into `dy` and `du`.
    #[inline]
    fn apply_transpose(&self, w: &State, dy: &mut State, du: &mut Control) {
        let Tangent { st, ct, sp, cp, t, inv_m, drag, inv_att, inv_thr } = *self;
        dy[3] += w[0] - drag * inv_m * w[3];
        dy[4] += w[1] - drag * inv_m * w[4];
        dy[5] += w[2] - drag * inv_m * w[5];
        dy[6] += (t * ct * w[3] - t * cp * st * w[5]) * inv_m - w[6] * inv_att;
        dy[7] += (t * cp * w[4] - t * sp * ct * w[5]) * inv_m - w[7] * inv_att;
        dy[9] += (st * w[3] + sp * w[4] + cp * ct * w[5]) * inv_m - w[9] * inv_thr;
        du[0] += w[6] * inv_att;
        du[1] += w[7] * inv_att;
        du[2] += w[9] * inv_thr;
    }
}

/// The vector–Jacobian product of one interval's map: (∂y_end/∂y0)ᵀ λ and (∂y_end/∂u)ᵀ λ, by one
/// forward sweep and one adjoint (reverse) sweep through every RK4 stage, about 13 times cheaper
/// than the full forward sensitivities when only this product is needed (the Hessian blocks).
pub fn rk4_adjoint(
    p: &VehicleParams,
    y0: &State,
    u: &Control,
    h: f64,
    substeps: usize,
    lambda: &State,
) -> (State, Control) {
    let k = substeps.max(1);
    let dt = h / k as f64;
    let mut lins: Vec<[Tangent; 4]> = Vec::with_capacity(k);
    let mut y = *y0;
    for _ in 0..k {
        let st = Stages::of(p, &y, u, dt);
        lins.push(st.tangents(p));
        y = st.next(dt);
    }
    let mut w = *lambda;
    let mut du = [0.0; NU];
    for lin in lins.iter().rev() {
        w = reverse_step(lin, dt, &w, &mut du, |_, _| {});
    }
    (w, du)
}

/// One RK4 sub-step backwards: the adjoint of its start state from that of its end, `w`, with
/// the control's adjoint accumulated into `du`. `slope(s, k̄_s)` sees each stage slope's
/// adjoint once it is complete (the weight of that stage's curvature).
#[inline]
fn reverse_step(
    lin: &[Tangent; 4],
    dt: f64,
    w: &State,
    du: &mut Control,
    mut slope: impl FnMut(usize, &State),
) -> State {
    // y' = y + dt/6 (k1 + 2 k2 + 2 k3 + k4), with y2 = y + dt/2 k1, y3 = y + dt/2 k2,
    // y4 = y + dt k3 and k_j = f(y_j, u).
    let mut bar_y = *w;
    let weight = [dt / 6.0, dt / 3.0, dt / 3.0, dt / 6.0];
    let mut bar_k: [State; 4] = std::array::from_fn(|s| std::array::from_fn(|i| weight[s] * w[i]));
    // Stage s starts at y + offset[s] k_{s−1}.
    let offset = [0.0, 0.5 * dt, 0.5 * dt, dt];
    for s in (1..4).rev() {
        slope(s, &bar_k[s]);
        let mut bar_ys = [0.0; NY];
        lin[s].apply_transpose(&bar_k[s], &mut bar_ys, du);
        for i in 0..NY {
            bar_y[i] += bar_ys[i];
            bar_k[s - 1][i] += offset[s] * bar_ys[i];
        }
    }
    slope(0, &bar_k[0]);
    lin[0].apply_transpose(&bar_k[0], &mut bar_y, du);
    bar_y
}

/// The variables the interval map is curved in: (θ0, φ0, T0, u_θ, u_φ, u_T). The other entries
/// of ∇²_z(λᵀΦ) are exactly zero (see [`rk4_curvature`]).
pub(crate) const CURVED: [usize; 6] = [6, 7, 9, NY, NY + 1, NY + 2];

/// A lag state x' = (u − x)/τ at one RK4 stage, as the exact linear function of the interval's
/// x0 and u it is: (coefficient of x0, coefficient of u).
type Lag = [f64; 2];

/// The four stage values of a lag state over one RK4 sub-step of relative length c = dt/τ that
/// starts at `x`, and the sub-step's end value.
fn lag_stages(x: Lag, c: f64) -> ([Lag; 4], Lag) {
    // k = (u − Y)/τ, so dt·k = c (u − Y); u itself is (0, 1).
    let slope = |y: Lag| [-c * y[0], c * (1.0 - y[1])];
    let add = |a: Lag, f: f64, b: Lag| [a[0] + f * b[0], a[1] + f * b[1]];
    let (y1, k1) = (x, slope(x));
    let y2 = add(x, 0.5, k1);
    let k2 = slope(y2);
    let y3 = add(x, 0.5, k2);
    let k3 = slope(y3);
    let y4 = add(x, 1.0, k3);
    let k4 = slope(y4);
    let end = [
        x[0] + (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]) / 6.0,
        x[1] + (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]) / 6.0,
    ];
    ([y1, y2, y3, y4], end)
}

/// The exact curvature ∇²_z(λᵀ Φ(y0, u)) of one interval's map, z = (y0, u), as its 6 × 6 block
/// over (θ0, φ0, T0, u_θ, u_φ, u_T) (z's entries 6, 7, 9, NY, NY + 1, NY + 2); every other
/// entry is zero.
///
/// Why it is so small: eq. 1 is linear except for the thrust direction in the accelerations,
/// a function of (θ, φ, T) only, and θ, φ, T are decoupled linear lags, so every RK4 stage value
/// of theirs is a fixed linear function of (θ0, u_θ), (φ0, u_φ), (T0, u_T). The second-order
/// adjoint of the RK4 map is then Σ over stages of the stage slope's adjoint weight times the
/// accelerations' 3 × 3 second derivative, pulled back through those linear functions: one
/// forward and one reverse sweep, the cost of [`rk4_adjoint`], with no differencing.
pub fn rk4_curvature(
    p: &VehicleParams,
    y0: &State,
    u: &Control,
    h: f64,
    substeps: usize,
    lambda: &State,
) -> [[f64; 6]; 6] {
    rk4_curvature_along(p, y0, u, h, substeps, lambda, &[])
}

/// [`rk4_curvature`] of λᵀΦ + Σ_k w_kᵀ p_k: the end state weighted by `lambda` and, besides,
/// the position p_k of every sub-step state k = 0..=substeps weighted by `along[k]` (missing
/// entries count as zero). The collision constraints on the sub-step chords are functions of
/// those positions, so this is their rollout's curvature, weighted by their multipliers and
/// gradients: the same single reverse sweep, each sub-step's weight joining the adjoint where
/// the sweep passes its state.
pub fn rk4_curvature_along(
    p: &VehicleParams,
    y0: &State,
    u: &Control,
    h: f64,
    substeps: usize,
    lambda: &State,
    along: &[[f64; 3]],
) -> [[f64; 6]; 6] {
    let k = substeps.max(1);
    let dt = h / k as f64;
    let (c_att, c_thr) = (dt / p.tau_att, dt / p.tau_thr);
    let mut lins: Vec<([Tangent; 4], [Lag; 4], [Lag; 4])> = Vec::with_capacity(k);
    let mut y = *y0;
    let (mut att, mut thr): (Lag, Lag) = ([1.0, 0.0], [1.0, 0.0]);
    for _ in 0..k {
        let st = Stages::of(p, &y, u, dt);
        let (sa, ea) = lag_stages(att, c_att);
        let (sth, et) = lag_stages(thr, c_thr);
        lins.push((st.tangents(p), sa, sth));
        (att, thr) = (ea, et);
        y = st.next(dt);
    }
    let mut hess = [[0.0; 6]; 6];
    let mut w = *lambda;
    let join = |w: &mut State, j: usize| {
        if let Some(a) = along.get(j) {
            for r in 0..3 {
                w[r] += a[r];
            }
        }
    };
    join(&mut w, k);
    let mut du = [0.0; NU];
    for (j, (lin, sa, sth)) in lins.iter().enumerate().rev() {
        let curve = |s: usize, bar_k: &State, hess: &mut [[f64; 6]; 6]| {
            let Tangent { st, ct, sp, cp, t, inv_m, .. } = lin[s];
            let (w3, w4, w5) = (bar_k[3] * inv_m, bar_k[4] * inv_m, bar_k[5] * inv_m);
            // Second derivatives of (T sθ, T sφ, T cφ cθ) weighted by the slope's adjoint, over
            // (θ, φ, T).
            let tt = -t * st * w3 - t * cp * ct * w5;
            let pp = -t * sp * w4 - t * cp * ct * w5;
            let tp = t * sp * st * w5;
            let tq = ct * w3 - cp * st * w5;
            let pq = cp * w4 - sp * ct * w5;
            let wm = [[tt, tp, tq], [tp, pp, pq], [tq, pq, 0.0]];
            // (θ, φ, T) at this stage in terms of CURVED: θ = a θ0 + b u_θ, and so on.
            let coef =
                [[(0, sa[s][0]), (3, sa[s][1])], [(1, sa[s][0]), (4, sa[s][1])], [(2, sth[s][0]), (5, sth[s][1])]];
            for (a, ca) in coef.iter().enumerate() {
                for (b, cb) in coef.iter().enumerate() {
                    let v = wm[a][b];
                    if v != 0.0 {
                        for &(i, x) in ca {
                            for &(j, z) in cb {
                                hess[i][j] += v * x * z;
                            }
                        }
                    }
                }
            }
        };
        // The reverse sweep of `rk4_adjoint`, each slope's adjoint also weighting its stage's
        // curvature.
        w = reverse_step(lin, dt, &w, &mut du, |s, bar_k| curve(s, bar_k, &mut hess));
        join(&mut w, j);
    }
    hess
}

#[inline]
fn axpy(y: &State, a: f64, k: &State) -> State {
    std::array::from_fn(|i| y[i] + a * k[i])
}

#[inline]
fn rk4_combine(y: &State, h: f64, k: [&State; 4]) -> State {
    std::array::from_fn(|i| y[i] + h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]))
}

/// One RK4 step's stage states (y, y + h/2 k1, y + h/2 k2, y + h k3) and slopes k1..k4.
struct Stages {
    at: [State; 4],
    k: [State; 4],
    /// The attitude's sines and cosines at each stage state, for the linearizations.
    att: [Attitude; 4],
}

impl Stages {
    fn of(p: &VehicleParams, y: &State, u: &Control, h: f64) -> Self {
        let a1 = Attitude::of(y);
        let k1 = derivative_at(p, y, u, &a1);
        let y2 = axpy(y, 0.5 * h, &k1);
        let a2 = Attitude::of(&y2);
        let k2 = derivative_at(p, &y2, u, &a2);
        let y3 = axpy(y, 0.5 * h, &k2);
        let a3 = Attitude::of(&y3);
        let k3 = derivative_at(p, &y3, u, &a3);
        let y4 = axpy(y, h, &k3);
        let a4 = Attitude::of(&y4);
        let k4 = derivative_at(p, &y4, u, &a4);
        Stages { at: [*y, y2, y3, y4], k: [k1, k2, k3, k4], att: [a1, a2, a3, a4] }
    }

    /// The state after the step.
    fn next(&self, h: f64) -> State {
        rk4_combine(&self.at[0], h, [&self.k[0], &self.k[1], &self.k[2], &self.k[3]])
    }

    /// The linearization of eq. 1 at each stage state.
    fn tangents(&self, p: &VehicleParams) -> [Tangent; 4] {
        std::array::from_fn(|i| Tangent::at(p, &self.at[i], &self.att[i]))
    }
}

/// One RK4 step of length `h` without sensitivities.
pub fn rk4_step(p: &VehicleParams, y: &State, u: &Control, h: f64) -> State {
    Stages::of(p, y, u, h).next(h)
}

/// Sub-steps integrated between two looks at a deadline (a look costs about as much as one
/// sub-step's stage; this keeps the cost below 0.1 % and a late answer within milliseconds).
const STEPS_PER_LOOK: usize = 1024;

/// Sub-steps reserved up front at most: an interval of millions that the deadline cuts short
/// then never reserves gigabytes it does not fill.
const MAX_RESERVE: usize = 1 << 16;

/// Whether `deadline` has passed, looked at every [`STEPS_PER_LOOK`]-th `step` only.
#[inline]
pub(crate) fn late_at(step: usize, deadline: Option<Instant>) -> bool {
    step % STEPS_PER_LOOK == STEPS_PER_LOOK - 1 && deadline.is_some_and(|d| Instant::now() >= d)
}

/// The sub-step states of one interval without sensitivities (for merit evaluations).
pub fn rk4_states(p: &VehicleParams, y0: &State, u: &Control, h: f64, substeps: usize) -> Vec<State> {
    // Never `None` without a deadline.
    rk4_states_until(p, y0, u, h, substeps, None).unwrap_or_default()
}

/// [`rk4_states`], or `None` once `deadline` has passed.
pub fn rk4_states_until(
    p: &VehicleParams,
    y0: &State,
    u: &Control,
    h: f64,
    substeps: usize,
    deadline: Option<Instant>,
) -> Option<Vec<State>> {
    let dt = h / substeps.max(1) as f64;
    let mut out = Vec::with_capacity(substeps.min(MAX_RESERVE) + 1);
    out.push(*y0);
    let mut y = *y0;
    for k in 0..substeps.max(1) {
        if late_at(k, deadline) {
            return None;
        }
        y = rk4_step(p, &y, u, dt);
        out.push(y);
    }
    Some(out)
}

/// Propagates one tangent direction (a column of the Jacobian) through an RK4 step whose stage
/// linearizations are `lin`.
#[inline]
fn tangent_step(lin: &[Tangent; 4], h: f64, s: &State, du: &Control) -> State {
    let d1 = lin[0].apply(s, du);
    let d2 = lin[1].apply(&axpy(s, 0.5 * h, &d1), du);
    let d3 = lin[2].apply(&axpy(s, 0.5 * h, &d2), du);
    let d4 = lin[3].apply(&axpy(s, h, &d3), du);
    rk4_combine(s, h, [&d1, &d2, &d3, &d4])
}

/// The states eq. 1 does not read (position, yaw): their sensitivity columns are unit vectors
/// throughout, exactly what propagating them would give.
const INVARIANT: [usize; 4] = [0, 1, 2, 8];

/// [`tangent_step`] of a column whose entries outside `rows` are zero and stay zero through
/// the step (eq. 1's sparsity): the same operations on the entries in
/// `rows`, in the same order, so the same numbers, and none on the zeros. The row sets: a
/// velocity's column moves only its own axis's position and velocity (drag); pitch's (and its
/// command's) x, z, v_x, v_z and θ; roll's y, z, v_y, v_z and φ; thrust's every position and
/// velocity and T.
#[inline(always)]
fn sparse_tangent_step<const R: usize>(lin: &[Tangent; 4], h: f64, s: &State, du: &Control, rows: [usize; R]) -> State {
    let step = |y: &State, a: f64, k: &State| -> State {
        let mut out = [0.0; NY];
        for &i in &rows {
            out[i] = y[i] + a * k[i];
        }
        out
    };
    let d1 = lin[0].apply(s, du);
    let d2 = lin[1].apply(&step(s, 0.5 * h, &d1), du);
    let d3 = lin[2].apply(&step(s, 0.5 * h, &d2), du);
    let d4 = lin[3].apply(&step(s, h, &d3), du);
    let mut out = [0.0; NY];
    for &i in &rows {
        out[i] = s[i] + h / 6.0 * (d1[i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]);
    }
    out
}

/// One sub-step of a sensitivity column `j` of ∂y/∂y0 (`Some(j)`, a state eq. 1 reads) or of
/// ∂y/∂u (`None`, with `du` the unit command), by its row set.
#[inline(always)]
fn column_step(lin: &[Tangent; 4], h: f64, col: &State, du: &Control, axis: usize) -> State {
    match axis {
        3 => sparse_tangent_step(lin, h, col, du, [0, 3]),
        4 => sparse_tangent_step(lin, h, col, du, [1, 4]),
        5 => sparse_tangent_step(lin, h, col, du, [2, 5]),
        6 => sparse_tangent_step(lin, h, col, du, [0, 2, 3, 5, 6]),
        7 => sparse_tangent_step(lin, h, col, du, [1, 2, 4, 5, 7]),
        9 => sparse_tangent_step(lin, h, col, du, [0, 1, 2, 3, 4, 5, 9]),
        _ => tangent_step(lin, h, col, du),
    }
}

/// Integrates one shooting interval of length `h` with `substeps` RK4 sub-steps under the
/// constant command `u`, returning every sub-step state with its exact Jacobian.
///
/// Each column is propagated on the rows eq. 1 lets it reach (see `sparse_tangent_step`): the same
/// operations on the same numbers as propagating all ten, about half the work.
///
/// # Panics
/// If `substeps` is zero.
pub fn rk4_interval(p: &VehicleParams, y0: &State, u: &Control, h: f64, substeps: usize) -> Rollout {
    assert!(substeps > 0, "an interval needs at least one sub-step");
    match rk4_interval_until(p, y0, u, h, substeps, None) {
        Some(r) => r,
        None => unreachable!("no deadline"),
    }
}

/// [`rk4_interval`], or `None` once `deadline` has passed (`substeps` zero counts as one).
pub fn rk4_interval_until(
    p: &VehicleParams,
    y0: &State,
    u: &Control,
    h: f64,
    substeps: usize,
    deadline: Option<Instant>,
) -> Option<Rollout> {
    let substeps = substeps.max(1);
    let dt = h / substeps as f64;
    let mut states = Vec::with_capacity(substeps.min(MAX_RESERVE) + 1);
    let mut jacobians = Vec::with_capacity(substeps.min(MAX_RESERVE) + 1);
    states.push(*y0);
    jacobians.push(Jac::identity());
    let zero_u = [0.0; NU];
    // The state each command column drives: u_θ → θ, u_φ → φ, u_T → T.
    const DRIVES: [usize; NU] = [6, 7, 9];
    for k in 0..substeps {
        if late_at(k, deadline) {
            return None;
        }
        let y = *states.last().expect("non-empty");
        let jac = jacobians.last().expect("non-empty");
        let st = Stages::of(p, &y, u, dt);
        let lin = st.tangents(p);
        let mut next = Jac { dy: [[0.0; NY]; NY], du: [[0.0; NU]; NY] };
        for j in 0..NY {
            if INVARIANT.contains(&j) {
                // f reads neither position nor yaw, so these columns stay unit vectors.
                next.dy[j][j] = 1.0;
                continue;
            }
            let col: State = std::array::from_fn(|i| jac.dy[i][j]);
            let out = column_step(&lin, dt, &col, &zero_u, j);
            for i in 0..NY {
                next.dy[i][j] = out[i];
            }
        }
        for j in 0..NU {
            let col: State = std::array::from_fn(|i| jac.du[i][j]);
            let mut e = [0.0; NU];
            e[j] = 1.0;
            let out = column_step(&lin, dt, &col, &e, DRIVES[j]);
            for i in 0..NY {
                next.du[i][j] = out[i];
            }
        }
        states.push(st.next(dt));
        jacobians.push(next);
    }
    Some(Rollout { states, jacobians })
}

/// [`rk4_interval`] propagating every column on all ten rows: the reference its sparse
/// propagation is checked against, bit for bit.
#[cfg(test)]
fn rk4_interval_dense(p: &VehicleParams, y0: &State, u: &Control, h: f64, substeps: usize) -> Rollout {
    let dt = h / substeps as f64;
    let mut states = vec![*y0];
    let mut jacobians = vec![Jac::identity()];
    for _ in 0..substeps {
        let y = *states.last().expect("non-empty");
        let jac = *jacobians.last().expect("non-empty");
        let st = Stages::of(p, &y, u, dt);
        let lin = st.tangents(p);
        let mut next = Jac { dy: [[0.0; NY]; NY], du: [[0.0; NU]; NY] };
        for j in 0..NY {
            if INVARIANT.contains(&j) {
                next.dy[j][j] = 1.0;
                continue;
            }
            let col: State = std::array::from_fn(|i| jac.dy[i][j]);
            let out = tangent_step(&lin, dt, &col, &[0.0; NU]);
            for i in 0..NY {
                next.dy[i][j] = out[i];
            }
        }
        for j in 0..NU {
            let col: State = std::array::from_fn(|i| jac.du[i][j]);
            let mut e = [0.0; NU];
            e[j] = 1.0;
            let out = tangent_step(&lin, dt, &col, &e);
            for i in 0..NY {
                next.du[i][j] = out[i];
            }
        }
        states.push(st.next(dt));
        jacobians.push(next);
    }
    Rollout { states, jacobians }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{derivative, derivative_jacobians, hover_control, hover_state};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_state(rng: &mut ChaCha8Rng, p: &VehicleParams) -> State {
        let mut y = [0.0; NY];
        for v in y.iter_mut().take(3) {
            *v = rng.random_range(-5.0..5.0);
        }
        for v in y.iter_mut().skip(3).take(3) {
            *v = rng.random_range(-2.0..2.0);
        }
        y[6] = rng.random_range(-p.tilt_max..p.tilt_max);
        y[7] = rng.random_range(-p.tilt_max..p.tilt_max);
        y[8] = rng.random_range(-3.0..3.0);
        y[9] = rng.random_range(0.0..p.thrust_max);
        y
    }

    fn random_control(rng: &mut ChaCha8Rng, p: &VehicleParams) -> Control {
        [
            rng.random_range(-p.tilt_max..p.tilt_max),
            rng.random_range(-p.tilt_max..p.tilt_max),
            rng.random_range(0.0..p.thrust_max),
        ]
    }

    fn close(exact: f64, fd: f64) -> bool {
        (exact - fd).abs() <= 1e-6 * exact.abs().max(1.0)
    }

    /// Asserts that `hess` (over [`CURVED`], zero elsewhere) is the central difference of
    /// `grad` at z = (y, u); returns how many entries are material (|H| > 10⁻³).
    fn matches_differences(
        hess: &[[f64; 6]; 6],
        y: &State,
        u: &Control,
        grad: impl Fn(&[f64; NY + NU]) -> [f64; NY + NU],
    ) -> usize {
        let z: [f64; NY + NU] = std::array::from_fn(|i| if i < NY { y[i] } else { u[i - NY] });
        let mut nonzero = 0;
        for c in 0..NY + NU {
            let eps = 1e-5 * (1.0 + z[c].abs());
            let (mut zp, mut zm) = (z, z);
            zp[c] += eps;
            zm[c] -= eps;
            let (gp, gm) = (grad(&zp), grad(&zm));
            for r in 0..NY + NU {
                let fd = (gp[r] - gm[r]) / (2.0 * eps);
                let ex = match (CURVED.iter().position(|&v| v == r), CURVED.iter().position(|&v| v == c)) {
                    (Some(a), Some(b)) => hess[a][b],
                    _ => 0.0,
                };
                assert!((ex - fd).abs() <= 1e-6 * fd.abs().max(1.0), "H[{r}][{c}] = {ex}, differences give {fd}");
                nonzero += usize::from(ex.abs() > 1e-3);
            }
        }
        nonzero
    }

    /// The sparse propagation of [`rk4_interval`] gives the dense one's states and Jacobians bit
    /// for bit (zeros and their signs included), at random states and commands.
    #[test]
    fn the_sparse_sensitivities_are_the_dense_ones_bit_for_bit() {
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let bits = |r: &Rollout| -> Vec<u64> {
            let mut v: Vec<u64> = r.states.iter().flatten().map(|x| x.to_bits()).collect();
            for j in &r.jacobians {
                v.extend(j.dy.iter().flatten().chain(j.du.iter().flatten()).map(|x| x.to_bits()));
            }
            v
        };
        for case in 0..200 {
            let (y0, u) = (random_state(&mut rng, &p), random_control(&mut rng, &p));
            let substeps = [1, 7, 80][case % 3];
            let h = rng.random_range(0.1..4.0);
            let (sparse, dense) =
                (rk4_interval(&p, &y0, &u, h, substeps), rk4_interval_dense(&p, &y0, &u, h, substeps));
            assert_eq!(bits(&sparse), bits(&dense), "case {case}");
        }
    }

    #[test]
    fn the_exact_curvature_matches_differences_of_the_adjoint_gradient() {
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..10 {
            let y = random_state(&mut rng, &p);
            let u = random_control(&mut rng, &p);
            let lambda: State = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let (h, k) = (1.3, 7);
            let hess = rk4_curvature(&p, &y, &u, h, k, &lambda);
            let grad = |z: &[f64; NY + NU]| {
                let yy: State = std::array::from_fn(|i| z[i]);
                let uu: Control = std::array::from_fn(|i| z[NY + i]);
                let (gy, gu) = rk4_adjoint(&p, &yy, &uu, h, k, &lambda);
                let g: [f64; NY + NU] = std::array::from_fn(|i| if i < NY { gy[i] } else { gu[i - NY] });
                g
            };
            matches_differences(&hess, &y, &u, grad);
        }
    }

    #[test]
    fn the_curvature_along_the_sub_steps_matches_differences_of_the_sensitivities() {
        // λᵀ y_K + Σ_k w_kᵀ p_k, its gradient from the sub-step sensitivities of `rk4_interval`.
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let (h, k) = (1.3, 7);
        for _ in 0..10 {
            let y = random_state(&mut rng, &p);
            let u = random_control(&mut rng, &p);
            let lambda: State = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let along: Vec<[f64; 3]> = (0..=k).map(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0))).collect();
            let hess = rk4_curvature_along(&p, &y, &u, h, k, &lambda, &along);
            let grad = |z: &[f64; NY + NU]| {
                let yy: State = std::array::from_fn(|i| z[i]);
                let uu: Control = std::array::from_fn(|i| z[NY + i]);
                let jacs = rk4_interval(&p, &yy, &uu, h, k).jacobians;
                let mut g = [0.0; NY + NU];
                for (j, jac) in jacs.iter().enumerate() {
                    for r in 0..NY {
                        let w = if j == k { lambda[r] } else { 0.0 } + if r < 3 { along[j][r] } else { 0.0 };
                        for c in 0..NY {
                            g[c] += w * jac.dy[r][c];
                        }
                        for c in 0..NU {
                            g[NY + c] += w * jac.du[r][c];
                        }
                    }
                }
                g
            };
            let nonzero = matches_differences(&hess, &y, &u, grad);
            assert!(nonzero > 10, "only {nonzero} entries of the curvature are material");
            // The sub-step weights matter: without them the curvature differs.
            let end_only = rk4_curvature(&p, &y, &u, h, k, &lambda);
            assert!(end_only.iter().flatten().zip(hess.iter().flatten()).any(|(a, b)| (a - b).abs() > 1e-3));
        }
    }

    #[test]
    fn continuous_jacobians_match_finite_differences() {
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..50 {
            let y = random_state(&mut rng, &p);
            let u = random_control(&mut rng, &p);
            let (a, b) = derivative_jacobians(&p, &y);
            let eps = 1e-6;
            for j in 0..NY {
                let (mut yp, mut ym) = (y, y);
                yp[j] += eps;
                ym[j] -= eps;
                let (fp, fm) = (derivative(&p, &yp, &u), derivative(&p, &ym, &u));
                for i in 0..NY {
                    assert!(close(a[i][j], (fp[i] - fm[i]) / (2.0 * eps)), "df{i}/dy{j}");
                }
            }
            for j in 0..NU {
                let (mut up, mut um) = (u, u);
                up[j] += eps;
                um[j] -= eps;
                let (fp, fm) = (derivative(&p, &y, &up), derivative(&p, &y, &um));
                for i in 0..NY {
                    assert!(close(b[i][j], (fp[i] - fm[i]) / (2.0 * eps)), "df{i}/du{j}");
                }
            }
        }
    }

    #[test]
    fn interval_jacobians_match_finite_differences_at_every_substep() {
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for trial in 0..20 {
            let y = random_state(&mut rng, &p);
            let u = random_control(&mut rng, &p);
            let h = rng.random_range(0.5..4.5);
            let k = 10 + trial;
            let r = rk4_interval(&p, &y, &u, h, k);
            assert_eq!(r.states.len(), k + 1);
            let eps = 1e-6;
            for j in 0..NY {
                let (mut yp, mut ym) = (y, y);
                yp[j] += eps;
                ym[j] -= eps;
                let (rp, rm) = (rk4_interval(&p, &yp, &u, h, k), rk4_interval(&p, &ym, &u, h, k));
                for s in 0..=k {
                    for i in 0..NY {
                        let fd = (rp.states[s][i] - rm.states[s][i]) / (2.0 * eps);
                        let ex = r.jacobians[s].dy[i][j];
                        assert!(close(ex, fd), "trial {trial} substep {s}: dy{i}/dy0_{j} {ex} vs {fd}");
                    }
                }
            }
            for j in 0..NU {
                let (mut up, mut um) = (u, u);
                up[j] += eps;
                um[j] -= eps;
                let (rp, rm) = (rk4_interval(&p, &y, &up, h, k), rk4_interval(&p, &y, &um, h, k));
                for s in 0..=k {
                    for i in 0..NY {
                        let fd = (rp.states[s][i] - rm.states[s][i]) / (2.0 * eps);
                        let ex = r.jacobians[s].du[i][j];
                        assert!(close(ex, fd), "trial {trial} substep {s}: dy{i}/du{j} {ex} vs {fd}");
                    }
                }
            }
        }
    }

    #[test]
    fn adjoint_matches_the_transposed_forward_sensitivities() {
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for _ in 0..20 {
            let y = random_state(&mut rng, &p);
            let u = random_control(&mut rng, &p);
            let lambda: State = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let r = rk4_interval(&p, &y, &u, 4.0, 80);
            let j = r.end_jacobian();
            let (gy, gu) = rk4_adjoint(&p, &y, &u, 4.0, 80, &lambda);
            for c in 0..NY {
                let want: f64 = (0..NY).map(|i| lambda[i] * j.dy[i][c]).sum();
                assert!((gy[c] - want).abs() <= 1e-9 * want.abs().max(1.0), "y{c}: {} vs {want}", gy[c]);
            }
            for c in 0..NU {
                let want: f64 = (0..NY).map(|i| lambda[i] * j.du[i][c]).sum();
                assert!((gu[c] - want).abs() <= 1e-9 * want.abs().max(1.0), "u{c}: {} vs {want}", gu[c]);
            }
        }
    }

    #[test]
    fn hover_is_an_equilibrium() {
        let p = VehicleParams::default();
        let y = hover_state(&p, [1.0, -2.0, 3.0], 0.4);
        let f = derivative(&p, &y, &hover_control(&p));
        assert!(f.iter().all(|v| v.abs() < 1e-12), "{f:?}");
        let r = rk4_interval(&p, &y, &hover_control(&p), 40.0, 800);
        for (a, b) in r.end().iter().zip(y.iter()) {
            assert!((a - b).abs() < 1e-9);
        }
    }

    #[test]
    fn tilt_command_converges_with_tau_att() {
        let p = VehicleParams::default();
        let y = hover_state(&p, [0.0; 3], 0.0);
        let u = [0.2, -0.1, p.hover_thrust()];
        // After one time constant a first-order lag has covered 1 - 1/e of the step.
        let r = rk4_interval(&p, &y, &u, p.tau_att, 100);
        let frac = 1.0 - (-1.0f64).exp();
        assert!((r.end()[6] - 0.2 * frac).abs() < 1e-8);
        assert!((r.end()[7] + 0.1 * frac).abs() < 1e-8);
        let r = rk4_interval(&p, &y, &u, 10.0 * p.tau_att, 400);
        assert!((r.end()[6] - 0.2).abs() < 1e-4 && (r.end()[7] + 0.1).abs() < 1e-4);
        // Thrust tracks its command with τ_thr.
        let u = [0.0, 0.0, 20.0];
        let r = rk4_interval(&p, &y, &u, p.tau_thr, 40);
        let want = p.hover_thrust() + (20.0 - p.hover_thrust()) * frac;
        assert!((r.end()[9] - want).abs() < 1e-8);
    }

    #[test]
    fn pitch_accelerates_along_plus_x_and_speed_is_drag_limited() {
        // Eq. 1 gives v̇x ∝ +sin θ (the paper's prose says the opposite; eq. 1 wins).
        let p = VehicleParams::default();
        let y = hover_state(&p, [0.0; 3], 0.0);
        let u = [0.1, 0.0, p.hover_thrust() / 0.1f64.cos()];
        let r = rk4_interval(&p, &y, &u, 5.0, 100);
        assert!(r.end()[3] > 0.0 && r.end()[0] > 0.0);
        // Kinetic energy gained cannot exceed the work of the horizontal thrust component.
        let tmax = p.thrust_max;
        let r = rk4_interval(&p, &y, &[p.tilt_max, 0.0, tmax], 3.0, 60);
        let ke = 0.5 * p.mass * r.end()[3].powi(2);
        let work = tmax * p.tilt_max.sin() * r.end()[0];
        assert!(ke <= work + 1e-9, "{ke} > {work}");
        // Terminal horizontal speed under full tilt is T sin θ / C_D; never exceeded.
        let vmax = tmax * p.tilt_max.sin() / p.drag;
        assert!(r.states.iter().all(|s| s[3] < vmax));
    }

    #[test]
    fn rk4_matches_fine_reference() {
        // A 4 s interval (the paper's tf/N) with a thrust step: the default 0.05 s sub-step
        // against a 1 ms reference.
        let p = VehicleParams::default();
        let set = crate::model::IntegratorSettings::default();
        let mut y = hover_state(&p, [0.0; 3], 0.0);
        let mut y_ref = y;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..22 {
            let u = random_control(&mut rng, &p);
            y = *rk4_interval(&p, &y, &u, 4.0, set.substeps(4.0)).end();
            for _ in 0..4000 {
                y_ref = rk4_step(&p, &y_ref, &u, 1e-3);
            }
        }
        let err = ((y[0] - y_ref[0]).powi(2) + (y[1] - y_ref[1]).powi(2) + (y[2] - y_ref[2]).powi(2)).sqrt();
        assert!(err < 0.01, "position error {err} m after 88 s");
    }
}
