//! The FMUs' binaries on users' systems: every platform they ship for
//! embedded and checked (the glibc a Linux binary needs, the exports, the
//! architecture, the oldest macOS), the Windows and ARM Linux binaries run in
//! the closed loop, and binaries from elsewhere added only when they are what
//! they claim to be.

use ftc_packaging::binaries::{
    glibc_versions_needed, macos_minimum, missing_functions, slices, PlatformBinary,
};
use ftc_packaging::glibc_floor;
use ftc_packaging::platforms::{fmi2_binaries, fmi3_binaries, Library, EMBEDDED};
use object::{Architecture, Object};
use std::io::Read;
use std::path::Path;
use std::process::Command;

const LIBRARIES: [(&str, Library); 3] = [
    ("the controller's", Library::Controller),
    ("the arm's", Library::Arm),
    ("the trajectory's", Library::Trajectory),
];

/// The FMU is at most this large with every platform's binary in it.
const FMU_SIZE_LIMIT: usize = 8 << 20;

const INSTALL_HINT: &str = "sh tests/install.sh installs the Rust targets, mingw-w64 and \
                            cargo-zigbuild the other platforms' binaries need; then rebuild";

#[test]
fn every_platform_the_fmus_ship_for_is_embedded() {
    let targets: Vec<&str> = EMBEDDED.iter().map(|e| e.target).collect();
    for target in [
        "x86_64-unknown-linux-gnu",
        "aarch64-unknown-linux-gnu",
        "x86_64-pc-windows-gnu",
        "x86_64-apple-darwin",
        "aarch64-apple-darwin",
    ] {
        assert!(
            targets.contains(&target),
            "no {target} binary embedded (only {targets:?}): {INSTALL_HINT}"
        );
    }
}

/// manylinux2014: the Linux binary loads wherever glibc 2.17 or newer is.
const GLIBC_FLOOR: [u32; 2] = [2, 17];

#[test]
fn the_linux_binaries_need_at_most_glibc_2_17() {
    assert_eq!(
        glibc_floor(),
        Some("2.17"),
        "the FMU's binary was linked for this machine's glibc: put cargo-zigbuild on the \
         PATH (pip install -r tests/python/requirements.txt) and rebuild"
    );
    for (name, library) in LIBRARIES {
        for (tuple, binary) in fmi3_binaries(library) {
            if !tuple.ends_with("-linux") {
                continue;
            }
            let needed = glibc_versions_needed(binary).unwrap();
            assert!(
                !needed.is_empty(),
                "{name} {tuple} binary names no glibc version"
            );
            let newest = needed.iter().max().unwrap();
            assert!(
                newest.as_slice() <= GLIBC_FLOOR.as_slice(),
                "{name} {tuple} binary needs GLIBC_{}",
                newest
                    .iter()
                    .map(u32::to_string)
                    .collect::<Vec<_>>()
                    .join(".")
            );
        }
    }
}

/// What a darwin binary was checked for, since none can be run here: the
/// architecture of its tuple and the oldest macOS the Rust target supports.
#[test]
fn the_apple_binaries_are_for_their_architecture_and_load_on_old_macos() {
    for (name, library) in LIBRARIES {
        for (tuple, binary) in fmi3_binaries(library) {
            let (architecture, oldest) = match tuple {
                "x86_64-darwin" => (Architecture::X86_64, (10, 12)),
                "aarch64-darwin" => (Architecture::Aarch64, (11, 0)),
                _ => continue,
            };
            let file = object::File::parse(binary).unwrap();
            assert_eq!(file.architecture(), architecture, "{name} {tuple} binary");
            let minimum = macos_minimum(binary).unwrap();
            assert!(
                minimum <= oldest,
                "{name} {tuple} binary needs macOS {minimum:?}, newer than {oldest:?}"
            );
        }
        let (_, universal) = fmi2_binaries(library)
            .into_iter()
            .find(|(folder, _)| *folder == "darwin64")
            .expect("a darwin64 binary");
        let parts = slices(&universal).unwrap();
        let thin: Vec<&[u8]> = fmi3_binaries(library)
            .into_iter()
            .filter(|(tuple, _)| tuple.ends_with("-darwin"))
            .map(|(_, bytes)| bytes)
            .collect();
        assert_eq!(
            parts, thin,
            "{name} darwin64 file holds both Apple binaries as they are"
        );
    }
}

#[test]
fn the_embedded_binaries_export_every_fmi_function() {
    for (name, library) in LIBRARIES {
        for (folder, binary) in fmi2_binaries(library) {
            PlatformBinary::checked(folder, binary.to_vec(), &format!("{name} {folder} binary"))
                .unwrap();
        }
    }
    // The controller's binary is the FMI 3.0 FMU's too, on every platform;
    // the others export no fmi3 function.
    for (tuple, binary) in fmi3_binaries(Library::Controller) {
        assert_eq!(
            missing_functions(binary, &ftc_fmi3::FUNCTIONS).unwrap(),
            Vec::<&str>::new(),
            "the controller's {tuple} binary"
        );
    }
    assert_eq!(
        missing_functions(EMBEDDED[0].arm, &ftc_fmi3::FUNCTIONS)
            .unwrap()
            .len(),
        ftc_fmi3::FUNCTIONS.len()
    );
}

#[test]
fn binaries_that_are_not_what_they_claim_are_refused() {
    let elf = EMBEDDED[0].controller.to_vec();
    let wrong_format = PlatformBinary::checked("win64", elf.clone(), "x.dll").unwrap_err();
    assert!(
        wrong_format.contains("win64 needs a 64-bit Pe"),
        "{wrong_format}"
    );
    let wrong_architecture =
        PlatformBinary::checked("aarch64-linux", elf.clone(), "x.so").unwrap_err();
    assert!(
        wrong_architecture.contains("a 64-bit Elf file for X86_64; aarch64-linux needs a 64-bit Elf shared library for Aarch64"),
        "{wrong_architecture}"
    );
    let unknown = PlatformBinary::checked("linux32", elf, "x.so").unwrap_err();
    assert!(
        unknown.contains("expected linux64, aarch64-linux, win64 or darwin64"),
        "{unknown}"
    );
    let garbage = PlatformBinary::checked("win64", b"MZ not really".to_vec(), "y.dll").unwrap_err();
    assert!(garbage.contains("y.dll: not a shared library"), "{garbage}");
    // A real shared library, but not an FMU: every missing function is named.
    let libm = std::fs::read("/lib/x86_64-linux-gnu/libm.so.6").unwrap();
    let not_an_fmu = PlatformBinary::checked("linux64", libm, "libm.so.6").unwrap_err();
    assert!(
        not_an_fmu.contains("does not export 34 of the 34 FMI 2.0 functions: fmi2GetTypesPlatform"),
        "{not_an_fmu}"
    );
}

#[test]
fn the_tool_refuses_a_binary_for_the_wrong_platform_or_a_second_one() {
    let folder = tempfile::tempdir().unwrap();
    let elf = folder.path().join("libftc.so");
    std::fs::write(&elf, EMBEDDED[0].controller).unwrap();
    let package = |binary: String| {
        Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
            .args(["package", "--out"])
            .arg(folder.path().join("x.fmu"))
            .args(["--binary", &binary])
            .output()
            .unwrap()
    };
    for (binary, reason) in [
        (
            format!("win64={}", elf.display()),
            "win64 needs a 64-bit Pe shared library",
        ),
        (
            format!("linux64={}", elf.display()),
            "the FMU already has a linux64 binary",
        ),
        (
            format!("darwin64={}", elf.display()),
            "darwin64 needs a 64-bit MachO shared library for X86_64 or Aarch64",
        ),
        ("darwin64".to_string(), "expected PLATFORM=PATH"),
        (
            "win64=/no/such/file.dll".to_string(),
            "cannot read /no/such/file.dll",
        ),
    ] {
        let output = package(binary.clone());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{binary} was accepted");
        assert!(stderr.contains(reason), "{binary}: {stderr}");
    }
    assert!(!folder.path().join("x.fmu").exists());
}

/// The platform folders of the FMU archive `bytes`, and each binary's size.
fn binaries_in(bytes: &[u8]) -> Vec<(String, u64)> {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut found = Vec::new();
    for i in 0..archive.len() {
        let mut file = archive.by_index(i).unwrap();
        if let Some(rest) = file.name().strip_prefix("binaries/") {
            let folder = rest.split('/').next().unwrap().to_string();
            let mut content = Vec::new();
            file.read_to_end(&mut content).unwrap();
            found.push((folder, content.len() as u64));
        }
    }
    found
}

fn package(arguments: &[&str], out: &Path) -> (String, Vec<u8>) {
    let output = Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
        .arg("package")
        .args(arguments)
        .arg("--out")
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{arguments:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    (
        String::from_utf8(output.stdout).unwrap(),
        std::fs::read(out).unwrap(),
    )
}

/// `package` puts every platform in, says which, and the FMU stays under 8 MB;
/// the FMUs of an SSP file carry the same.
#[test]
fn every_fmu_carries_every_platform_and_says_which() {
    let folder = tempfile::tempdir().unwrap();
    let fmi2 = ["linux64", "aarch64-linux", "win64", "darwin64"];
    let fmi3 = [
        "x86_64-linux",
        "aarch64-linux",
        "x86_64-windows",
        "x86_64-darwin",
        "aarch64-darwin",
    ];
    let cases: [(&[&str], &[&str]); 4] = [
        (&[], &fmi2),
        (&["--dof", "7"], &fmi2),
        (&["--fmi", "3"], &fmi3),
        (
            &["--plant", "examples/scenarios/two_link_sines.json"],
            &fmi2,
        ),
    ];
    for (arguments, platforms) in cases {
        let (said, bytes) = package(arguments, &folder.path().join("x.fmu"));
        assert!(
            said.contains(&format!("binaries for {}", platforms.join(", "))),
            "{arguments:?}: {said}"
        );
        let folders: Vec<String> = binaries_in(&bytes).into_iter().map(|(f, _)| f).collect();
        assert_eq!(folders, platforms, "{arguments:?}");
        assert!(
            bytes.len() <= FMU_SIZE_LIMIT,
            "{arguments:?}: the FMU has {} bytes",
            bytes.len()
        );
    }
    let (_, ssp) = package(
        &["--system", "examples/scenarios/two_link_sines.json"],
        &folder.path().join("x.ssp"),
    );
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(ssp)).unwrap();
    let names: Vec<String> = archive.file_names().map(str::to_string).collect();
    let fmus: Vec<&String> = names.iter().filter(|n| n.ends_with(".fmu")).collect();
    assert_eq!(fmus.len(), 3);
    for name in fmus {
        let mut bytes = Vec::new();
        archive
            .by_name(name)
            .unwrap()
            .read_to_end(&mut bytes)
            .unwrap();
        let folders: Vec<String> = binaries_in(&bytes).into_iter().map(|(f, _)| f).collect();
        assert_eq!(folders, fmi2, "{name} in the SSP file");
    }
}

/// The Windows binaries under Wine and the ARM Linux ones under qemu-user,
/// loaded by a C master built for each and coupled in the closed loop of an
/// SSP file's three FMUs: the torques equal the Linux binaries' to 1e-12 N m
/// (Windows' C runtime rounds some functions differently), for each form of
/// resource URI a Windows master hands.
#[test]
fn the_windows_and_arm_binaries_run_the_closed_loop() {
    let work = tempfile::tempdir().unwrap();
    let output = Command::new("python3")
        .arg("tests/platforms/run.py")
        .arg(env!("CARGO_BIN_EXE_finite-time-controller"))
        .arg("examples/scenarios/two_link_sines.json")
        .arg(work.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for run in [
        "win64 (resource URI file:///Z:/...)",
        "win64 (resource URI file:/Z:/...)",
        "win64 (resource URI file://localhost/Z:/...)",
        "aarch64-linux (resource URI file:///...)",
    ] {
        assert!(said.contains(run), "no {run} run: {said}");
    }
}
