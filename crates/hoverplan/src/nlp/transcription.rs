//! The paper's multiple-shooting transcription (section III-D).
//!
//! x = [u_1 … u_N, y_1 … y_{N−1}] (N_opt = 13N − 10); y_0 is the start hover and y_N = y_f the
//! goal hover, both fixed. J = (1/N) Σ (u_i − u_h)ᵀ W (u_i − u_h), W = diag(1, 1, 10).
//! Defects h_i = Φ(y_{i−1}, u_i) − y_i (the paper's y_{i−1} − y_i + ∫ f dt) with Φ the RK4 map.
//! Collision constraints c = d − dist_Lref(L_ab) ≤ 0, on knot chords (`paper`) or on the chords
//! between RK4 sub-step states with d enlarged by the flown curve's deviation bound (`flown`).

use super::{CollisionMode, Contact, TranscriptionSettings};
use crate::env::geometry::distance_to_segment;
use crate::env::{dist_beta, Environment, Gather, SegmentClearance, Vec3};
use crate::model::{hover_control, position, rk4_interval_until, rk4_states_until, Control, Jac, State};
use crate::model::{late_at, VehicleParams, NU, NY};
use rayon::prelude::*;

/// Drops near-duplicate rows (see [`TranscriptionSettings::duplicate_cos`] and
/// [`TranscriptionSettings::far_row`]), keeping the most violated of each group.
fn prune_parallel(mut rows: Vec<CollisionRow>, set: &TranscriptionSettings) -> Vec<CollisionRow> {
    rows.sort_unstable_by(|a, b| b.value.total_cmp(&a.value).then(a.key.cmp(&b.key)).then(a.chord.cmp(&b.chord)));
    let norm = |r: &CollisionRow| r.grad.iter().map(|g| g.1 * g.1).sum::<f64>().sqrt();
    let mut kept: Vec<(CollisionRow, f64)> = Vec::with_capacity(rows.len());
    for r in rows {
        let nr = norm(&r);
        let (gap, cos) =
            if r.value <= -set.far_row { (f64::INFINITY, set.far_cos) } else { (set.duplicate_gap, set.duplicate_cos) };
        let duplicate = nr > 0.0
            && kept.iter().any(|(q, nq)| {
                q.value - r.value <= gap
                    && q.grad.len() == r.grad.len()
                    && q.grad.iter().zip(&r.grad).all(|(a, b)| a.0 == b.0)
                    && q.grad.iter().zip(&r.grad).map(|(a, b)| a.1 * b.1).sum::<f64>() >= cos * nq * nr
            });
        if !duplicate {
            kept.push((r, nr));
        }
    }
    kept.into_iter().map(|(r, _)| r).collect()
}

/// The `guide-ramp` contact measure, m, with its gradient (∂/∂a, ∂/∂b): depth + χ distβ with
/// χ = min(1, depth / `ramp_depth`), from distβ and the deepest crossing (`None`: touching
/// without crossing, depth 0), each with its gradient. At contact both terms are 0, so the
/// constraint meets the clear side's d − distα continuously; inside, the depth's gradient is
/// never zero, so there is a direction out even where distβ's vanishes (the paper's Fig. 4).
/// `ramp_depth` is [`TranscriptionSettings::ramp_depth`].
pub fn guide_ramp(beta: (f64, Vec3, Vec3), depth: Option<(f64, Vec3, Vec3)>, ramp_depth: f64) -> (f64, Vec3, Vec3) {
    let (db, ba, bb) = beta;
    let Some((d, da, dbb)) = depth else {
        return (0.0, Vec3::ZERO, Vec3::ZERO);
    };
    if d >= ramp_depth {
        return (d + db, da + ba, dbb + bb);
    }
    let chi = d / ramp_depth;
    // ∂(χ distβ) = χ ∂distβ + distβ ∂depth / ramp_depth.
    let w = 1.0 + db / ramp_depth;
    (d + chi * db, da * w + ba * chi, dbb * w + bb * chi)
}

/// c = d − distα and its gradient for a closest pair clear of the mesh.
fn clear_piece(c: &SegmentClearance, d_req: f64) -> (f64, Vec3, Vec3) {
    let (ga, gb) = c.gradient();
    (d_req - c.distance, -ga, -gb)
}

/// How the sub-step chords of a group are queried (`Transcription::classify_chords`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Chords {
    /// Every chord is farther than the reach: no query.
    Clear,
    /// Every chord is farther than d + `kink_reach` (which only an evaluation with derivatives,
    /// screening beyond it, asks): each is constrained against the triangle nearest the group's
    /// axis instead of its own nearest. Such a row is far from active, a guard against a long QP
    /// step through a wall; its triangle is within the group's width of the true nearest, and
    /// feasibility (evaluations at the reach d) never comes here. On a fine mesh proving which
    /// triangle is a far chord's nearest is costly, and one query per group does it (see
    /// docs/experiments.md).
    Far(u32),
    /// Each chord is gathered alone.
    Near,
}

/// For each interval between consecutive `knots`, the guide segments it covers (see
/// `Transcription`'s `guide_spans`): each knot is placed on its nearest guide segment, searching
/// forward from the previous knot's so the spans follow the guide in order.
pub fn guide_spans(guide: &[Vec3], knots: &[Vec3]) -> Vec<(usize, usize)> {
    let segs = guide.len().saturating_sub(1);
    if segs == 0 {
        return Vec::new();
    }
    let mut at = Vec::with_capacity(knots.len());
    let mut from = 0;
    for &p in knots {
        let k = (from..segs)
            .map(|k| (k, distance_to_segment(p, guide[k], guide[k + 1])))
            .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)))
            .map_or(from, |(k, _)| k);
        at.push(k);
        from = k;
    }
    at.windows(2).map(|w| (w[0].saturating_sub(1), (w[1] + 1).min(segs - 1))).collect()
}

/// A constrained segment of an interval i.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Segment {
    /// The paper's knot chord, from y_{i−1} to y_i.
    Knots,
    /// Flown mode: the chord from sub-step state k to k + 1.
    Chord(usize),
    /// Flown mode, with `gap_rows`: the gap from the last sub-step state Φ(y_{i−1}, u_i) to the
    /// knot y_i. The defect closes it at convergence (it is then a point that the last chord
    /// already constrains), but before that a knot can sit across a wall from where its
    /// interval ends, and nothing else would keep the closing defect from tunnelling through
    /// the wall; the planner adds these rows only in its fallback attempts
    /// (`solver.gap_fallback`, see docs/experiments.md).
    Gap,
}

impl Segment {
    /// The sub-step index of its first end point (a row's `chord`): 0 for the knot chord, k for
    /// chord k, the last sub-step's for the gap.
    pub(super) fn first(self, substeps: usize) -> usize {
        match self {
            Segment::Knots => 0,
            Segment::Chord(k) => k,
            Segment::Gap => substeps,
        }
    }
}

/// A candidate collision piece of one interval: what it constrains (a row's `key`), on which
/// segment, its value c and c's gradient at the segment's end points.
struct Piece {
    key: u64,
    segment: Segment,
    value: f64,
    ga: Vec3,
    gb: Vec3,
}

/// One interval's share of an evaluation.
struct IntervalRows {
    /// Φ(y_{i−1}, u_i), the rollout's end state.
    end: State,
    /// Its sensitivities (with derivatives).
    jac: Option<Jac>,
    /// The collision rows (with derivatives, pruned of near-duplicates; without, the violated
    /// ones).
    rows: Vec<CollisionRow>,
    /// The smallest clearance of its pieces minus the required distance, m.
    slack: f64,
    /// Σ c⁺ over every piece, before pruning.
    l1: f64,
    /// max c⁺.
    max_c: f64,
    /// The deadline had passed: no collision piece was evaluated.
    incomplete: bool,
}

/// The cost weights W = diag(1, 1, 10).
pub(crate) const W: [f64; 3] = [1.0, 1.0, 10.0];

/// [`Transcription::required_distance`] for a transcription in `mode` with sub-steps of `dt` s.
pub fn required_distance(mode: CollisionMode, p: &VehicleParams, d_min: f64, dt: f64) -> f64 {
    match mode {
        CollisionMode::Paper => d_min,
        CollisionMode::Flown => {
            let a_max = 2.0 * (p.thrust_max + p.hover_thrust()) / p.mass;
            d_min + a_max * dt * dt / 8.0 + 1e-3
        }
    }
}

/// One linearized collision constraint `value + grad · dx ≤ 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionRow {
    /// c = d − dist_Lref, m (positive when violated).
    pub value: f64,
    /// Sparse gradient with respect to x.
    pub grad: Vec<(usize, f64)>,
    /// Interval (1-based).
    pub interval: usize,
    /// What the row constrains within its interval: the triangle index (flown mode), or a
    /// contact chord's key; 0 for the paper's single row.
    pub key: u64,
    /// The sub-step chord (its first sub-step index) the row is on.
    pub chord: usize,
    /// ∂c/∂p of each sub-step state position p the row depends on through the interval's
    /// rollout, by sub-step index (flown mode, with derivatives): the weights that carry its
    /// multiplier into the rollout's curvature (`hessian`). Empty where c depends on knots only.
    pub through_rollout: Vec<(usize, [f64; 3])>,
}

/// Everything the SQP needs at one point.
#[derive(Debug, Clone, Default)]
pub struct Evaluation {
    /// J(x).
    pub cost: f64,
    /// ∇J(x) (only with derivatives).
    pub cost_grad: Vec<f64>,
    /// The 10 N defects.
    pub defects: Vec<f64>,
    /// Their Jacobian as triplets (only with derivatives).
    pub defect_jac: Vec<(usize, usize, f64)>,
    /// Collision constraints within the screening distance (all violated ones included).
    pub collisions: Vec<CollisionRow>,
    /// Σ|h| + Σ max(c, 0).
    pub l1_violation: f64,
    /// max(|h|, c⁺).
    pub max_violation: f64,
    /// max |h| (dynamics defects only).
    pub max_defect: f64,
    /// max c⁺ (collision constraints only), m.
    pub max_collision: f64,
    /// Smallest clearance of a constrained segment minus its required distance (m); +∞ when
    /// all are beyond the screen.
    pub min_slack: f64,
    /// The transcription's deadline passed during this evaluation and some intervals' collision
    /// constraints were skipped: nothing about feasibility can be concluded from it.
    pub incomplete: bool,
}

/// A transcribed planning problem.
#[derive(Debug, Clone)]
pub struct Transcription<'a> {
    /// Vehicle parameters.
    pub params: &'a VehicleParams,
    /// The environment.
    pub env: &'a Environment,
    /// N.
    pub n: usize,
    /// Interval length tf / N, s.
    pub h: f64,
    /// RK4 sub-steps per interval.
    pub substeps: usize,
    /// Start hover.
    pub(crate) y0: State,
    /// Goal hover y_f.
    pub(crate) yf: State,
    /// Required clearance d_min, m.
    pub(crate) d_min: f64,
    /// Constraint placement.
    pub(crate) mode: CollisionMode,
    /// The measure on a segment in contact.
    pub(crate) contact: Contact,
    /// L_ref,i: the initial guess's chord of each interval.
    pub(crate) refs: Vec<(Vec3, Vec3)>,
    /// The collision-free guide path (the refined path). In flown mode a sub-step chord in
    /// contact takes as L_ref the guide segment nearest its midpoint, so −distβ pulls it back
    /// toward known free space; empty means "use `refs`".
    pub(crate) guide: Vec<Vec3>,
    /// Flown mode: also constrain each interval's gap segment (see `Segment::Gap`) where it
    /// crosses the mesh.
    pub gap_rows: bool,
    /// Per interval, the guide segments (first, last index) its guess covers, one more on each
    /// side: a chord in contact is pulled toward the part of the guide it is meant to fly, not
    /// toward a nearer leg of the path on the far side of a wall. Empty: the whole guide.
    pub(crate) guide_spans: Vec<(usize, usize)>,
    /// Screening margin beyond the required distance, m.
    pub(crate) screen: f64,
    /// Flown mode: sub-step chords tested together before each is gathered alone. A group
    /// whose enclosing capsule (the segment from its first to its last sub-step point, widened
    /// by the farthest point between) keeps clear of the reach has no candidate triangle on any
    /// of its chords, so one query replaces several; one that keeps clear of d +
    /// `tuning.kink_reach` constrains each chord against the triangle nearest the capsule's
    /// axis (see `Chords::Far`). Rows within d + `tuning.kink_reach` and the violations do not
    /// depend on it (0 or 1 turns it off).
    pub chord_group: usize,
    /// Past this instant, evaluations skip the remaining collision queries and say so
    /// ([`Evaluation::incomplete`]), so that a time limit is not overrun by a whole evaluation.
    pub(crate) deadline: Option<std::time::Instant>,
    /// Which collision rows each interval contributes, and the contact ramp
    /// (`[solver.transcription]`).
    pub(crate) tuning: TranscriptionSettings,
}

impl Transcription<'_> {
    /// Maps `f` over the intervals 1..=N, in parallel when there is enough work per call to pay
    /// for it (N × sub-steps ≥ `tuning.parallel_work`); the result is gathered in interval
    /// order either way, so it never depends on the thread count.
    pub(crate) fn map_intervals<T: Send>(&self, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
        if self.n * self.substeps >= self.tuning.parallel_work {
            (1..=self.n).into_par_iter().map(f).collect()
        } else {
            (1..=self.n).map(f).collect()
        }
    }

    /// N_opt = 13 N − 10.
    pub fn dim(&self) -> usize {
        13 * self.n - 10
    }

    /// Column of u_i (i = 1..=N).
    pub fn u_col(&self, i: usize) -> usize {
        3 * (i - 1)
    }

    /// Column of y_j, for the free knots j = 1..N−1.
    pub fn y_col(&self, j: usize) -> Option<usize> {
        (j >= 1 && j < self.n).then(|| 3 * self.n + 10 * (j - 1))
    }

    /// u_i from x.
    pub fn control(&self, x: &[f64], i: usize) -> Control {
        let c = self.u_col(i);
        [x[c], x[c + 1], x[c + 2]]
    }

    /// y_j from x (j = 0 and j = N are the fixed hovers).
    pub fn state(&self, x: &[f64], j: usize) -> State {
        match self.y_col(j) {
            Some(c) => std::array::from_fn(|k| x[c + k]),
            None if j == 0 => self.y0,
            None => self.yf,
        }
    }

    /// Packs controls and free knots into x.
    pub fn pack(&self, controls: &[Control], states: &[State]) -> Vec<f64> {
        let mut x = vec![0.0; self.dim()];
        for (i, u) in controls.iter().enumerate() {
            x[3 * i..3 * i + 3].copy_from_slice(u);
        }
        for j in 1..self.n {
            let c = self.y_col(j).expect("free knot");
            x[c..c + 10].copy_from_slice(&states[j]);
        }
        x
    }

    /// Typical magnitudes of a step in each variable, for the trust region: 1 m, 1 m/s, 0.1 rad,
    /// 5 N.
    pub fn scales(&self) -> Vec<f64> {
        let mut s = vec![1.0; self.dim()];
        for i in 1..=self.n {
            let c = self.u_col(i);
            s[c..c + 3].copy_from_slice(&[0.1, 0.1, 5.0]);
        }
        for j in 1..self.n {
            let c = self.y_col(j).expect("free knot");
            s[c..c + 10].copy_from_slice(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 5.0]);
        }
        s
    }

    /// Variable bounds from the vehicle's state and control bounds.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let (ulo, uhi) = self.params.control_bounds();
        let (ylo, yhi) = self.params.state_bounds();
        let mut lo = vec![f64::NEG_INFINITY; self.dim()];
        let mut hi = vec![f64::INFINITY; self.dim()];
        for i in 1..=self.n {
            let c = self.u_col(i);
            lo[c..c + 3].copy_from_slice(&ulo);
            hi[c..c + 3].copy_from_slice(&uhi);
        }
        for j in 1..self.n {
            let c = self.y_col(j).expect("free knot");
            lo[c..c + 10].copy_from_slice(&ylo);
            hi[c..c + 10].copy_from_slice(&yhi);
        }
        (lo, hi)
    }

    /// The required distance on a constrained segment: d_min on knot chords; on sub-step chords
    /// d_min plus the flown curve's deviation bound |a|max·dt²/8, with |a| ≤ 2 (T_max + m g)/m
    /// (thrust, gravity, and drag at most their sum at any reachable speed), plus 1 mm for the
    /// RK4 error.
    pub fn required_distance(&self) -> f64 {
        required_distance(self.mode, self.params, self.d_min, self.h / self.substeps as f64)
    }

    /// The guide segment nearest `p` among those interval i's guess covers (all of them
    /// without `guide_spans`), if there is a guide.
    fn guide_segment(&self, i: usize, p: Vec3) -> Option<(Vec3, Vec3)> {
        let (lo, hi) = self.guide_spans.get(i - 1).copied().unwrap_or((0, usize::MAX));
        self.guide
            .windows(2)
            .enumerate()
            .filter(|(k, _)| (lo..=hi).contains(k))
            .map(|(_, w)| (distance_to_segment(p, w[0], w[1]), (w[0], w[1])))
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map(|(_, seg)| seg)
    }

    /// c and its gradient (∂/∂a, ∂/∂b) for segment `ab` of interval i whose closest pair with
    /// the mesh is `c`: d − distα when clear; in contact, d + distβ (`guide`), d + the deepest
    /// crossing's depth (`depth`), or d + the ramp of both (`guide-ramp`, [`guide_ramp`]).
    pub(super) fn segment_piece(
        &self,
        i: usize,
        c: &SegmentClearance,
        d_req: f64,
        a: Vec3,
        b: Vec3,
    ) -> (f64, Vec3, Vec3) {
        if c.distance > 0.0 {
            return clear_piece(c, d_req);
        }
        match self.contact {
            Contact::Guide => {
                let (ra, rb) = self.contact_ref(i, a, b);
                let (db, ga, gb) = dist_beta(a, b, ra, rb);
                (d_req + db, ga, gb)
            }
            Contact::Depth => match self.env.segment_depth(a, b) {
                Some((depth, ga, gb, _)) => (d_req + depth, ga, gb),
                // Touching without crossing: depth 0.
                None => (d_req, Vec3::ZERO, Vec3::ZERO),
            },
            Contact::GuideRamp => {
                let (ra, rb) = self.contact_ref(i, a, b);
                let depth = self.env.segment_depth(a, b).map(|(d, ga, gb, _)| (d, ga, gb));
                let (v, ga, gb) = guide_ramp(dist_beta(a, b, ra, rb), depth, self.tuning.ramp_depth);
                (d_req + v, ga, gb)
            }
        }
    }

    /// c for segment `ab` against one triangle whose closest pair is `c`: d − distα when clear,
    /// d + the crossing depth when it crosses (the per-triangle piece of `depth`).
    fn triangle_piece(&self, id: u32, c: &SegmentClearance, d_req: f64, a: Vec3, b: Vec3) -> (f64, Vec3, Vec3) {
        if c.distance > 0.0 {
            return clear_piece(c, d_req);
        }
        match crate::env::geometry::crossing_depth(a, b, self.env.triangle(id)) {
            Some((depth, ga, gb)) => (d_req + depth, ga, gb),
            None => (d_req, Vec3::ZERO, Vec3::ZERO),
        }
    }

    /// L_ref for a segment of interval i in contact: the interval's guess chord (paper mode), or
    /// the guide segment nearest the segment's midpoint (flown mode), so −distβ pulls it back
    /// toward known free space.
    pub(super) fn contact_ref(&self, i: usize, a: Vec3, b: Vec3) -> (Vec3, Vec3) {
        match self.mode {
            CollisionMode::Paper => self.refs[i - 1],
            CollisionMode::Flown => self.guide_segment(i, (a + b) * 0.5).unwrap_or(self.refs[i - 1]),
        }
    }

    /// Interval i's defect Jacobian as triplets: ∂/∂y_{i−1} (when y_{i−1} is a variable), then
    /// ∂/∂u_i, then ∂/∂y_i = −I (when y_i is one), from the end state's sensitivities `jac`.
    /// With `zeros`, entries that happen to be zero are kept, for a structure that does not
    /// depend on x (`nlp::fixed`).
    pub(super) fn defect_blocks(&self, i: usize, jac: &Jac, zeros: bool, out: &mut Vec<(usize, usize, f64)>) {
        let row0 = 10 * (i - 1);
        let keep = |v: f64| zeros || v != 0.0;
        if let Some(col) = self.y_col(i - 1) {
            for r in 0..NY {
                out.extend((0..NY).filter(|&c| keep(jac.dy[r][c])).map(|c| (row0 + r, col + c, jac.dy[r][c])));
            }
        }
        let uc = self.u_col(i);
        for r in 0..NY {
            out.extend((0..NU).filter(|&c| keep(jac.du[r][c])).map(|c| (row0 + r, uc + c, jac.du[r][c])));
        }
        if let Some(col) = self.y_col(i) {
            out.extend((0..NY).map(|r| (row0 + r, col + r, -1.0)));
        }
    }

    /// The end points of interval i's `segment`, from the interval's first and last knots
    /// `yp`, `yi` and its sub-step `states`.
    pub(super) fn segment_ends(&self, segment: Segment, yp: &State, yi: &State, states: &[State]) -> (Vec3, Vec3) {
        match segment {
            Segment::Knots => (position(yp), position(yi)),
            Segment::Chord(k) => (position(&states[k]), position(&states[k + 1])),
            Segment::Gap => (position(&states[self.substeps]), position(yi)),
        }
    }

    /// The sparse gradient of a collision piece of interval i with respect to x, from its
    /// gradients `ga`, `gb` at the end points of its `segment`: the knots' positions (the knot
    /// chord), or sub-step states chained through the interval's sensitivities `jacs` to
    /// y_{i−1} and u_i (flown mode's chords and gap). Its columns depend on i alone, never on
    /// the values.
    pub(super) fn row_gradient(
        &self,
        i: usize,
        jacs: Option<&[Jac]>,
        segment: Segment,
        ga: Vec3,
        gb: Vec3,
    ) -> Vec<(usize, f64)> {
        let mut grad: Vec<(usize, f64)> = Vec::with_capacity(NY + NU);
        // The sub-step states of the segment's end points; the gap segment's far end is the
        // knot y_i itself, not a sub-step state: only its near end chains through the
        // sensitivities.
        let (ka, kb) = match segment {
            Segment::Knots => {
                for (j, g) in [(i - 1, ga), (i, gb)] {
                    if let Some(col) = self.y_col(j) {
                        grad.extend((0..3).map(|r| (col + r, g[r])));
                    }
                }
                return grad;
            }
            Segment::Chord(k) => (k, Some(k + 1)),
            Segment::Gap => (self.substeps, None),
        };
        let jacs = jacs.expect("flown rows need the interval's sensitivities");
        let ja = &jacs[ka];
        let jb = kb.map(|kb| &jacs[kb]);
        // ∂c/∂z_c = Σ_r ga_r ∂p_a,r/∂z_c + gb_r ∂p_b,r/∂z_c, straight into the row.
        let entry = |c: usize, f: fn(&Jac, usize, usize) -> f64| -> f64 {
            (0..3).map(|r| ga[r] * f(ja, r, c) + jb.map_or(0.0, |jb| gb[r] * f(jb, r, c))).sum()
        };
        if let Some(col) = self.y_col(i - 1) {
            grad.extend((0..NY).map(|c| (col + c, entry(c, |j, r, c| j.dy[r][c]))));
        }
        let uc = self.u_col(i);
        grad.extend((0..NU).map(|c| (uc + c, entry(c, |j, r, c| j.du[r][c]))));
        if jb.is_none() {
            if let Some(col) = self.y_col(i) {
                grad.extend((0..3).map(|r| (col + r, gb[r])));
            }
        }
        grad
    }

    /// J(x), and with `derivs` ∇J(x) (else an empty gradient).
    pub(super) fn cost(&self, x: &[f64], derivs: bool) -> (f64, Vec<f64>) {
        let uh = hover_control(self.params);
        let n = self.n as f64;
        let mut cost = 0.0;
        let mut grad = if derivs { vec![0.0; self.dim()] } else { Vec::new() };
        for i in 1..=self.n {
            let u = self.control(x, i);
            for k in 0..NU {
                let d = u[k] - uh[k];
                cost += W[k] * d * d / n;
                if derivs {
                    grad[self.u_col(i) + k] = 2.0 * W[k] * d / n;
                }
            }
        }
        (cost, grad)
    }

    /// The diagonal of ∇²J (upper triangle triplets).
    pub fn cost_hessian(&self) -> Vec<(usize, usize, f64)> {
        (1..=self.n)
            .flat_map(|i| (0..3).map(move |k| (3 * (i - 1) + k, 3 * (i - 1) + k, 2.0 * W[k] / self.n as f64)))
            .collect()
    }

    /// Per sub-step chord of an interval's `states`: is it certainly farther than `reach` from
    /// the mesh ([`Chords::Clear`]), or farther than `far` ([`Chords::Far`])? Decided per group
    /// of [`Transcription::chord_group`] chords.
    fn classify_chords(&self, states: &[State], reach: f64, far: f64) -> Vec<Chords> {
        let chords = states.len().saturating_sub(1);
        let mut class = vec![Chords::Near; chords];
        if self.chord_group < 2 {
            return class;
        }
        for k0 in (0..chords).step_by(self.chord_group) {
            if late_at(k0 / self.chord_group.max(1), self.deadline) {
                break; // the evaluation is reported incomplete
            }
            let k1 = (k0 + self.chord_group).min(chords);
            let (a, b) = (position(&states[k0]), position(&states[k1]));
            // Every chord of the group lies in the convex hull of its points, all within r of ab.
            let r = (k0 + 1..k1).map(|j| distance_to_segment(position(&states[j]), a, b)).fold(0.0, f64::max);
            let margin = 1e-9 * (1.0 + reach + r);
            if far < reach {
                if self.env.segment_within(a, b, far + r + margin) {
                    continue;
                }
                let q = Gather { max_dist: reach + r + margin, band: 0.0, band_within: f64::INFINITY, cap: 1 };
                let c = match self.env.segment_triangles_gather(a, b, &q, None).first() {
                    Some(&(id, _)) => Chords::Far(id),
                    None => Chords::Clear,
                };
                class[k0..k1].fill(c);
            } else if !self.env.segment_within(a, b, reach + r + margin) {
                class[k0..k1].fill(Chords::Clear);
            }
        }
        class
    }

    /// Evaluates cost, defects and collision constraints; with `derivs`, their derivatives too.
    /// Intervals are processed in parallel and gathered in order: the result does not depend on
    /// the thread count.
    pub fn evaluate(&self, x: &[f64], derivs: bool) -> Evaluation {
        let n = self.n;
        let (cost, cost_grad) = self.cost(x, derivs);
        let mut ev =
            Evaluation { cost, cost_grad, defects: vec![0.0; 10 * n], min_slack: f64::INFINITY, ..Default::default() };
        let d_req = self.required_distance();
        let reach = if derivs { d_req + self.screen } else { d_req };
        let per: Vec<IntervalRows> = self.map_intervals(|i| self.evaluate_interval(x, i, derivs, d_req, reach));
        ev.incomplete = per.iter().any(|it| it.incomplete);
        for (k, it) in per.into_iter().enumerate() {
            let i = k + 1;
            let yi = self.state(x, i);
            for r in 0..NY {
                let d = it.end[r] - yi[r];
                ev.defects[10 * k + r] = d;
                ev.l1_violation += d.abs();
                ev.max_defect = ev.max_defect.max(d.abs());
            }
            if let Some(jac) = it.jac {
                self.defect_blocks(i, &jac, false, &mut ev.defect_jac);
            }
            ev.l1_violation += it.l1;
            ev.max_collision = ev.max_collision.max(it.max_c);
            ev.min_slack = ev.min_slack.min(it.slack);
            ev.collisions.extend(it.rows);
        }
        ev.max_violation = ev.max_defect.max(ev.max_collision);
        ev
    }

    /// Interval i's rollout and collision rows: its pieces within `reach` (the required
    /// distance `d_req`, plus the screen with derivatives) from the paper's or the flown row
    /// builder, the most violated piece of each key, and their rows.
    fn evaluate_interval(&self, x: &[f64], i: usize, derivs: bool, d_req: f64, reach: f64) -> IntervalRows {
        let (yp, u) = (self.state(x, i - 1), self.control(x, i));
        // The rollout itself stops at the deadline (an interval of millions of sub-steps takes
        // seconds): the evaluation is then incomplete, its defect unknown.
        let rolled = if derivs {
            rk4_interval_until(self.params, &yp, &u, self.h, self.substeps, self.deadline)
                .map(|r| (r.states, Some(r.jacobians)))
        } else {
            rk4_states_until(self.params, &yp, &u, self.h, self.substeps, self.deadline).map(|s| (s, None))
        };
        let Some((states, jacs)) = rolled else {
            let (rows, slack) = (Vec::new(), f64::INFINITY);
            let jac = derivs.then(Jac::identity);
            return IntervalRows { end: yp, jac, rows, slack, l1: 0.0, max_c: 0.0, incomplete: true };
        };
        let end = *states.last().expect("non-empty");
        let jac = jacs.as_ref().map(|j| *j.last().expect("non-empty"));
        if self.deadline.is_some_and(|d| std::time::Instant::now() >= d) {
            let (rows, slack) = (Vec::new(), f64::INFINITY);
            return IntervalRows { end, jac, rows, slack, l1: 0.0, max_c: 0.0, incomplete: true };
        }
        let yi = self.state(x, i);
        let mut pieces = match self.mode {
            CollisionMode::Paper => self.paper_pieces(i, &yp, &yi, d_req, reach),
            CollisionMode::Flown => self.flown_pieces(i, &yp, &yi, &states, d_req, reach),
        };
        if self.deadline.is_some_and(|d| std::time::Instant::now() >= d) {
            let (rows, slack) = (Vec::new(), f64::INFINITY);
            return IntervalRows { end, jac, rows, slack, l1: 0.0, max_c: 0.0, incomplete: true };
        }
        let first = |p: &Piece| p.segment.first(self.substeps);
        pieces
            .sort_unstable_by(|x, y| x.key.cmp(&y.key).then(y.value.total_cmp(&x.value)).then(first(x).cmp(&first(y))));
        pieces.dedup_by_key(|p| p.key);
        let (mut rows, slack) = self.rows_of(i, pieces, jacs.as_deref(), derivs);
        // Violation sums over every piece, before near-duplicates leave the QP.
        let l1: f64 = rows.iter().map(|r| r.value.max(0.0)).sum();
        let max_c = rows.iter().map(|r| r.value).fold(0.0f64, f64::max);
        if derivs {
            rows = prune_parallel(rows, &self.tuning);
        }
        IntervalRows { end, jac, rows, slack, l1, max_c, incomplete: false }
    }

    /// The paper's piece of interval i: one, on the segment-mesh distance of its knot chord
    /// from `yp` to `yi`, if that is within `reach`.
    fn paper_pieces(&self, i: usize, yp: &State, yi: &State, d_req: f64, reach: f64) -> Vec<Piece> {
        let segment = Segment::Knots;
        let (a, b) = self.segment_ends(segment, yp, yi, &[]);
        let Some(c) = self.env.segment_clearance_within(a, b, reach) else {
            return Vec::new();
        };
        let (value, ga, gb) = self.segment_piece(i, &c, d_req, a, b);
        vec![Piece { key: 0, segment, value, ga, gb }]
    }

    /// Flown mode's pieces of interval i (sub-step `states` from `yp`, knot `yi`): one per
    /// nearby triangle, on the sub-step chord closest to it (the minimum over chords of a
    /// smooth function: constraining its argmin constrains them all at convergence, and every
    /// chord is evaluated again each iteration), counting for each chord its nearest triangle
    /// and those within `tuning.kink_band` of it; a chord in contact keeps its own −distβ piece
    /// (`guide`, `guide-ramp`); the gap (with `gap_rows`) only where it crosses the mesh.
    fn flown_pieces(&self, i: usize, yp: &State, yi: &State, states: &[State], d_req: f64, reach: f64) -> Vec<Piece> {
        let t = &self.tuning;
        let class = self.classify_chords(states, reach, d_req + t.kink_reach);
        let segments = (0..self.substeps).map(Segment::Chord).chain(self.gap_rows.then_some(Segment::Gap));
        let mut pieces = Vec::new();
        // The previous chord's nearest triangle: consecutive chords are centimetres apart,
        // so it bounds the next gather's cut tightly from the start.
        let mut hint: Option<u32> = None;
        // A chord counts its kink band only when its nearest triangle is within kink_reach.
        let query = Gather { max_dist: reach, band: t.kink_band, band_within: d_req + t.kink_reach, cap: t.kink_cap };
        for segment in segments {
            let (a, b) = self.segment_ends(segment, yp, yi, states);
            if let Segment::Chord(k) = segment {
                if late_at(k, self.deadline) {
                    break; // the evaluation is reported incomplete
                }
                match class[k] {
                    Chords::Clear => continue,
                    Chords::Far(id) => {
                        let c = self.env.segment_triangle_clearance(a, b, id);
                        if c.distance <= reach {
                            let (value, ga, gb) = clear_piece(&c, d_req);
                            pieces.push(Piece { key: u64::from(id), segment, value, ga, gb });
                        }
                        hint = Some(id);
                        continue;
                    }
                    Chords::Near => {}
                }
            }
            let near = self.env.segment_triangles_gather(a, b, &query, hint);
            hint = near.first().map(|f| f.0).or(hint);
            let in_contact = near.first().is_some_and(|f| f.1.distance == 0.0);
            if segment == Segment::Gap && !in_contact {
                // The gap only matters where it tunnels; near a wall it is no part of the flown
                // path and would only get in the way.
                continue;
            }
            if in_contact && matches!(self.contact, Contact::Guide | Contact::GuideRamp) {
                let (value, ga, gb) = self.segment_piece(i, &near[0].1, d_req, a, b);
                let key = u64::from(u32::MAX) + segment.first(self.substeps) as u64;
                pieces.push(Piece { key, segment, value, ga, gb });
            } else {
                for (id, c) in near {
                    let (value, ga, gb) = self.triangle_piece(id, &c, d_req, a, b);
                    pieces.push(Piece { key: u64::from(id), segment, value, ga, gb });
                }
            }
        }
        pieces
    }

    /// The collision rows of interval i's `pieces` (the violated ones alone, without
    /// gradients, unless `derivs`; the gradients through the rollout's sensitivities `jacs`),
    /// and the smallest clearance over all of them minus the required distance.
    fn rows_of(&self, i: usize, pieces: Vec<Piece>, jacs: Option<&[Jac]>, derivs: bool) -> (Vec<CollisionRow>, f64) {
        let mut rows = Vec::new();
        let mut slack = f64::INFINITY;
        for Piece { key, segment, value, ga, gb } in pieces {
            slack = slack.min(-value);
            let chord = segment.first(self.substeps);
            if !derivs {
                if value > 0.0 {
                    let (grad, through_rollout) = (Vec::new(), Vec::new());
                    rows.push(CollisionRow { value, grad, interval: i, key, chord, through_rollout });
                }
                continue;
            }
            let grad = self.row_gradient(i, jacs, segment, ga, gb);
            // The sub-step positions the row depends on through the rollout, with ∂c/∂p.
            let through_rollout = match segment {
                Segment::Knots => Vec::new(),
                Segment::Chord(k) => vec![(k, ga.to_array()), (k + 1, gb.to_array())],
                Segment::Gap => vec![(self.substeps, ga.to_array())],
            };
            rows.push(CollisionRow { value, grad, interval: i, key, chord, through_rollout });
        }
        (rows, slack)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::geometry::crossing_depth;

    /// The ramp measure of a segment against one triangle and a reference segment.
    fn ramp(a: Vec3, b: Vec3) -> (f64, Vec3, Vec3) {
        let tri = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(3.0, -1.0, 0.0), Vec3::new(-1.0, 3.0, 0.0)];
        let (ra, rb) = (Vec3::new(-1.0, 0.0, -0.5), Vec3::new(2.0, 0.0, -0.5));
        guide_ramp(dist_beta(a, b, ra, rb), crossing_depth(a, b, tri), TranscriptionSettings::default().ramp_depth)
    }

    #[test]
    fn the_guide_ramp_is_continuous_at_contact_and_its_gradient_matches_differences() {
        // A segment from below the triangle's plane, its upper end point at z: touching at 0.
        let at = |z: f64| ramp(Vec3::new(0.3, 0.4, -0.5), Vec3::new(0.5, 0.6, z));
        assert_eq!(at(-1e-9).0, 0.0);
        let (v, ..) = at(1e-9);
        assert!(v > 0.0 && v < 1e-5, "just crossing: {v}");
        // Past the ramp: the depth plus the whole distβ.
        let (v, ..) = at(0.2);
        let beta = dist_beta(
            Vec3::new(0.3, 0.4, -0.5),
            Vec3::new(0.5, 0.6, 0.2),
            Vec3::new(-1.0, 0.0, -0.5),
            Vec3::new(2.0, 0.0, -0.5),
        )
        .0;
        assert!((v - (0.2 + beta)).abs() < 1e-12, "{v} vs {}", 0.2 + beta);
        // Within the ramp and past it, the gradient matches central differences.
        for z in [2e-4, 5e-4, 0.05, 0.3] {
            let (a, b) = (Vec3::new(0.3, 0.4, -0.5), Vec3::new(0.5, 0.6, z));
            let (_, ga, gb) = ramp(a, b);
            let eps = 1e-8;
            for k in 0..3 {
                let mut e = Vec3::ZERO;
                e[k] = eps;
                let fa = (ramp(a + e, b).0 - ramp(a - e, b).0) / (2.0 * eps);
                let fb = (ramp(a, b + e).0 - ramp(a, b - e).0) / (2.0 * eps);
                assert!((fa - ga[k]).abs() < 1e-5 * (1.0 + ga[k].abs()), "z {z} ∂/∂a{k}: {} vs {fa}", ga[k]);
                assert!((fb - gb[k]).abs() < 1e-5 * (1.0 + gb[k].abs()), "z {z} ∂/∂b{k}: {} vs {fb}", gb[k]);
            }
        }
        // With the midpoint on the reference (distβ = 0, the paper's Fig. 4), the depth still
        // points out.
        let (a, b) = (Vec3::new(0.0, 0.0, -0.5 - 0.1), Vec3::new(1.0, 0.0, -0.5 + 0.1));
        let tri = [Vec3::new(0.5, -1.0, -2.0), Vec3::new(0.5, 1.0, -2.0), Vec3::new(0.5, 0.0, 2.0)];
        let depth = crossing_depth(a, b, tri);
        let beta = dist_beta(a, b, Vec3::new(-1.0, 0.0, -0.5), Vec3::new(2.0, 0.0, -0.5));
        let (v, ga, gb) = guide_ramp(beta, depth, TranscriptionSettings::default().ramp_depth);
        assert!(v > 0.0 && (ga.length() + gb.length()) > 0.5, "{v} {ga:?} {gb:?}");
    }
}
