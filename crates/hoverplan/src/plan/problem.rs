//! The NLP of a plan, built in one place: [`Problem`] takes a scenario's settings and
//! environment (and, for a receding-horizon replan, another horizon) to the multiple-shooting
//! [`Transcription`] around a refined path, and makes its first iterate by the chosen initial
//! guess.

use super::descent::Clearance;
use super::guess::{arc_length_guess, tracking_guess};
use crate::env::{Environment, Vec3};
use crate::model::{hover_state, position, Control, State};
use crate::nlp::transcription::{guide_spans, required_distance};
use crate::nlp::{InitialGuess, Transcription};
use crate::scenario::{Scenario, ScenarioSettings};
use std::time::Instant;

/// An NLP's first iterate: N controls and N + 1 knots.
pub type Guess = (Vec<Control>, Vec<State>);

/// The builder of a plan's NLP: the scenario's vehicle, integrator, clearance and solver
/// settings over a horizon of N intervals from a start state to a hover, with the initial guess
/// to make.
///
/// `Problem::of(&scenario).build(&refined)` is the scenario's NLP around a refined path from its
/// configured guess; `.with_guess(InitialGuess::Paper)` before `build` makes it from the paper's.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    set: &'a ScenarioSettings,
    env: &'a Environment,
    /// N, the number of intervals.
    n: usize,
    /// The flight time, s.
    tf: f64,
    /// The interval length, s.
    h: f64,
    /// The start state.
    y0: State,
    /// The end hover.
    yf: State,
    /// The guess [`Problem::initial_guess`] and [`Problem::build`] make.
    guess: InitialGuess,
    /// No round of the effort guess's descent starts after this.
    guess_deadline: Option<Instant>,
    /// Whether the gap segments carry collision rows.
    gap_rows: bool,
}

impl<'a> Problem<'a> {
    /// The problem `set` poses on `env`: `horizon_steps` intervals of `final_time / horizon_steps`
    /// from the start hover to the goal hover, the configured `solver.initial_guess`, no gap rows.
    pub fn new(set: &'a ScenarioSettings, env: &'a Environment) -> Self {
        let p = &set.vehicle;
        let n = set.horizon_steps;
        Problem {
            set,
            env,
            n,
            tf: set.final_time,
            h: set.final_time / n as f64,
            y0: hover_state(p, set.start, 0.0),
            yf: hover_state(p, set.goal, 0.0),
            guess: set.solver.initial_guess,
            guess_deadline: None,
            gap_rows: false,
        }
    }

    /// The scenario's own problem ([`Problem::new`] on its settings and environment).
    pub fn of(scenario: &'a Scenario) -> Self {
        Self::new(&scenario.settings, &scenario.env)
    }

    /// Another horizon: `n` intervals of `h` s (a flight time of n h) from `y0` to the hover `yf`
    /// (a receding-horizon replan's).
    pub fn horizon(self, n: usize, h: f64, y0: State, yf: State) -> Self {
        Problem { n, tf: n as f64 * h, h, y0, yf, ..self }
    }

    /// Makes `guess` the initial guess.
    pub fn with_guess(self, guess: InitialGuess) -> Self {
        Problem { guess, ..self }
    }

    /// No round of the effort guess's descent starts after `deadline` (it then returns the
    /// commands of its last round).
    pub fn guess_deadline(self, deadline: Option<Instant>) -> Self {
        Problem { guess_deadline: deadline, ..self }
    }

    /// Whether the gap segments carry collision rows (the planner's fallback attempts).
    pub fn gap_rows(self, gap_rows: bool) -> Self {
        Problem { gap_rows, ..self }
    }

    /// The first iterate along `refined` by the chosen guess.
    pub fn initial_guess(&self, refined: &[Vec3]) -> Guess {
        let set = self.set;
        let p = &set.vehicle;
        let (n, h) = (self.n, self.h);
        let substeps = set.integrator.substeps(h);
        match self.guess {
            InitialGuess::Paper => arc_length_guess(p, refined, n),
            InitialGuess::Tracking => {
                tracking_guess(p, refined, n, self.tf, substeps, &self.y0, None, self.guess_deadline)
            }
            InitialGuess::Effort => {
                let d_req = required_distance(set.solver.collision, p, set.d_min, h / substeps as f64);
                let clear = Clearance { env: self.env, distance: d_req, deadline: self.guess_deadline };
                tracking_guess(p, refined, n, self.tf, substeps, &self.y0, Some(clear), self.guess_deadline)
            }
        }
    }

    /// The NLP around `refined` and its initial guess (by the chosen guess), packed.
    pub fn build(&self, refined: &[Vec3]) -> (Transcription<'a>, Vec<f64>) {
        let (controls, states) = self.initial_guess(refined);
        self.build_from(refined, &controls, states)
    }

    /// The NLP of `controls.len()` intervals around the collision-free `guide` path, with the
    /// first iterate `controls` and `states` (N + 1 knots, the last replaced by the end hover,
    /// which is fixed whatever the guess reached), packed. L_ref is the chord of each interval
    /// of `states`.
    pub fn build_from(
        &self,
        guide: &[Vec3],
        controls: &[Control],
        mut states: Vec<State>,
    ) -> (Transcription<'a>, Vec<f64>) {
        let set = self.set;
        let (h, yf) = (self.h, self.yf);
        if let Some(last) = states.last_mut() {
            *last = yf;
        }
        let knots: Vec<Vec3> = states.iter().map(position).collect();
        let refs: Vec<(Vec3, Vec3)> = knots.windows(2).map(|w| (w[0], w[1])).collect();
        let tr = Transcription {
            params: &set.vehicle,
            env: self.env,
            n: controls.len(),
            h,
            substeps: set.integrator.substeps(h),
            y0: self.y0,
            yf,
            d_min: set.d_min,
            mode: set.solver.collision,
            contact: set.solver.contact,
            refs,
            guide: guide.to_vec(),
            gap_rows: self.gap_rows,
            guide_spans: guide_spans(guide, &knots),
            screen: set.solver.screen_margin,
            chord_group: 8,
            deadline: None,
            tuning: set.solver.transcription,
        };
        let x0 = tr.pack(controls, &states);
        (tr, x0)
    }
}
