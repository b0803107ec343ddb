//! The platforms the embedded libraries were built for, and where each FMU
//! carries them: the FMI 2.0 platform folders (`linux64`, `win64`, `darwin64`,
//! and FMI 3.0's name `aarch64-linux` for 64-bit ARM Linux, which FMI 2.0
//! does not name) and the FMI 3.0 platform tuples.

use std::borrow::Cow;

/// The three libraries built for one Rust target.
#[derive(Debug)]
pub struct EmbeddedLibraries {
    pub target: &'static str,
    pub controller: &'static [u8],
    pub arm: &'static [u8],
    pub trajectory: &'static [u8],
}

/// Every platform's libraries, this build's own first (the build script
/// builds the others that `FTC_FMU_TARGETS` names).
pub const EMBEDDED: &[EmbeddedLibraries] = include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// Which of the three libraries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Library {
    Controller,
    Arm,
    Trajectory,
}

impl EmbeddedLibraries {
    pub fn library(&self, library: Library) -> &'static [u8] {
        match library {
            Library::Controller => self.controller,
            Library::Arm => self.arm,
            Library::Trajectory => self.trajectory,
        }
    }
}

include!("targets.rs");

fn folders_of(target: &str) -> (&'static str, &'static str) {
    FOLDERS
        .iter()
        .find(|(t, _, _)| *t == target)
        .map(|&(_, fmi2, fmi3)| (fmi2, fmi3))
        .unwrap_or_else(|| panic!("the build script embeds only known targets, not {target}"))
}

/// The file extension of a shared library in the platform folder or tuple `folder`.
pub fn library_extension(folder: &str) -> &'static str {
    if folder.contains("darwin") {
        "dylib"
    } else if folder.contains("win") {
        "dll"
    } else {
        "so"
    }
}

/// This build's own `library` and the FMI 2.0 folder a master on this
/// machine loads it from.
pub fn this_machine(library: Library) -> (&'static str, &'static [u8]) {
    let own = &EMBEDDED[0];
    (folders_of(own.target).0, own.library(library))
}

/// The FMI 2.0 folders `library` goes into and the file for each: one per
/// folder, the Apple libraries of both architectures in one universal file
/// under `darwin64`.
pub fn fmi2_binaries(library: Library) -> Vec<(&'static str, Cow<'static, [u8]>)> {
    let mut binaries: Vec<(&'static str, Cow<'static, [u8]>)> = Vec::new();
    let mut apple: Vec<&'static [u8]> = Vec::new();
    for embedded in EMBEDDED {
        let (folder, _) = folders_of(embedded.target);
        let bytes = embedded.library(library);
        if folder == "darwin64" {
            apple.push(bytes);
        } else {
            binaries.push((folder, Cow::Borrowed(bytes)));
        }
    }
    match apple.as_slice() {
        [] => {}
        [one] => binaries.push(("darwin64", Cow::Borrowed(*one))),
        slices => binaries.push(("darwin64", Cow::Owned(universal_macho(slices)))),
    }
    binaries
}

/// The FMI 3.0 platform tuples `library` goes into and the file for each.
pub fn fmi3_binaries(library: Library) -> Vec<(&'static str, &'static [u8])> {
    EMBEDDED
        .iter()
        .map(|embedded| (folders_of(embedded.target).1, embedded.library(library)))
        .collect()
}

/// The FMI 2.0 platform folders the FMUs carry, this build's first.
pub fn fmi2_platforms() -> Vec<&'static str> {
    let mut folders: Vec<&'static str> = Vec::new();
    for embedded in EMBEDDED {
        let (folder, _) = folders_of(embedded.target);
        if !folders.contains(&folder) {
            folders.push(folder);
        }
    }
    folders
}

/// The FMI 3.0 platform tuples the FMUs carry, this build's first.
pub fn fmi3_platforms() -> Vec<&'static str> {
    EMBEDDED.iter().map(|e| folders_of(e.target).1).collect()
}

/// The byte offsets in a universal Mach-O file are aligned to 2^14 (the page
/// size of arm64 macOS).
const SLICE_ALIGNMENT_LOG2: u32 = 14;

/// A universal ("fat") Mach-O file of the 64-bit Mach-O `slices`: a
/// big-endian header naming each slice's CPU type, then the slices, aligned.
pub fn universal_macho(slices: &[&[u8]]) -> Vec<u8> {
    const FAT_MAGIC: u32 = 0xcafe_babe;
    let alignment = 1usize << SLICE_ALIGNMENT_LOG2;
    let header_length = 8 + 20 * slices.len();
    let mut offsets = Vec::with_capacity(slices.len());
    let mut end = header_length;
    for slice in slices {
        let offset = end.div_ceil(alignment) * alignment;
        offsets.push(offset);
        end = offset + slice.len();
    }
    let mut file = Vec::with_capacity(end);
    file.extend_from_slice(&FAT_MAGIC.to_be_bytes());
    file.extend_from_slice(&(slices.len() as u32).to_be_bytes());
    for (slice, &offset) in slices.iter().zip(&offsets) {
        // A 64-bit Mach-O header: magic, then the CPU type and subtype, little-endian.
        let word = |at: usize| u32::from_le_bytes(slice[at..at + 4].try_into().expect("4 bytes"));
        for value in [
            word(4),
            word(8),
            offset as u32,
            slice.len() as u32,
            SLICE_ALIGNMENT_LOG2,
        ] {
            file.extend_from_slice(&value.to_be_bytes());
        }
    }
    for (slice, &offset) in slices.iter().zip(&offsets) {
        file.resize(offset, 0);
        file.extend_from_slice(slice);
    }
    file
}
