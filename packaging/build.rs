//! Builds the controller's shared library (the `ftc-fmu` cdylib) in release,
//! stripped, for the target being compiled, so that the packaging library can
//! embed it: a packaging tool then needs neither cargo nor the source tree.

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = manifest_dir
        .parent()
        .expect("packaging/ is inside the workspace");
    for input in ["crates/fmu", "crates/law", "crates/fmi2", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", workspace.join(input).display());
    }
    let target = env::var("TARGET").expect("set by cargo");
    let target_dir = PathBuf::from(env::var_os("OUT_DIR").expect("set by cargo")).join("fmu");
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(&cargo)
        .args([
            "build",
            "--release",
            "--lib",
            "-p",
            "ftc-fmu",
            "--target",
            &target,
        ])
        .arg("--manifest-path")
        .arg(workspace.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir)
        .env("CARGO_PROFILE_RELEASE_DEBUG", "false")
        .env("CARGO_PROFILE_RELEASE_STRIP", "symbols")
        // A lint pass (clippy) of this crate must not stand in for the build.
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .status()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", cargo.to_string_lossy()));
    assert!(
        status.success(),
        "building the ftc-fmu shared library failed"
    );
    let (prefix, extension) = if target.contains("windows") {
        ("", "dll")
    } else if target.contains("apple") {
        ("lib", "dylib")
    } else {
        ("lib", "so")
    };
    let binary = target_dir
        .join(&target)
        .join("release")
        .join(format!("{prefix}ftc_fmu.{extension}"));
    assert!(binary.exists(), "{} was not built", binary.display());
    println!("cargo:rustc-env=FTC_FMU_BINARY={}", binary.display());
}
