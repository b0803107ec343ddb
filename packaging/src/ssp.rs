//! SSP archives: `SystemStructure.ssd` at the root, and the files it names
//! (FMUs, parameter sets) under their paths. The texts are `ftc-master`'s
//! (which reads them back); this module only packs them.

use crate::{archive, write_file, Entry};
use std::path::Path;

/// Writes an SSP file: `ssd` as `SystemStructure.ssd`, and each `(path,
/// bytes)` of `files` under its path (`resources/ArmPlant.fmu`).
pub fn write_ssp(ssd: &str, files: &[(String, Vec<u8>)], out: &Path) -> Result<(), String> {
    if let Some((path, _)) = files.iter().find(|(path, _)| {
        path == "SystemStructure.ssd" || path.starts_with('/') || path.contains("..")
    }) {
        return Err(format!(
            "{path}: not a path an SSP file can hold beside its SystemStructure.ssd"
        ));
    }
    let mut entries = vec![Entry::file("SystemStructure.ssd", ssd.as_bytes().to_vec())];
    entries.extend(files.iter().map(|(path, bytes)| Entry {
        name: path.clone(),
        bytes: bytes.as_slice().into(),
        executable: false,
    }));
    write_file(out, &archive(&entries)?)
}
