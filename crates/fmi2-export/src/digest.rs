//! The hash that names a description (its GUID) and closes a serialized state.

/// FNV-1a, 128 bits.
pub fn fnv1a_128(bytes: &[u8]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013b;
    bytes.iter().fold(OFFSET, |hash, &byte| {
        (hash ^ u128::from(byte)).wrapping_mul(PRIME)
    })
}

/// The GUID of a description: the hash of its text with the GUID left out,
/// written `{8-4-4-4-12}`.
pub fn guid_of(text: &str) -> String {
    let hex = format!("{:032x}", fnv1a_128(text.as_bytes()));
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// A description whose `guid` attribute holds `placeholder`, with its GUID
/// put in; and the GUID.
pub fn with_guid(text: &str, placeholder: &str) -> (String, String) {
    let guid = guid_of(text);
    (text.replacen(placeholder, &guid, 1), guid)
}
