//! Links IPOPT's C interface when the `ipopt` feature is on; does nothing otherwise.

fn main() {
    #[cfg(feature = "ipopt")]
    link_ipopt();
}

/// Finds IPOPT with pkg-config and links its shared library alone: it names its own
/// dependencies (MUMPS, LAPACK, BLAS, gfortran), whose linker names (`liblapack.so`, …) Debian
/// only installs with their -dev packages, so the .pc file's full list would not link. (Debian
/// also ships `libipopt.a`; static linking would need that whole Fortran tool chain.)
#[cfg(feature = "ipopt")]
fn link_ipopt() {
    let lib =
        pkg_config::Config::new().atleast_version("3.11").cargo_metadata(false).probe("ipopt").unwrap_or_else(|e| {
            panic!(
                "the `ipopt` feature needs IPOPT's C interface (IpStdCInterface.h, libipopt) visible to pkg-config \
             (Debian: apt-get install coinor-libipopt-dev): {e}"
            )
        });
    for dir in &lib.link_paths {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    println!("cargo:rustc-link-lib=dylib=ipopt");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
}
