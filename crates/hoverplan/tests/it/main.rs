//! Integration tests of the hoverplan library, in one binary.

mod loaders;
mod nlp;
mod roadmap;
mod scenarios;
