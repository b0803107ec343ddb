//! Builds the FMUs' shared libraries (the `ftc-fmu`, `ftc-arm-fmu` and
//! `ftc-trajectory-fmu` cdylibs) in release, stripped, so that the packaging
//! library can embed them: a packaging tool then needs neither cargo nor the
//! source tree.
//!
//! They are built for the target being compiled and for every other platform
//! whose toolchain this machine has (or those `FTC_FMU_TARGETS` names);
//! `embedded.rs` in `OUT_DIR` lists what was built. Linux libraries are linked
//! for glibc 2.17 (the manylinux2014 floor) with cargo-zigbuild when it is on
//! the PATH, Apple ones with cargo-zigbuild, Windows ones with mingw-w64's
//! linker. A sanitizer build keeps the plain
//! linker (the sanitizer runtime is this toolchain's) and its own folder.

use std::env;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The oldest glibc a Linux library is linked for.
const GLIBC_FLOOR: &str = "2.17";

include!("src/targets.rs");

/// The targets `FTC_FMU_TARGETS=all` names.
fn known_targets() -> impl Iterator<Item = &'static str> {
    FOLDERS.iter().map(|&(target, _, _)| target)
}

const LIBRARIES: [&str; 3] = ["ftc_fmu", "ftc_arm_fmu", "ftc_trajectory_fmu"];

fn on_path(program: &str) -> bool {
    env::var_os("PATH")
        .is_some_and(|path| env::split_paths(&path).any(|folder| folder.join(program).is_file()))
}

/// The target folder of the build that runs this script: `OUT_DIR` is
/// `<target>/[<triple>/]<profile>/build/<package>/out`.
fn target_folder(out_dir: &Path, target: &str) -> PathBuf {
    let profile = out_dir
        .ancestors()
        .find(|folder| folder.file_name().is_some_and(|name| name == "build"))
        .and_then(Path::parent)
        .expect("OUT_DIR lies under <profile>/build");
    let above = profile.parent().expect("a profile folder has a parent");
    if above.file_name().is_some_and(|name| name == target) {
        above.parent().expect("a triple folder has a parent").into()
    } else {
        above.into()
    }
}

/// What a build for `target` needs that this machine lacks, if anything.
fn missing_toolchain(target: &str) -> Option<String> {
    let rustc = env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let installed = Command::new(rustc)
        .args(["--print", "target-libdir", "--target", target])
        .output()
        .ok()
        .filter(|output| output.status.success())
        .is_some_and(|output| Path::new(String::from_utf8_lossy(&output.stdout).trim()).is_dir());
    if !installed {
        return Some(format!("rustup target add {target}"));
    }
    if target.contains("windows") {
        return (!on_path("x86_64-w64-mingw32-gcc"))
            .then(|| "mingw-w64's linker (apt-get install mingw-w64)".into());
    }
    (!on_path("cargo-zigbuild")).then(|| "pip install ziglang cargo-zigbuild".into())
}

/// The targets to build: this build's first, then the others. `FTC_FMU_TARGETS`
/// names them (`all`, `none`, or triples separated by commas); unset, every
/// known target whose toolchain this machine has.
fn targets(host: &str, sanitized: bool) -> Vec<String> {
    let mut targets = vec![host.to_string()];
    if sanitized {
        return targets;
    }
    let requested = env::var("FTC_FMU_TARGETS").ok();
    let named: Vec<&str> = match requested.as_deref().map(str::trim) {
        None => {
            let mut available = Vec::new();
            for target in known_targets().filter(|t| *t != host) {
                match missing_toolchain(target) {
                    None => available.push(target),
                    Some(needs) => println!(
                        "cargo:warning=the FMUs get no {target} binary: it needs {needs} \
                         (FTC_FMU_TARGETS=none builds this machine's only)"
                    ),
                }
            }
            available
        }
        Some("all") => known_targets().collect(),
        Some("none") => Vec::new(),
        Some(list) => list
            .split(',')
            .map(str::trim)
            .filter(|t| !t.is_empty())
            .collect(),
    };
    for target in named {
        assert!(
            known_targets().any(|known| known == target),
            "FTC_FMU_TARGETS: {target} is not a target the FMUs are built for; expected `all`, \
             `none` or some of {}",
            known_targets().collect::<Vec<_>>().join(", ")
        );
        if !targets.iter().any(|t| t == target) {
            targets.push(target.to_string());
        }
    }
    targets
}

fn library_file(target: &str, library: &str) -> String {
    if target.contains("windows") {
        format!("{library}.dll")
    } else if target.contains("apple") {
        format!("lib{library}.dylib")
    } else {
        format!("lib{library}.so")
    }
}

/// Builds the three libraries for `target` into `folder`; the glibc floor
/// they were linked for, if any.
fn build(target: &str, folder: &Path, workspace: &Path, sanitized: bool) -> &'static str {
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let linux = target.ends_with("-linux-gnu");
    let apple = target.contains("apple");
    let zig = (linux || apple) && !sanitized && on_path("cargo-zigbuild");
    let (mut command, build_target, floor) = if zig {
        let mut command = Command::new("cargo-zigbuild");
        command.arg("zigbuild");
        let build_target = if linux {
            format!("{target}.{GLIBC_FLOOR}")
        } else {
            target.to_string()
        };
        (command, build_target, if linux { GLIBC_FLOOR } else { "" })
    } else {
        let mut command = Command::new(&cargo);
        command.arg("build");
        (command, target.to_string(), "")
    };
    if linux && !zig && !sanitized {
        println!(
            "cargo:warning=cargo-zigbuild is not on the PATH, so the FMU's {target} binary needs \
             this machine's glibc; `pip install ziglang cargo-zigbuild` gives the glibc {GLIBC_FLOOR} floor"
        );
    }
    if apple {
        // The oldest macOS the Rust target supports; zig's linker would
        // otherwise write its own, newer one.
        let oldest = if target.starts_with("aarch64") {
            "11.0"
        } else {
            "10.12"
        };
        command.env("MACOSX_DEPLOYMENT_TARGET", oldest);
    }
    command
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
        .arg(folder)
        .env("CARGO", &cargo)
        .env("CARGO_PROFILE_RELEASE_DEBUG", "false")
        .env("CARGO_PROFILE_RELEASE_STRIP", "symbols")
        // A lint pass (clippy) of this crate must not stand in for the build.
        .env_remove("RUSTC_WORKSPACE_WRAPPER");
    if !sanitized {
        // The libraries' flags are this script's, whatever the outer build
        // (a wheel's, say) passes: every outer build then shares one build.
        command
            .env_remove("CARGO_ENCODED_RUSTFLAGS")
            .env_remove("RUSTFLAGS");
    }
    let status = command
        .status()
        .unwrap_or_else(|e| panic!("cannot run the build of the FMU libraries for {target}: {e}"));
    assert!(
        status.success(),
        "building the FMUs' shared libraries for {target} failed{}",
        missing_toolchain(target)
            .map(|needs| format!(": it needs {needs}"))
            .unwrap_or_default()
    );
    floor
}

fn main() {
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = manifest_dir
        .parent()
        .expect("packaging/ is inside the workspace");
    println!("cargo:rerun-if-env-changed=PATH");
    println!("cargo:rerun-if-env-changed=FTC_FMU_TARGETS");
    // A target added by rustup changes this folder.
    let rustc = env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    if let Ok(output) = Command::new(rustc).args(["--print", "sysroot"]).output() {
        let sysroot = String::from_utf8_lossy(&output.stdout).trim().to_string();
        println!("cargo:rerun-if-changed={sysroot}/lib/rustlib");
    }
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
    let host = env::var("TARGET").expect("set by cargo");
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("set by cargo"));
    let sanitized = env::var("CARGO_ENCODED_RUSTFLAGS").is_ok_and(|f| f.contains("sanitizer"));
    // One folder for every profile of the outer build, since the libraries
    // are always built in release.
    let folder = target_folder(&out_dir, &host).join(if sanitized {
        "fmu-libraries-sanitized"
    } else {
        "fmu-libraries"
    });
    let mut embedded = String::from("&[\n");
    for (i, target) in targets(&host, sanitized).iter().enumerate() {
        let floor = build(target, &folder, workspace, sanitized);
        if i == 0 {
            println!("cargo:rustc-env=FTC_FMU_GLIBC_FLOOR={floor}");
        }
        let _ = writeln!(
            embedded,
            "    EmbeddedLibraries {{\n        target: {target:?},"
        );
        for (library, field) in LIBRARIES.iter().zip(["controller", "arm", "trajectory"]) {
            let binary = folder
                .join(target)
                .join("release")
                .join(library_file(target, library));
            assert!(binary.exists(), "{} was not built", binary.display());
            let _ = writeln!(embedded, "        {field}: include_bytes!({binary:?}),");
        }
        embedded.push_str("    },\n");
    }
    embedded.push(']');
    std::fs::write(out_dir.join("embedded.rs"), embedded).expect("OUT_DIR is writable");
}
