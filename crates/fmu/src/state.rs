//! The byte format of the controller's serialized FMU state: the common
//! framing (tag `FTCS`, the number of joints, a checksum) around the snapshot.

use super::instance::Snapshot;
use ftc_fmi2_export::{FmiError, StateFormat};

pub use ftc_fmi2_export::checksum_of;

const FORMAT: StateFormat = StateFormat {
    tag: *b"FTCS",
    version: 5,
};

pub fn serialize(snapshot: &Snapshot) -> Vec<u8> {
    FORMAT.serialize(snapshot.dof, snapshot)
}

pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, FmiError> {
    let (dof, snapshot): (usize, Snapshot) = FORMAT.deserialize(bytes)?;
    if snapshot.dof != dof {
        return Err(FmiError::error(
            "serialized FMU state refused: header and payload disagree on the number of joints",
        ));
    }
    Ok(snapshot)
}
