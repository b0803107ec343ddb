//! A co-simulation master for FMI 2.0 FMUs: unpacks an `.fmu`, reads its
//! description (fmi-schema), loads its binary and instantiates it; couples
//! several ([`system`]), also as an SSP file describes them ([`ssp`]). FMI 3.0
//! co-simulation FMUs are loaded and called one instance at a time ([`fmi3`]).

pub mod ffi;
pub mod fmi3;
mod slave;
pub mod ssp;
pub mod system;

pub use slave::{CallError, FmuState, LogRecord, Slave};
pub use system::{Component, Connection, Coupling, Member, Port, System, SystemError};

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription};
use ftc_fmi2::{LIBRARY_EXTENSION, PLATFORM};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// An unpacked, loaded FMU. Instances borrow it.
pub struct Fmu {
    // Dropped in this order: the library before the folder it was loaded from.
    library: ffi::Library,
    description: Fmi2ModelDescription,
    /// For each output's value reference, the value references of the inputs
    /// it depends on directly (`None`: on all of them).
    feedthrough: HashMap<u32, Option<Vec<u32>>>,
    root: Root,
}

/// The folder an FMU was loaded from: one it was unpacked into, removed with
/// it, or one its caller unpacked.
enum Root {
    Unpacked(tempfile::TempDir),
    Given(PathBuf),
}

impl Root {
    fn path(&self) -> &Path {
        match self {
            Root::Unpacked(folder) => folder.path(),
            Root::Given(folder) => folder,
        }
    }
}

impl Fmu {
    /// Unpacks the archive at `path` into a temporary folder, removed with
    /// the FMU, and loads it from there.
    pub fn load(path: &Path) -> Result<Fmu, String> {
        let root = unpacked(path, "fmu-")?;
        Fmu::from_root(Root::Unpacked(root), path)
    }

    /// Loads an FMU unpacked into `folder` (its `modelDescription.xml`,
    /// `binaries/` and `resources/`), left in place. A library already loaded
    /// from the same file is shared, not loaded again.
    pub fn open(folder: &Path) -> Result<Fmu, String> {
        Fmu::from_root(Root::Given(folder.to_path_buf()), folder)
    }

    fn from_root(root: Root, path: &Path) -> Result<Fmu, String> {
        let description_path = root.path().join("modelDescription.xml");
        let text = std::fs::read_to_string(&description_path)
            .map_err(|e| format!("{}: no modelDescription.xml: {e}", path.display()))?;
        let description: Fmi2ModelDescription = text.parse().map_err(|e| {
            format!(
                "{}: modelDescription.xml does not parse: {e:?}",
                path.display()
            )
        })?;
        let co_simulation = description
            .co_simulation
            .as_ref()
            .ok_or_else(|| format!("{}: not a co-simulation FMU", path.display()))?;
        let binary: PathBuf = root.path().join("binaries").join(PLATFORM).join(format!(
            "{}.{LIBRARY_EXTENSION}",
            co_simulation.model_identifier
        ));
        let library = ffi::Library::open(&binary)?;
        let feedthrough = output_dependencies(&text, &description)
            .map_err(|e| format!("{}: ModelStructure: {e}", path.display()))?;
        Ok(Fmu {
            library,
            description,
            feedthrough,
            root,
        })
    }

    pub fn description(&self) -> &Fmi2ModelDescription {
        &self.description
    }

    /// The raw FMI functions, for calls the safe [`Slave`] methods cannot make
    /// (NULL pointers, mismatched counts) in tests of an FMU's robustness.
    pub fn functions(&self) -> &ffi::Functions {
        &self.library.functions
    }

    /// The inputs output `value_reference` depends on directly, as the
    /// description's ModelStructure says: `None` when it depends on all of
    /// them (no `dependencies` attribute) or is not an output.
    pub fn direct_inputs_of(&self, value_reference: u32) -> Option<Vec<u32>> {
        self.feedthrough.get(&value_reference).cloned().flatten()
    }

    pub fn guid(&self) -> &str {
        &self.description.guid
    }

    /// `file://` URI of the unpacked resources folder.
    pub fn resource_uri(&self) -> String {
        let path = self.root.path().join("resources");
        let mut uri = String::from("file://");
        for byte in path.to_string_lossy().bytes() {
            match byte {
                b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                    uri.push(byte as char)
                }
                _ => uri.push_str(&format!("%{byte:02X}")),
            }
        }
        uri
    }

    pub fn value_reference(&self, name: &str) -> Result<u32, String> {
        self.description
            .model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.value_reference)
            .ok_or_else(|| format!("the FMU has no variable {name}"))
    }

    pub fn value_references(&self, names: &[&str]) -> Result<Vec<u32>, String> {
        names
            .iter()
            .map(|name| self.value_reference(name))
            .collect()
    }

    /// The value references of `base[1]` to `base[n]`.
    pub fn element_references(&self, base: &str, n: usize) -> Result<Vec<u32>, String> {
        (1..=n)
            .map(|i| self.value_reference(&format!("{base}[{i}]")))
            .collect()
    }

    /// How many input variables are elements of the array-style variable `base`
    /// (`base[1]`, `base[2]`, ...): the length of a vector input.
    pub fn input_len(&self, base: &str) -> usize {
        let prefix = format!("{base}[");
        self.description
            .model_variables
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input && v.name.starts_with(&prefix))
            .count()
    }

    pub fn instantiate(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Slave<'_>, CallError> {
        Slave::instantiate(self, instance_name, logging_on)
    }
}

/// `archive` unpacked into a new temporary folder named with `prefix`.
fn unpacked(archive: &Path, prefix: &str) -> Result<tempfile::TempDir, String> {
    let folder = tempfile::Builder::new()
        .prefix(prefix)
        .tempdir()
        .map_err(|e| format!("cannot make a folder to unpack into: {e}"))?;
    unpack(archive, folder.path())?;
    Ok(folder)
}

fn unpack(archive: &Path, into: &Path) -> Result<(), String> {
    let file = std::fs::File::open(archive)
        .map_err(|e| format!("cannot open {}: {e}", archive.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{} is not a zip archive: {e}", archive.display()))?;
    for index in 0..zip.len() {
        let mut entry = zip
            .by_index(index)
            .map_err(|e| format!("{}: {e}", archive.display()))?;
        let relative = entry.enclosed_name().ok_or_else(|| {
            format!(
                "{}: entry {} leaves the archive folder",
                archive.display(),
                entry.name()
            )
        })?;
        let target = into.join(relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target).map_err(|e| format!("{}: {e}", target.display()))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        let mut out =
            std::fs::File::create(&target).map_err(|e| format!("{}: {e}", target.display()))?;
        std::io::copy(&mut entry, &mut out).map_err(|e| format!("{}: {e}", target.display()))?;
    }
    std::fs::create_dir_all(into.join("resources"))
        .map_err(|e| format!("{}: {e}", into.display()))?;
    Ok(())
}

/// The `dependencies` of each `ModelStructure/Outputs/Unknown`, as input value
/// references. fmi-schema reads an absent attribute as an empty list, which
/// means the opposite, so the text is scanned here.
fn output_dependencies(
    text: &str,
    description: &Fmi2ModelDescription,
) -> Result<HashMap<u32, Option<Vec<u32>>>, String> {
    use quick_xml::events::Event;
    let variables = &description.model_variables.variables;
    let by_index = |index: usize| {
        index
            .checked_sub(1)
            .and_then(|i| variables.get(i))
            .ok_or_else(|| format!("index {index} is not a variable"))
    };
    let mut reader = quick_xml::Reader::from_str(text);
    let (mut in_outputs, mut map) = (false, HashMap::new());
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Eof => break,
            Event::Start(e) if e.name().as_ref() == b"Outputs" => in_outputs = true,
            Event::End(e) if e.name().as_ref() == b"Outputs" => in_outputs = false,
            Event::Empty(e) | Event::Start(e) if in_outputs && e.name().as_ref() == b"Unknown" => {
                let attribute = |name: &str| {
                    e.try_get_attribute(name)
                        .ok()
                        .flatten()
                        .and_then(|a| a.unescape_value().ok())
                        .map(|v| v.into_owned())
                };
                let index: usize = attribute("index")
                    .and_then(|i| i.parse().ok())
                    .ok_or("an Unknown without a valid index")?;
                let dependencies = match attribute("dependencies") {
                    None => None,
                    Some(list) => Some(
                        list.split_whitespace()
                            .map(|d| {
                                let d: usize =
                                    d.parse().map_err(|_| format!("dependency '{d}'"))?;
                                Ok(by_index(d)?.value_reference)
                            })
                            .collect::<Result<Vec<u32>, String>>()?,
                    ),
                };
                map.insert(by_index(index)?.value_reference, dependencies);
            }
            _ => {}
        }
    }
    Ok(map)
}
