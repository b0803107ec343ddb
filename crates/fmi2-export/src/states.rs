//! FMU states: the snapshots an instance has handed out, and the byte format
//! of a serialized one.

use crate::digest::fnv1a_128;
use crate::session::FmiError;
use serde::{de::DeserializeOwned, Serialize};
use std::collections::HashMap;

/// The FMU states an instance has handed out, owned here until the master
/// frees them or the instance is freed. The master holds each as the address
/// of its snapshot: an opaque handle that is looked up, never dereferenced, so
/// a foreign, stale or forged pointer is refused.
#[derive(Debug)]
pub struct FmuStates<S> {
    by_handle: HashMap<usize, Box<S>>,
}

impl<S> Default for FmuStates<S> {
    fn default() -> Self {
        FmuStates {
            by_handle: HashMap::new(),
        }
    }
}

impl<S> FmuStates<S> {
    pub fn get(&mut self, handle: usize) -> Result<&mut S, FmiError> {
        if handle == 0 {
            return Err(FmiError::error("FMUstate is NULL"));
        }
        self.by_handle
            .get_mut(&handle)
            .map(|snapshot| &mut **snapshot)
            .ok_or_else(|| FmiError::error("FMUstate was not made by this instance, or was freed"))
    }

    /// Overwrites the state `handle` if it is one of these, else keeps
    /// `snapshot` as a new state; gives the handle it is kept under.
    pub fn store(&mut self, handle: usize, snapshot: S) -> usize {
        if let Some(existing) = self.by_handle.get_mut(&handle) {
            **existing = snapshot;
            return handle;
        }
        let snapshot = Box::new(snapshot);
        let handle = &*snapshot as *const S as usize;
        self.by_handle.insert(handle, snapshot);
        handle
    }

    pub fn free(&mut self, handle: usize) -> Result<(), FmiError> {
        self.get(handle)?;
        self.by_handle.remove(&handle);
        Ok(())
    }
}

/// The byte format of a serialized FMU state: a tag naming the FMU, a format
/// version, a size (the number of joints), the payload length, the payload
/// (postcard) and a checksum over all that precedes it. Anything else is
/// refused before it is decoded.
#[derive(Debug, Clone, Copy)]
pub struct StateFormat {
    pub tag: [u8; 4],
    pub version: u16,
}

const HEADER: usize = 4 + 2 + 2 + 4;
const CHECKSUM: usize = 8;

/// The checksum that closes a serialized state: FNV-1a over all that precedes it.
pub fn checksum_of(bytes: &[u8]) -> [u8; CHECKSUM] {
    (fnv1a_128(bytes) as u64).to_le_bytes()
}

impl StateFormat {
    pub fn serialize<S: Serialize>(&self, size: usize, snapshot: &S) -> Vec<u8> {
        let payload = postcard::to_allocvec(snapshot).expect("an FMU state always serializes");
        let mut bytes = Vec::with_capacity(HEADER + payload.len() + CHECKSUM);
        bytes.extend_from_slice(&self.tag);
        bytes.extend_from_slice(&self.version.to_le_bytes());
        bytes.extend_from_slice(&(size as u16).to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        bytes.extend_from_slice(&payload);
        let sum = checksum_of(&bytes);
        bytes.extend_from_slice(&sum);
        bytes
    }

    /// The snapshot and the size its header announces.
    pub fn deserialize<S: DeserializeOwned>(&self, bytes: &[u8]) -> Result<(usize, S), FmiError> {
        let refuse =
            |what: String| FmiError::error(format!("serialized FMU state refused: {what}"));
        if bytes.len() < HEADER + CHECKSUM {
            return Err(refuse(format!(
                "{} bytes, shorter than any FMU state of this FMU",
                bytes.len()
            )));
        }
        if bytes[0..4] != self.tag {
            return Err(refuse("not an FMU state of this FMU (wrong tag)".into()));
        }
        let version = u16::from_le_bytes([bytes[4], bytes[5]]);
        if version != self.version {
            return Err(refuse(format!(
                "format version {version}, this FMU reads {}",
                self.version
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
        let snapshot = postcard::from_bytes(&body[HEADER..])
            .map_err(|e| refuse(format!("payload does not decode: {e}")))?;
        let size = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
        Ok((size, snapshot))
    }
}
