//! Scenarios: a mesh, a start, a goal and the planner's settings, from a TOML or JSON file or
//! from one of the built-in worlds that echo the paper's Table I, or made in code
//! ([`ScenarioSettings::new`], then [`Scenario::load`] or [`Scenario::from_mesh`]).

mod assemble;
pub mod builtin;
mod error;
mod load;
mod path;
mod settings;

pub use crate::env::fmt_point;
pub use error::ScenarioError;
pub(crate) use load::validate_against;
pub use load::{write_scenario, Scenario};
pub(crate) use path::deadline_after;
pub use settings::ScenarioSettings;
