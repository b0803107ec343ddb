//! The shared libraries an FMU carries: checks that a binary built elsewhere
//! is one for its platform and exports the FMI 2.0 functions, which functions
//! a binary lacks, and which glibc versions a Linux binary needs.

use ftc_fmi2::CO_SIMULATION_FUNCTIONS;
use object::read::elf::ElfFile64;
use object::read::macho::{FatArch, MachOFatFile32};
use object::{Architecture, BinaryFormat, Endianness, NameOrOrdinal, Object};

/// A shared library for one FMI 2.0 platform folder (`linux64`,
/// `aarch64-linux`, `win64`, `darwin64`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlatformBinary {
    pub platform: String,
    pub bytes: Vec<u8>,
}

/// The file format and the architectures a platform folder's library is built for.
fn expected_kind(platform: &str) -> Result<(BinaryFormat, &'static [Architecture]), String> {
    match platform {
        "linux64" => Ok((BinaryFormat::Elf, &[Architecture::X86_64])),
        "aarch64-linux" => Ok((BinaryFormat::Elf, &[Architecture::Aarch64])),
        "win64" => Ok((BinaryFormat::Pe, &[Architecture::X86_64])),
        "darwin64" => Ok((
            BinaryFormat::MachO,
            &[Architecture::X86_64, Architecture::Aarch64],
        )),
        other => Err(format!(
            "platform {other}: expected linux64, aarch64-linux, win64 or darwin64"
        )),
    }
}

impl PlatformBinary {
    /// `bytes` as the binary for `platform`, once checked: a 64-bit shared
    /// library of that platform's format and architecture (for `darwin64`,
    /// x86-64, arm64 or a universal file of them) that exports every FMI 2.0
    /// co-simulation function. `origin` names the file in messages.
    pub fn checked(platform: &str, bytes: Vec<u8>, origin: &str) -> Result<Self, String> {
        let (format, architectures) = expected_kind(platform)?;
        for slice in slices(&bytes).map_err(|e| format!("{origin}: {e}"))? {
            let file = object::File::parse(slice)
                .map_err(|e| format!("{origin}: not a shared library this tool can read: {e}"))?;
            if file.format() != format
                || !file.is_64()
                || !architectures.contains(&file.architecture())
            {
                return Err(format!(
                    "{origin}: a {}-bit {:?} file for {:?}; {platform} needs a 64-bit {format:?} \
                     shared library for {}",
                    if file.is_64() { 64 } else { 32 },
                    file.format(),
                    file.architecture(),
                    architectures
                        .iter()
                        .map(|a| format!("{a:?}"))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ));
            }
            let missing = missing_exports(&file, &CO_SIMULATION_FUNCTIONS)
                .map_err(|e| format!("{origin}: {e}"))?;
            if !missing.is_empty() {
                return Err(format!(
                    "{origin}: does not export {} of the 34 FMI 2.0 functions: {}",
                    missing.len(),
                    missing.join(", ")
                ));
            }
        }
        Ok(PlatformBinary {
            platform: platform.to_string(),
            bytes,
        })
    }
}

/// The single-architecture files in `bytes`: the slices of a universal
/// Mach-O file, or `bytes` itself.
pub fn slices(bytes: &[u8]) -> Result<Vec<&[u8]>, String> {
    if object::FileKind::parse(bytes).ok() != Some(object::FileKind::MachOFat32) {
        return Ok(vec![bytes]);
    }
    let fat = MachOFatFile32::parse(bytes).map_err(|e| format!("a broken universal file: {e}"))?;
    fat.arches()
        .iter()
        .map(|arch| {
            arch.data(bytes)
                .map_err(|e| format!("a broken universal file: {e}"))
        })
        .collect()
}

/// Which of `functions` the shared library `bytes` does not export.
pub fn missing_functions<'f>(bytes: &[u8], functions: &[&'f str]) -> Result<Vec<&'f str>, String> {
    let file = object::File::parse(bytes)
        .map_err(|e| format!("not a shared library this tool can read: {e}"))?;
    missing_exports(&file, functions)
}

fn missing_exports<'f>(file: &object::File, functions: &[&'f str]) -> Result<Vec<&'f str>, String> {
    let exports = file
        .exports()
        .map_err(|e| format!("cannot read the export table: {e}"))?;
    let mut exported: Vec<Vec<u8>> = Vec::new();
    for export in exports {
        let export = export.map_err(|e| format!("cannot read the export table: {e}"))?;
        if let NameOrOrdinal::Name(name) = export.into_name() {
            // Mach-O prefixes C names with an underscore.
            let name = match (file.format(), name.strip_prefix(b"_")) {
                (BinaryFormat::MachO, Some(bare)) => bare.to_vec(),
                _ => name.into_owned(),
            };
            exported.push(name);
        }
    }
    Ok(functions
        .iter()
        .copied()
        .filter(|function| !exported.iter().any(|name| name == function.as_bytes()))
        .collect())
}

/// The `GLIBC_x.y[.z]` versions an ELF shared library needs, as number lists,
/// from its version-needs section (what the dynamic loader checks).
pub fn glibc_versions_needed(bytes: &[u8]) -> Result<Vec<Vec<u32>>, String> {
    let file =
        ElfFile64::<Endianness>::parse(bytes).map_err(|e| format!("not a 64-bit ELF file: {e}"))?;
    let endian = file.endian();
    let sections = file.elf_section_table();
    let mut versions = Vec::new();
    let Some((mut needs, strings_index)) = sections
        .gnu_verneed(endian, bytes)
        .map_err(|e| e.to_string())?
    else {
        return Ok(versions);
    };
    let strings = sections
        .strings(endian, bytes, strings_index)
        .map_err(|e| e.to_string())?;
    while let Some((_, mut auxiliaries)) = needs.next().map_err(|e| e.to_string())? {
        while let Some(auxiliary) = auxiliaries.next().map_err(|e| e.to_string())? {
            let name = auxiliary.name(endian, strings).map_err(|e| e.to_string())?;
            if let Some(number) = name.strip_prefix(b"GLIBC_") {
                let parsed: Option<Vec<u32>> = std::str::from_utf8(number)
                    .ok()
                    .and_then(|text| text.split('.').map(|part| part.parse().ok()).collect());
                if let Some(parsed) = parsed {
                    versions.push(parsed);
                }
            }
        }
    }
    versions.sort();
    versions.dedup();
    Ok(versions)
}

/// The oldest macOS version a 64-bit Mach-O file loads on, as (major, minor),
/// from its `LC_BUILD_VERSION` or `LC_VERSION_MIN_MACOSX` command.
pub fn macos_minimum(bytes: &[u8]) -> Result<(u32, u32), String> {
    use object::macho::{LC_BUILD_VERSION, LC_VERSION_MIN_MACOSX};
    use object::read::macho::{MachHeader, MachOFile64};
    let file = MachOFile64::<Endianness>::parse(bytes)
        .map_err(|e| format!("not a 64-bit Mach-O file: {e}"))?;
    let endian = file.endian();
    let mut commands = file
        .macho_header()
        .load_commands(endian, bytes, 0)
        .map_err(|e| e.to_string())?;
    while let Some(command) = commands.next().map_err(|e| e.to_string())? {
        let version = match command.cmd() {
            LC_BUILD_VERSION => command
                .data::<object::macho::BuildVersionCommand<Endianness>>()
                .map_err(|e| e.to_string())?
                .minos
                .get(endian),
            LC_VERSION_MIN_MACOSX => command
                .data::<object::macho::VersionMinCommand<Endianness>>()
                .map_err(|e| e.to_string())?
                .version
                .get(endian),
            _ => continue,
        };
        return Ok((version.major().into(), version.minor().into()));
    }
    Err("no minimum macOS version in its load commands".into())
}
