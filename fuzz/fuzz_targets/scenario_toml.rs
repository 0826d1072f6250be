//! Scenario toml text → validated settings; what validates survives a TOML round trip unchanged.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hoverplan::fuzz_checks::scenario(data, false);
});
