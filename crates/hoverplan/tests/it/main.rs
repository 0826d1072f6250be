//! Integration tests of the hoverplan library, in one binary.

mod loaders;
mod roadmap;
mod scenarios;
