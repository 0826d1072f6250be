//! Integration tests of the hoverplan library, in one binary.

mod fuzz_replay;
mod loaders;
mod nlp;
mod roadmap;
mod scenarios;
mod time_limit;
