//! Fingerprints: FNV-1a 64 over bytes, and over a value's JSON (a grid, a study's identity), so
//! that equal inputs give equal hex strings on every machine and run. Not cryptographic: they
//! tell a journaled chunk, a shard part or a staging folder apart from another, never guard
//! against a forger.

use serde::Serialize;

/// FNV-1a over the grid's JSON (serde_json writes struct fields in declaration order and f64
/// in the shortest form that round-trips, so equal grids give equal text).
pub fn grid_hash(grid: &impl Serialize) -> String {
    let text = serde_json::to_string(grid).unwrap_or_default();
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// The 64-bit FNV-1a hash of `bytes`.
fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_update(FNV_OFFSET, bytes)
}

/// FNV-1a 64's initial value.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a 64 of `h`'s bytes followed by `bytes`: a hash fed piece by piece.
pub fn fnv1a_update(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_hash_tells_grids_apart() {
        let a = grid_hash(&(1.0, vec![0.2, 0.4]));
        assert_eq!(a, grid_hash(&(1.0, vec![0.2, 0.4])));
        assert_ne!(a, grid_hash(&(1.0, vec![0.2, 0.5])));
        assert_eq!(a.len(), 16);
        // The published FNV-1a 64 test vectors.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
