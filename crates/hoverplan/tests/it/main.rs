//! Integration tests of the hoverplan library, in one binary.

mod batch;
mod fuzz_replay;
mod guess;
#[cfg(feature = "ipopt")]
mod ipopt;
mod layers;
mod loaders;
mod min_time;
mod nlp;
mod plan;
mod properties;
mod qp;
mod regressions;
mod roadmap;
mod scenarios;
mod time_limit;
