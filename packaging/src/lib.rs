//! Writes `FiniteTimeController.fmu`: the description and documentation for `n`
//! joints and the one shared library that serves every `n`, embedded in this
//! crate when it is compiled.

pub mod binaries;
pub mod documentation;

use binaries::PlatformBinary;
use documentation::index_html;
use ftc_fmi2::{library_extension, LIBRARY_EXTENSION, PLATFORM};
use ftc_fmu::description::{model_description, MODEL_NAME};
use ftc_fmu::variables::check_dof;
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// The controller's shared library for this build's platform, built in release
/// and stripped by the build script.
pub const SHARED_LIBRARY: &[u8] = include_bytes!(env!("FTC_FMU_BINARY"));

/// The oldest glibc [`SHARED_LIBRARY`] was linked for, where the build linked
/// it for one (Linux, with cargo-zigbuild).
pub fn glibc_floor() -> Option<&'static str> {
    Some(env!("FTC_FMU_GLIBC_FLOOR")).filter(|floor| !floor.is_empty())
}

/// Where the tool writes the FMU unless told otherwise (relative to the
/// working folder).
pub fn default_fmu_path() -> PathBuf {
    Path::new("out").join(format!("{MODEL_NAME}.fmu"))
}

/// Writes the FMU for `dof` joints around the embedded shared library to `out`.
pub fn write_fmu(dof: usize, out: &Path) -> Result<(), String> {
    write_fmu_with(dof, out, &[])
}

/// As [`write_fmu`], with binaries for other platforms beside the embedded one.
pub fn write_fmu_with(dof: usize, out: &Path, others: &[PlatformBinary]) -> Result<(), String> {
    check_dof(dof)?;
    for (i, other) in others.iter().enumerate() {
        if other.platform == PLATFORM || others[..i].iter().any(|o| o.platform == other.platform) {
            return Err(format!(
                "--binary {}: the FMU already has a {} binary",
                other.platform, other.platform
            ));
        }
    }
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
    let binary = |platform: &str, bytes| {
        let extension = library_extension(platform).unwrap_or(LIBRARY_EXTENSION);
        (
            format!("binaries/{platform}/{MODEL_NAME}.{extension}"),
            bytes,
            binary_options,
        )
    };
    let entries = [
        (
            "modelDescription.xml".into(),
            description.as_bytes(),
            options,
        ),
        binary(PLATFORM, SHARED_LIBRARY),
        (
            "documentation/index.html".into(),
            documentation.as_bytes(),
            options,
        ),
    ]
    .into_iter()
    .chain(others.iter().map(|o| binary(&o.platform, &o.bytes[..])));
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
