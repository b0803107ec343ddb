//! The byte formats of the controller's serialized FMU states: the common
//! framing (a tag, the number of joints, a checksum) around the snapshot of
//! the FMI 2.0 instance (`FTCS`) or of its FMI 3.0 view (`FTC3`).

use super::fmi3::Snapshot3;
use super::instance::Snapshot;
use ftc_fmi2_export::{FmiError, StateFormat};
use serde::de::DeserializeOwned;

pub use ftc_fmi2_export::checksum_of;

const FORMAT: StateFormat = StateFormat {
    tag: *b"FTCS",
    version: 8,
};

const FMI3_FORMAT: StateFormat = StateFormat {
    tag: *b"FTC3",
    version: 4,
};

pub fn serialize(snapshot: &Snapshot) -> Vec<u8> {
    FORMAT.serialize(snapshot.dof, snapshot)
}

pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, FmiError> {
    framed(&FORMAT, bytes, |snapshot: &Snapshot| snapshot.dof)
}

pub fn serialize3(snapshot: &Snapshot3) -> Vec<u8> {
    FMI3_FORMAT.serialize(snapshot.instance.dof, snapshot)
}

pub fn deserialize3(bytes: &[u8]) -> Result<Snapshot3, FmiError> {
    framed(&FMI3_FORMAT, bytes, |snapshot: &Snapshot3| {
        snapshot.instance.dof
    })
}

/// The snapshot `bytes` frame in `format`, refused unless its number of
/// joints is the header's.
fn framed<S: DeserializeOwned>(
    format: &StateFormat,
    bytes: &[u8],
    dof: impl Fn(&S) -> usize,
) -> Result<S, FmiError> {
    let (header, snapshot): (usize, S) = format.deserialize(bytes)?;
    if dof(&snapshot) != header {
        return Err(FmiError::error(
            "serialized FMU state refused: header and payload disagree on the number of joints",
        ));
    }
    Ok(snapshot)
}
