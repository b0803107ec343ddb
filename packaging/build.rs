//! Builds the FMUs' shared libraries (the `ftc-fmu`, `ftc-arm-fmu` and
//! `ftc-trajectory-fmu` cdylibs) in release, stripped, for the target being compiled, so that the
//! packaging library can embed them: a packaging tool then needs neither cargo
//! nor the source tree.
//!
//! On Linux the library is linked for glibc 2.17 (the manylinux2014 floor) with
//! cargo-zigbuild when it is on the PATH, so that it loads on older hosts;
//! without it, for this machine's glibc. A sanitizer build keeps the plain
//! linker (the sanitizer runtime is this toolchain's).

use std::env;
use std::path::PathBuf;
use std::process::Command;

/// The oldest glibc the Linux library is linked for.
const GLIBC_FLOOR: &str = "2.17";

fn on_path(program: &str) -> bool {
    env::var_os("PATH")
        .is_some_and(|path| env::split_paths(&path).any(|folder| folder.join(program).is_file()))
}

fn main() {
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = manifest_dir
        .parent()
        .expect("packaging/ is inside the workspace");
    println!("cargo:rerun-if-env-changed=PATH");
    for input in [
        "crates/fmu",
        "crates/arm-fmu",
        "crates/trajectory-fmu",
        "crates/law",
        "crates/fmi2",
        "crates/fmi2-export",
        "crates/fmi3",
        "crates/fmi3-export",
        "crates/sim",
        "crates/dynamics",
        "Cargo.lock",
        "Cargo.toml",
    ] {
        // Relative to this package, so that a copy of the tree with its
        // target folder watches its own sources, not the original's.
        println!("cargo:rerun-if-changed=../{input}");
    }
    let target = env::var("TARGET").expect("set by cargo");
    let target_dir = PathBuf::from(env::var_os("OUT_DIR").expect("set by cargo")).join("fmu");
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let linux = target.ends_with("-linux-gnu");
    let sanitized = env::var("CARGO_ENCODED_RUSTFLAGS").is_ok_and(|f| f.contains("sanitizer"));
    let zig = linux && !sanitized && on_path("cargo-zigbuild");
    let (mut command, build_target, floor) = if zig {
        let mut command = Command::new("cargo-zigbuild");
        command.arg("zigbuild");
        (command, format!("{target}.{GLIBC_FLOOR}"), GLIBC_FLOOR)
    } else {
        let mut command = Command::new(&cargo);
        command.arg("build");
        (command, target.clone(), "")
    };
    if linux && !zig && !sanitized {
        println!(
            "cargo:warning=cargo-zigbuild is not on the PATH, so the FMU's binary needs this \
             machine's glibc; `pip install ziglang cargo-zigbuild` gives the glibc {GLIBC_FLOOR} floor"
        );
    }
    println!("cargo:rustc-env=FTC_FMU_GLIBC_FLOOR={floor}");
    let status = command
        .args([
            "--release",
            "--lib",
            "-p",
            "ftc-fmu",
            "-p",
            "ftc-arm-fmu",
            "-p",
            "ftc-trajectory-fmu",
            "--features",
            "ftc-arm-fmu/exports,ftc-trajectory-fmu/exports",
            "--target",
            &build_target,
        ])
        .arg("--manifest-path")
        .arg(workspace.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir)
        .env("CARGO", &cargo)
        .env("CARGO_PROFILE_RELEASE_DEBUG", "false")
        .env("CARGO_PROFILE_RELEASE_STRIP", "symbols")
        // A lint pass (clippy) of this crate must not stand in for the build.
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .status()
        .unwrap_or_else(|e| panic!("cannot run the build of the FMU libraries: {e}"));
    assert!(
        status.success(),
        "building the FMUs' shared libraries failed"
    );
    let (prefix, extension) = if target.contains("windows") {
        ("", "dll")
    } else if target.contains("apple") {
        ("lib", "dylib")
    } else {
        ("lib", "so")
    };
    for (library, variable) in [
        ("ftc_fmu", "FTC_FMU_BINARY"),
        ("ftc_arm_fmu", "FTC_ARM_BINARY"),
        ("ftc_trajectory_fmu", "FTC_TRAJECTORY_BINARY"),
    ] {
        let binary = target_dir
            .join(&target)
            .join("release")
            .join(format!("{prefix}{library}.{extension}"));
        assert!(binary.exists(), "{} was not built", binary.display());
        println!("cargo:rustc-env={variable}={}", binary.display());
    }
}
