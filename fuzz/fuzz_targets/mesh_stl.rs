//! STL bytes → triangle soup → environment. Beyond "no panic": a mesh that loads has only finite
//! vertices, indices in range, and every triangle the environment keeps is finite.
#![no_main]
use hoverplan::env::MeshFormat;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hoverplan::fuzz_checks::mesh(data, MeshFormat::Stl);
});
