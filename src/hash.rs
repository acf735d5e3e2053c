//! FNV-1a: the one hash for values that must not change between Rust versions, machines or runs
//! (std's hasher may): cache keys, content hashes of grasp sets and datasets, derived seeds.

/// FNV-1a's 64-bit offset basis, the state before any input.
pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x100_0000_01b3;

/// An FNV-1a state: feed it bytes (or whole 64-bit words), then read it with [`Fnv1a::finish`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(OFFSET_BASIS)
    }
}

impl Fnv1a {
    /// A state that starts from `basis` instead of the offset basis: a keyed hash.
    pub fn with_basis(basis: u64) -> Self {
        Self(basis)
    }

    /// Feeds one byte.
    pub fn byte(&mut self, b: u8) {
        self.0 = (self.0 ^ b as u64).wrapping_mul(PRIME);
    }

    /// Feeds every byte of `bytes`.
    pub fn bytes(mut self, bytes: impl IntoIterator<Item = u8>) -> Self {
        bytes.into_iter().for_each(|b| self.byte(b));
        self
    }

    /// Feeds a 64-bit word in one step (not byte by byte): for hashing many numbers fast, where
    /// only this crate reads the result.
    pub fn word(&mut self, w: u64) {
        self.0 = (self.0 ^ w).wrapping_mul(PRIME);
    }

    /// The hash of everything fed so far.
    pub fn finish(self) -> u64 {
        self.0
    }
}

/// FNV-1a of `bytes`.
pub fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    Fnv1a::default().bytes(bytes).finish()
}

/// A seed for one random stage, derived from a master seed and the stage's name, so that stages
/// draw independent streams and a new stage never shifts another's.
pub fn stage_seed(master: u64, stage: &str) -> u64 {
    Fnv1a::with_basis(OFFSET_BASIS ^ master.wrapping_mul(0x9e37_79b9_7f4a_7c15))
        .bytes(stage.bytes())
        .finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The published FNV-1a 64 test vectors.
    #[test]
    fn matches_the_reference_vectors() {
        assert_eq!(fnv1a(*b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(*b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(*b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn stage_seeds_differ_by_stage_and_master() {
        assert_ne!(stage_seed(0, "grasps"), stage_seed(0, "poses"));
        assert_ne!(stage_seed(0, "grasps"), stage_seed(1, "grasps"));
        assert_eq!(stage_seed(7, "plan"), stage_seed(7, "plan"));
    }
}
