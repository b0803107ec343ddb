//! The byte format of a serialized FMU state: a tag, a format version, the
//! number of joints, the payload length, the payload (postcard) and a checksum
//! over all that precedes it. Anything else is refused before it is decoded.

use super::description::fnv1a_128;
use super::instance::{FmiError, Snapshot};

const TAG: &[u8; 4] = b"FTCS";
const FORMAT_VERSION: u16 = 3;
const HEADER: usize = 4 + 2 + 2 + 4;
const CHECKSUM: usize = 8;

/// The checksum that closes a serialized state: FNV-1a over all that precedes it.
pub fn checksum_of(bytes: &[u8]) -> [u8; CHECKSUM] {
    (fnv1a_128(bytes) as u64).to_le_bytes()
}

pub fn serialize(snapshot: &Snapshot) -> Vec<u8> {
    let payload = postcard::to_allocvec(snapshot).expect("an FMU state always serializes");
    let mut bytes = Vec::with_capacity(HEADER + payload.len() + CHECKSUM);
    bytes.extend_from_slice(TAG);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(snapshot.dof as u16).to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    bytes.extend_from_slice(&payload);
    let sum = checksum_of(&bytes);
    bytes.extend_from_slice(&sum);
    bytes
}

pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, FmiError> {
    let refuse = |what: String| FmiError::error(format!("serialized FMU state refused: {what}"));
    if bytes.len() < HEADER + CHECKSUM {
        return Err(refuse(format!(
            "{} bytes, shorter than any FMU state of this FMU",
            bytes.len()
        )));
    }
    if &bytes[0..4] != TAG {
        return Err(refuse("not an FMU state of this FMU (wrong tag)".into()));
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != FORMAT_VERSION {
        return Err(refuse(format!(
            "format version {version}, this FMU reads {FORMAT_VERSION}"
        )));
    }
    let payload_len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    if bytes.len() != HEADER + payload_len + CHECKSUM {
        return Err(refuse(format!(
            "{} bytes, the header announces {}",
            bytes.len(),
            HEADER + payload_len + CHECKSUM
        )));
    }
    let (body, sum) = bytes.split_at(HEADER + payload_len);
    if checksum_of(body) != sum {
        return Err(refuse("checksum mismatch (corrupted)".into()));
    }
    let snapshot: Snapshot = postcard::from_bytes(&body[HEADER..])
        .map_err(|e| refuse(format!("payload does not decode: {e}")))?;
    let dof = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    if snapshot.dof != dof {
        return Err(refuse(
            "header and payload disagree on the number of joints".into(),
        ));
    }
    Ok(snapshot)
}
