//! The paper's initial guess: knots spread along the refined path by arc length, at hover.
//! A replaceable function: a dynamically consistent guess can take its place.

use crate::env::Vec3;
use crate::model::{hover_control, hover_state, Control, State, VehicleParams};
use crate::roadmap::path_length;

/// N hover controls and N + 1 hover knots at arc-length fractions j / N of `path`.
pub fn arc_length_guess(p: &VehicleParams, path: &[Vec3], n: usize) -> (Vec<Control>, Vec<State>) {
    let total = path_length(path);
    let at = |s: f64| -> Vec3 {
        let mut left = s;
        for w in path.windows(2) {
            let l = (w[1] - w[0]).length();
            if left <= l && l > 0.0 {
                return w[0] + (w[1] - w[0]) * (left / l);
            }
            left -= l;
        }
        *path.last().expect("a path has points")
    };
    let states = (0..=n).map(|j| hover_state(p, at(total * j as f64 / n as f64).to_array(), 0.0)).collect();
    (vec![hover_control(p); n], states)
}
