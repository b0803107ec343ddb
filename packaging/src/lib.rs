//! Writes the FMUs: `FiniteTimeController.fmu` (the description and
//! documentation for `n` joints and the one shared library that serves every
//! `n`), `FiniteTimeController3.fmu` (the same library as an FMI 3.0 FMU whose
//! master chooses `n`), `ArmPlant.fmu` (an arm's package in its resources) and
//! `JointTrajectory.fmu` (a trajectory in its resources), around the shared
//! libraries embedded in this crate when it is compiled; and SSP files of a
//! system of them ([`ssp`]).

pub mod binaries;
pub mod documentation;
pub mod platforms;
pub mod ssp;

use binaries::PlatformBinary;
use documentation::index_html;
use ftc_arm_fmu::description::model_description as plant_description;
use ftc_arm_fmu::variables::{MODEL_NAME as ARM_MODEL_NAME, PACKAGE_FILE};
use ftc_arm_fmu::PlantPackage;
use ftc_dynamics::ChainDefinition;
use ftc_fmu::description::{model_description_for, MODEL_NAME, NOMINAL_MODEL_FILE};
use ftc_fmu::fmi3::description::{
    model_description_of as fmi3_description, MODEL_NAME as FMI3_MODEL_NAME,
};
use ftc_fmu::fmi3::Form;
use ftc_fmu::variables::check_dof;
use ftc_sim::arm::ArmDefinition;
use ftc_sim::reference::Trajectory;
use ftc_trajectory_fmu::{
    model_description as trajectory_description, MODEL_NAME as TRAJECTORY_MODEL_NAME,
    TRAJECTORY_FILE,
};
use platforms::{fmi2_binaries, fmi2_platforms, fmi3_binaries, library_extension, Library};
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// The oldest glibc this build's own libraries were linked for, where the
/// build linked them for one (Linux, with cargo-zigbuild).
pub fn glibc_floor() -> Option<&'static str> {
    Some(env!("FTC_FMU_GLIBC_FLOOR")).filter(|floor| !floor.is_empty())
}

/// Where the tool writes the FMU unless told otherwise (relative to the
/// working folder).
pub fn default_fmu_path() -> PathBuf {
    Path::new("out").join(format!("{MODEL_NAME}.fmu"))
}

/// Where the tool writes an arm FMU unless told otherwise.
pub fn default_plant_path() -> PathBuf {
    Path::new("out").join(format!("{ARM_MODEL_NAME}.fmu"))
}

/// Where the tool writes a trajectory FMU unless told otherwise.
pub fn default_trajectory_path() -> PathBuf {
    Path::new("out").join(format!("{}.fmu", ftc_trajectory_fmu::MODEL_NAME))
}

/// Where the tool writes the FMI 3.0 FMU unless told otherwise.
pub fn default_fmu3_path() -> PathBuf {
    Path::new("out").join(format!("{FMI3_MODEL_NAME}.fmu"))
}

/// Where the tool writes the FMI 3.0 FMU of scalars for `n` joints unless
/// told otherwise.
pub fn default_fmu3_scalars_path(n: usize) -> PathBuf {
    Path::new("out").join(format!("{FMI3_MODEL_NAME}_scalars_{n}dof.fmu"))
}

/// The FMI 3.0 controller FMU, as the bytes of its archive: its description
/// (the number of joints is its structural parameter `n`) and the embedded
/// shared library, which exports the FMI 3.0 functions beside the FMI 2.0 ones.
pub fn controller_fmu3() -> Result<Vec<u8>, String> {
    archive(&controller3_entries(Form::arrays(None)))
}

/// The FMI 3.0 controller FMU whose description declares every per-joint
/// variable element by element for `n` joints (`n` fixed), for masters that
/// read FMI 3.0 arrays as scalars; the same binary.
pub fn controller_fmu3_scalars(n: usize) -> Result<Vec<u8>, String> {
    check_dof(n)?;
    archive(&controller3_entries(Form::scalars(n)))
}

/// The FMI 3.0 controller FMU with `chain` as its packaged nominal model (as
/// [`controller_fmu_with_model`] packages it): `n` is then fixed at the
/// chain's joints and `inertia_estimate` starts at 2.
pub fn controller_fmu3_with_model(
    chain: &ChainDefinition,
    urdf_folder: &Path,
) -> Result<Vec<u8>, String> {
    let (dof, model) = nominal_model_entries(chain, urdf_folder)?;
    let mut entries = controller3_entries(Form::arrays(Some(dof)));
    entries.extend(model);
    archive(&entries)
}

fn controller3_entries(form: Form) -> Vec<Entry<'static>> {
    let (description, _) = fmi3_description(form);
    let mut entries = vec![Entry::file(
        "modelDescription.xml",
        description.into_bytes(),
    )];
    entries.extend(
        fmi3_binaries(Library::Controller)
            .into_iter()
            .map(|(tuple, bytes)| Entry::binary(FMI3_MODEL_NAME, tuple, bytes.into())),
    );
    entries
}

/// The entries of `library`'s binaries in an FMI 2.0 FMU of `model`.
fn fmi2_entries<'a>(model: &'a str, library: Library) -> impl Iterator<Item = Entry<'a>> + 'a {
    fmi2_binaries(library)
        .into_iter()
        .map(move |(folder, bytes)| Entry::binary(model, folder, bytes))
}

/// Writes the FMU for `dof` joints around the embedded shared library to `out`.
pub fn write_fmu(dof: usize, out: &Path) -> Result<(), String> {
    write_fmu_with(dof, out, &[])
}

/// As [`write_fmu`], with binaries for other platforms beside the embedded ones.
pub fn write_fmu_with(dof: usize, out: &Path, others: &[PlatformBinary]) -> Result<(), String> {
    write_file(out, &controller_fmu(dof, others)?)
}

/// The controller FMU for `dof` joints, as the bytes of its archive, with
/// binaries for other platforms beside the embedded ones.
pub fn controller_fmu(dof: usize, others: &[PlatformBinary]) -> Result<Vec<u8>, String> {
    check_dof(dof)?;
    archive(&controller_entries(dof, false, others)?)
}

/// Writes the controller FMU with `chain` as its packaged nominal model (see
/// [`controller_fmu_with_model`]) to `out`.
pub fn write_fmu_with_model(
    chain: &ChainDefinition,
    urdf_folder: &Path,
    out: &Path,
) -> Result<(), String> {
    write_file(out, &controller_fmu_with_model(chain, urdf_folder, &[])?)
}

/// The controller FMU for the joints of `chain`, with the chain as its
/// nominal model: its URDF file (read from `urdf_folder`) and its definition
/// in `resources/`, and `inertia_estimate` starting at 2.
pub fn controller_fmu_with_model(
    chain: &ChainDefinition,
    urdf_folder: &Path,
    others: &[PlatformBinary],
) -> Result<Vec<u8>, String> {
    let (dof, model) = nominal_model_entries(chain, urdf_folder)?;
    let mut entries = controller_entries(dof, true, others)?;
    entries.extend(model);
    archive(&entries)
}

/// The number of joints of `chain` and the resources that carry it: its URDF
/// file (read from `urdf_folder`) and its definition. The model is built here
/// first, so that a file the FMU could not read is refused now, with the same
/// message.
fn nominal_model_entries(
    chain: &ChainDefinition,
    urdf_folder: &Path,
) -> Result<(usize, Vec<Entry<'static>>), String> {
    let dof = chain
        .load(urdf_folder)
        .map_err(|e| format!("the nominal model: {e}"))?
        .joints
        .len();
    check_dof(dof)?;
    let mut chain = chain.clone();
    let urdf = urdf_entry(&mut chain.file, urdf_folder)?;
    let json = serde_json::to_string_pretty(&chain).expect("a chain always serializes");
    let definition = Entry::file(
        &format!("resources/{NOMINAL_MODEL_FILE}"),
        json.into_bytes(),
    );
    Ok((dof, vec![urdf, definition]))
}

fn controller_entries(
    dof: usize,
    packaged_model: bool,
    others: &[PlatformBinary],
) -> Result<Vec<Entry<'_>>, String> {
    for (i, other) in others.iter().enumerate() {
        let embedded = fmi2_platforms().contains(&other.platform.as_str());
        if embedded || others[..i].iter().any(|o| o.platform == other.platform) {
            return Err(format!(
                "--binary {}: the FMU already has a {} binary",
                other.platform, other.platform
            ));
        }
    }
    let (description, _) = model_description_for(dof, packaged_model);
    let documentation = index_html(dof);
    let mut entries = vec![
        Entry::file("modelDescription.xml", description.into_bytes()),
        Entry::file("documentation/index.html", documentation.into_bytes()),
    ];
    entries.extend(fmi2_entries(MODEL_NAME, Library::Controller));
    entries.extend(
        others
            .iter()
            .map(|o| Entry::binary(MODEL_NAME, &o.platform, o.bytes.as_slice().into())),
    );
    Ok(entries)
}

/// The URDF file `file` names, read from `folder`, as an entry of
/// `resources/` under its own name; `file` becomes that name.
fn urdf_entry(file: &mut String, folder: &Path) -> Result<Entry<'static>, String> {
    let source = folder.join(&*file);
    let bytes = std::fs::read(&source)
        .map_err(|e| format!("cannot read the URDF {}: {e}", source.display()))?;
    let name = source
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| "arm.urdf".into());
    *file = name.clone();
    Ok(Entry::file(&format!("resources/{name}"), bytes))
}

/// Writes the arm FMU of `package` to `out` (see [`plant_fmu`]).
pub fn write_plant_fmu(
    package: &PlantPackage,
    urdf_folder: &Path,
    out: &Path,
) -> Result<(), String> {
    write_file(out, &plant_fmu(package, urdf_folder)?)
}

/// An arm FMU for `package`: its description, the embedded arm library, and
/// the package in `resources/` with the URDF file it names, read from
/// `urdf_folder`.
pub fn plant_fmu(package: &PlantPackage, urdf_folder: &Path) -> Result<Vec<u8>, String> {
    archive(&plant_entries(package, urdf_folder)?)
}

/// Writes the arm FMU for `package` unpacked into `folder`, as
/// [`plant_fmu`] would archive it but with this machine's library only, for
/// a master here that loads it from there (`ftc_master::Fmu::open`). The
/// library is written only when `folder` does not hold it yet: it is the
/// same for every package, and a library loaded from it stays valid while
/// the package beside it is rewritten.
pub fn write_plant_folder(
    package: &PlantPackage,
    urdf_folder: &Path,
    folder: &Path,
) -> Result<(), String> {
    let (platform, library) = platforms::this_machine(Library::Arm);
    let binary = Entry::binary(ARM_MODEL_NAME, platform, library.into());
    let path = folder.join(&binary.name);
    if !std::fs::metadata(&path).is_ok_and(|m| m.len() == library.len() as u64) {
        write_file(&path, library)?;
    }
    for entry in plant_files(package, urdf_folder)? {
        write_file(&folder.join(&entry.name), &entry.bytes)?;
    }
    Ok(())
}

/// The arm FMU's entries: every platform's library, then its files.
fn plant_entries(
    package: &PlantPackage,
    urdf_folder: &Path,
) -> Result<Vec<Entry<'static>>, String> {
    let mut entries: Vec<Entry> = fmi2_entries(ARM_MODEL_NAME, Library::Arm).collect();
    entries.extend(plant_files(package, urdf_folder)?);
    Ok(entries)
}

/// The arm FMU's files beside its libraries: the URDF file a URDF arm names,
/// the description and the package.
fn plant_files(package: &PlantPackage, urdf_folder: &Path) -> Result<Vec<Entry<'static>>, String> {
    let mut package = package.clone();
    let mut entries = Vec::new();
    if let ArmDefinition::Urdf { chain, .. } = &mut package.arm {
        entries.push(urdf_entry(&mut chain.file, urdf_folder)?);
    }
    let (description, _) = plant_description(&package);
    let json = serde_json::to_string_pretty(&package).expect("a package always serializes");
    entries.push(Entry::file(
        "modelDescription.xml",
        description.into_bytes(),
    ));
    entries.push(Entry::file(
        &format!("resources/{PACKAGE_FILE}"),
        json.into_bytes(),
    ));
    Ok(entries)
}

/// Writes the trajectory FMU of `trajectory` to `out`.
pub fn write_trajectory_fmu(trajectory: &Trajectory, out: &Path) -> Result<(), String> {
    write_file(out, &trajectory_fmu(trajectory)?)
}

/// A trajectory FMU: its description, the embedded trajectory library, and
/// the trajectory in `resources/`.
pub fn trajectory_fmu(trajectory: &Trajectory) -> Result<Vec<u8>, String> {
    use ftc_sim::reference::Reference;
    check_dof(trajectory.dof())?;
    let (description, _) = trajectory_description(trajectory.dof());
    let json = serde_json::to_string_pretty(trajectory).expect("a trajectory always serializes");
    let mut entries = vec![
        Entry::file("modelDescription.xml", description.into_bytes()),
        Entry::file(&format!("resources/{TRAJECTORY_FILE}"), json.into_bytes()),
    ];
    entries.extend(fmi2_entries(TRAJECTORY_MODEL_NAME, Library::Trajectory));
    archive(&entries)
}

/// One file of an FMU or SSP archive.
struct Entry<'a> {
    name: String,
    bytes: std::borrow::Cow<'a, [u8]>,
    executable: bool,
}

impl<'a> Entry<'a> {
    fn file(name: &str, bytes: Vec<u8>) -> Self {
        Entry {
            name: name.into(),
            bytes: bytes.into(),
            executable: false,
        }
    }

    fn binary(model: &str, platform: &str, bytes: std::borrow::Cow<'a, [u8]>) -> Self {
        let extension = library_extension(platform);
        Entry {
            name: format!("binaries/{platform}/{model}.{extension}"),
            bytes,
            executable: true,
        }
    }
}

/// Writes `bytes` to `out`, creating its folder.
pub fn write_file(out: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    std::fs::write(out, bytes).map_err(|e| format!("cannot write {}: {e}", out.display()))
}

/// A zip archive of `entries`, in memory.
fn archive(entries: &[Entry]) -> Result<Vec<u8>, String> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    // The fastest deflate level: an archive is written for every run of a
    // campaign.
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(1));
    let fail = |e: &dyn std::fmt::Display| format!("writing an archive: {e}");
    for entry in entries {
        let options = if entry.executable {
            options.unix_permissions(0o755)
        } else {
            options
        };
        zip.start_file(entry.name.as_str(), options)
            .map_err(|e| fail(&e))?;
        zip.write_all(&entry.bytes).map_err(|e| fail(&e))?;
    }
    // A binary finds modelDescription.xml beside this folder.
    if !entries.iter().any(|e| e.name.starts_with("resources/")) {
        zip.add_directory("resources/", options)
            .map_err(|e| fail(&e))?;
    }
    Ok(zip.finish().map_err(|e| fail(&e))?.into_inner())
}
