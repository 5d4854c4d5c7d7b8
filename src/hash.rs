//! The crate's two non-cryptographic hashes, used where a result must be
//! reproducible from its inputs alone: SplitMix64's finalizer (Steele, Lea
//! and Flood 2014) for seeded randomness, and FNV-1a (Fowler, Noll and Vo)
//! for checksums and identifiers of bytes.

/// SplitMix64's golden-ratio increment, also a good odd multiplier for
/// mixing an index into a seed.
pub const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function of state `z` (the increment added first).
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// FNV-1a's 64-bit offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits, of `bytes` from the state `basis` ([`FNV_OFFSET`] for
/// the standard hash).
pub fn fnv1a_from(basis: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(basis, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_from(FNV_OFFSET, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // FNV-1a 64 of "" and "a" (the published test vectors).
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        // SplitMix64 seeded with 0: its first output.
        assert_eq!(mix64(0), 0xe220_a839_7b1d_cdaf);
    }
}
