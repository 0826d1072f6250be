//! plan.json text as `verify`, `view` and `plot` read it: accepted files have finite controls,
//! one per interval, and roadmap edges within the nodes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hoverplan::fuzz_checks::plan_file(data);
});
