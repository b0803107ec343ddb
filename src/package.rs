//! Writes `FiniteTimeController.fmu`: the description and documentation for `n`
//! joints and the one shared library that serves every `n`.

use crate::fmu::description::{model_description, MODEL_NAME};
use crate::fmu::documentation::index_html;
use crate::fmu::variables::MAX_DOF;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;

/// The FMI platform folder of this build.
pub const PLATFORM: &str = if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
    "linux64"
} else if cfg!(all(target_os = "macos", target_pointer_width = "64")) {
    "darwin64"
} else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
    "win64"
} else {
    "unsupported"
};

pub const LIBRARY_EXTENSION: &str = std::env::consts::DLL_EXTENSION;

/// Where the packaging tool writes by default.
pub fn default_fmu_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/fmu")
        .join(format!("{MODEL_NAME}.fmu"))
}

/// The description for 2 joints kept in the repository.
pub fn kept_description_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription/modelDescription.xml")
}

/// The controller's shared library beside the running executable: where cargo
/// puts the cdylib built with a test or benchmark (target/<profile>/deps).
pub fn shared_library_beside_executable() -> Result<PathBuf, String> {
    let exe =
        std::env::current_exe().map_err(|e| format!("cannot find the running executable: {e}"))?;
    let name = format!(
        "lib{}.{LIBRARY_EXTENSION}",
        env!("CARGO_PKG_NAME").replace('-', "_")
    );
    let path = exe
        .parent()
        .map(|folder| folder.join(&name))
        .unwrap_or_default();
    if path.exists() {
        Ok(path)
    } else {
        Err(format!(
            "{} is missing: cargo builds it with the tests and benchmarks",
            path.display()
        ))
    }
}

/// Builds the controller's shared library in release with the cargo that runs
/// this program (or `cargo` on the PATH) and returns its path.
pub fn build_shared_library() -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let output = Command::new(&cargo)
        .args([
            "build",
            "--release",
            "--lib",
            "-p",
            env!("CARGO_PKG_NAME"),
            "--message-format=json-render-diagnostics",
            "--manifest-path",
        ])
        .arg(&manifest)
        .output()
        .map_err(|e| format!("cannot run {cargo}: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "{cargo} build --release --lib failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    let crate_name = env!("CARGO_PKG_NAME").replace('-', "_");
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|message| {
            message["reason"] == "compiler-artifact"
                && message["target"]["name"] == crate_name.as_str()
        })
        .flat_map(|message| message["filenames"].as_array().cloned().unwrap_or_default())
        .filter_map(|name| name.as_str().map(PathBuf::from))
        .find(|path| path.extension().is_some_and(|e| e == LIBRARY_EXTENSION))
        .ok_or_else(|| format!("{cargo} built no .{LIBRARY_EXTENSION} for {crate_name}"))
}

/// Writes the FMU for `dof` joints around `shared_library` to `out`.
pub fn write_fmu(dof: usize, shared_library: &Path, out: &Path) -> Result<(), String> {
    if dof == 0 || dof > MAX_DOF {
        return Err(format!(
            "--dof {dof}: the number of joints must be 1 to {MAX_DOF}"
        ));
    }
    let binary = std::fs::read(shared_library)
        .map_err(|e| format!("cannot read {}: {e}", shared_library.display()))?;
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    let file =
        std::fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let binary_options = options.unix_permissions(0o755);
    let (description, _) = model_description(dof);
    let documentation = index_html(dof);
    let entries: [(String, &[u8], SimpleFileOptions); 3] = [
        (
            "modelDescription.xml".into(),
            description.as_bytes(),
            options,
        ),
        (
            format!("binaries/{PLATFORM}/{MODEL_NAME}.{LIBRARY_EXTENSION}"),
            &binary,
            binary_options,
        ),
        (
            "documentation/index.html".into(),
            documentation.as_bytes(),
            options,
        ),
    ];
    let fail = |e: &dyn std::fmt::Display| format!("writing {}: {e}", out.display());
    for (name, bytes, options) in entries {
        zip.start_file(name, options).map_err(|e| fail(&e))?;
        zip.write_all(bytes).map_err(|e| fail(&e))?;
    }
    // The binary finds modelDescription.xml beside this folder.
    zip.add_directory("resources/", options)
        .map_err(|e| fail(&e))?;
    zip.finish().map_err(|e| fail(&e))?;
    Ok(())
}
