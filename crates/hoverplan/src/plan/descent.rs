//! The tracking guess's effort descent: the fitted commands moved to the least effort of the
//! hover-linearized model that keeps the sampled flight d from the mesh, by a few convex QPs.
//!
//! The fit follows the refined path at a speed of its own choosing, and the solver's optimum does
//! not: it rounds corners, leaves the path where the walls are far and times the flight to spend
//! the least effort. TWOSTOREY's fitted guesses start at 50 times the J they converge to, and the
//! solve spends its first five iterations getting there, as many as from the paper's hover
//! knots. The linearized model is faithful at the optimum's small tilts: fitted to the optimum's
//! own flight, the guess starts within 1 % of its J, and TWOSTOREY's seeds 1..6 then converge in
//! 5–7 iterations instead of 7–18. So the guess goes most of the way there itself, on the
//! linear model, where each step is a small QP.
//!
//! Each round linearizes the clearance at the current sampled positions: the distance to a
//! triangle is convex, so its tangent plane at p̄ bounds it from below, and n · (p − q) ≥ d (n the
//! unit vector from the triangle's nearest point q to p̄) keeps p at least d from that triangle.
//! A trust box keeps the positions where the gathered triangles are all that can come within d.
//! The QP minimizes J's effort over the commands and states of all three axes, with the
//! dynamics, the end at rest at the goal and the command bounds as constraints.
//!
//! `hoverplan bench --seeds 1..100 --threads 2 --initial-guess effort`: 100/100 on all four,
//! mean SQP iterations SIMPLE / MAZE / TWOSTOREY / CAVE 10.0 / 7.5 / 4.0 / 6.8 against the
//! tracking guess's 10.3 / 7.3 / 10.4 / 13.8 and the paper's 10.5 / 20.0 / 9.5 / 13.5. The
//! rounds cost 7–15 ms a path on seed 1 of SIMPLE, MAZE and CAVE (about three each).

use super::axis::{apply, AxisMap, M3};
use crate::env::{Environment, Gather, Vec3};
use crate::nlp::qp::{ClarabelQp, Qp};

/// Rounds of linearization at most.
const ROUNDS: usize = 10;
/// Rounds stop once J fell by less than this fraction of itself.
const ROUND_DECREASE: f64 = 0.05;
/// Half-width of the trust box about each interval's end position, m. 1 m: more rows (the
/// gathered triangles reach farther) and no fewer rounds; CAVE needed its fallback guess once in
/// seeds 1..20.
const TRUST: f64 = 0.5;
/// Planes per sampled position at most: the nearest triangles' whose normals differ.
const PLANES: usize = 6;
/// Two planes whose normals' cosine is above this are one: the nearer is kept.
const SAME_NORMAL: f64 = 0.95;
/// Price per metre of a violated plane's slack, in J's units.
const SLACK_PRICE: f64 = 1.0;

/// The mesh the effort descent keeps the flight clear of, the distance it keeps, and when it
/// must stop (it then returns the commands of its last round).
#[derive(Debug, Clone, Copy)]
pub struct Clearance<'a> {
    /// The mesh.
    pub env: &'a Environment,
    /// The distance kept from it, m (the transcription's required distance).
    pub distance: f64,
    /// No round starts after this.
    pub deadline: Option<std::time::Instant>,
}

/// One axis of the descent's problem.
pub(super) struct Axis<'a> {
    /// The maps from an interval's start to each sample, the last to its end.
    pub maps: &'a [AxisMap],
    /// The start state (p, v, a).
    pub s0: [f64; 3],
    /// The end state.
    pub end: [f64; 3],
    /// The command's bounds (about hover for z).
    pub bounds: (f64, f64),
    /// J's weight of the command.
    pub weight: f64,
}

/// The commands (per axis, N each) of least effort on the linear model within the clearance
/// planes, starting from `u`: rounds while each lowers the effort by at least
/// [`ROUND_DECREASE`]; a round that raises it (one that had to move the flight out of a wall the
/// fit cut through) or whose QP fails ends the descent at the round before.
pub(super) fn descend(clear: &Clearance<'_>, axes: &[Axis; 3], u: &[Vec<f64>; 3]) -> [Vec<f64>; 3] {
    let (env, d_req) = (clear.env, clear.distance);
    let mut best = u.clone();
    let mut best_j = effort(axes, &best);
    for _ in 0..ROUNDS {
        if clear.deadline.is_some_and(|t| std::time::Instant::now() >= t) {
            break;
        }
        let Some(next) = round(env, d_req, axes, &best) else {
            break;
        };
        let j = effort(axes, &next);
        if !j.is_finite() || j >= best_j {
            break;
        }
        let small = best_j - j < ROUND_DECREASE * best_j;
        (best, best_j) = (next, j);
        if small {
            break;
        }
    }
    best
}

/// Σ W u² over the commands.
fn effort(axes: &[Axis; 3], u: &[Vec<f64>; 3]) -> f64 {
    (0..3).map(|a| axes[a].weight * u[a].iter().map(|v| v * v).sum::<f64>()).sum()
}

/// Φ s + Γ u for the map (Φ, Γ).
fn step((phi, gam): &AxisMap, s: &[f64; 3], u: f64) -> [f64; 3] {
    apply(phi, gam, s, u)
}

/// One QP round from `u`.
fn round(env: &Environment, d_req: f64, axes: &[Axis; 3], u: &[Vec<f64>; 3]) -> Option<[Vec<f64>; 3]> {
    let n = u[0].len();
    let samples = axes[0].maps.len();
    // The interval start states per axis, and the sampled positions.
    let starts: Vec<Vec<[f64; 3]>> = (0..3)
        .map(|a| {
            let last = axes[a].maps.last().expect("a sample");
            let mut s = vec![axes[a].s0];
            for i in 0..n {
                s.push(step(last, &s[i], u[a][i]));
            }
            s
        })
        .collect();
    let pos = |i: usize, j: usize| -> Vec3 {
        Vec3::from(std::array::from_fn::<f64, 3, _>(|a| step(&axes[a].maps[j], &starts[a][i], u[a][i])[0]))
    };
    // Columns: per axis a block of 4 N, its N commands then its states s_1..s_N (3 each).
    let u_col = |a: usize, i: usize| a * 4 * n + i;
    let s_col = |a: usize, i: usize, c: usize| a * 4 * n + n + 3 * (i - 1) + c;
    let nx = 12 * n;
    // The sampled position's axis a as terms over the columns plus a constant.
    let pos_terms = |a: usize, i: usize, j: usize| -> (Vec<(usize, f64)>, f64) {
        let (phi, gam): &(M3, [f64; 3]) = &axes[a].maps[j];
        let mut t = vec![(u_col(a, i), gam[0])];
        let mut k = 0.0;
        for c in 0..3 {
            if i == 0 {
                k += phi[0][c] * axes[a].s0[c];
            } else {
                t.push((s_col(a, i, c), phi[0][c]));
            }
        }
        (t, k)
    };
    let mut qp = Qp { n: nx, q: vec![0.0; nx], ..Default::default() };
    for (a, ax) in axes.iter().enumerate() {
        for i in 0..n {
            qp.p.push((u_col(a, i), u_col(a, i), 2.0 * ax.weight));
        }
        let (phi, gam) = ax.maps.last().expect("a sample");
        for i in 0..n {
            for r in 0..3 {
                let row = qp.b_eq.len();
                qp.a_eq.push((row, s_col(a, i + 1, r), 1.0));
                qp.a_eq.push((row, u_col(a, i), -gam[r]));
                let mut rhs = 0.0;
                for c in 0..3 {
                    if i == 0 {
                        rhs += phi[r][c] * ax.s0[c];
                    } else {
                        qp.a_eq.push((row, s_col(a, i, c), -phi[r][c]));
                    }
                }
                qp.b_eq.push(rhs);
            }
        }
        for r in 0..3 {
            let row = qp.b_eq.len();
            qp.a_eq.push((row, s_col(a, n, r), 1.0));
            qp.b_eq.push(ax.end[r]);
        }
        for i in 0..n {
            let row = qp.b_in.len();
            qp.a_in.push((row, u_col(a, i), 1.0));
            qp.b_in.push(ax.bounds.1);
            qp.a_in.push((row + 1, u_col(a, i), -1.0));
            qp.b_in.push(-ax.bounds.0);
        }
    }
    let reach = d_req + TRUST * 3f64.sqrt();
    let query = Gather { max_dist: reach, band: f64::INFINITY, band_within: f64::INFINITY, cap: 4 * PLANES };
    let mut hint = None;
    let mut slacks = 0;
    for i in 0..n {
        for j in 0..samples {
            if i + 1 == n && j + 1 == samples {
                continue; // the goal, fixed
            }
            let pb = pos(i, j);
            let terms: [(Vec<(usize, f64)>, f64); 3] = std::array::from_fn(|a| pos_terms(a, i, j));
            // The trust box on the interval's end alone: the samples between follow it within
            // centimetres, and a box on each took 3 times the QP time.
            if j + 1 == samples {
                for (a, (t, k)) in terms.iter().enumerate() {
                    let row = qp.b_in.len();
                    for &(c, v) in t {
                        qp.a_in.push((row, c, v));
                        qp.a_in.push((row + 1, c, -v));
                    }
                    qp.b_in.push(pb[a] + TRUST - k);
                    qp.b_in.push(-(pb[a] - TRUST) + k);
                }
            }
            let near = env.segment_triangles_gather(pb, pb, &query, hint);
            hint = near.first().map(|f| f.0).or(hint);
            let mut normals: Vec<Vec3> = Vec::new();
            for (_, c) in near {
                if normals.len() == PLANES || c.distance <= 0.0 {
                    continue;
                }
                let nrm = (pb - c.on_mesh) / c.distance;
                if normals.iter().any(|m| m.dot(nrm) > SAME_NORMAL) {
                    continue;
                }
                normals.push(nrm);
                // −n · p ≤ −(n · q + d).
                let row = qp.b_in.len();
                let mut rhs = -(nrm.dot(c.on_mesh) + d_req);
                for (a, (t, k)) in terms.iter().enumerate() {
                    for &(col, v) in t {
                        qp.a_in.push((row, col, -nrm[a] * v));
                    }
                    rhs += nrm[a] * k;
                }
                if c.distance < d_req {
                    qp.a_in.push((row, nx + slacks, -1.0));
                    slacks += 1;
                }
                qp.b_in.push(rhs);
            }
        }
    }
    qp.n = nx + slacks;
    qp.q.resize(qp.n, SLACK_PRICE);
    for k in nx..qp.n {
        let row = qp.b_in.len();
        qp.a_in.push((row, k, -1.0));
        qp.b_in.push(0.0);
    }
    let sol = ClarabelQp::default().solve_sparse(&qp).ok()?;
    let out: [Vec<f64>; 3] = std::array::from_fn(|a| (0..n).map(|i| sol.x[u_col(a, i)]).collect());
    out.iter().flatten().all(|v| v.is_finite()).then_some(out)
}
