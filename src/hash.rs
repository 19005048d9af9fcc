//! Stable hashing for keys and names that outlive a process (cache files, loaded
//! tables' names): a bottom-layer module, so `brdf/` and `cache` can both use it.

/// FNV-1a, 64 bit: stable across platforms and Rust versions, unlike `DefaultHasher`.
#[derive(Clone, Copy, Debug)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Fnv64(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    /// Adds bytes to the hash.
    pub fn write(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        self
    }

    /// The hash value.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// As a [`std::hash::Hasher`], for maps looked up while recording a frame: far cheaper
/// than the default SipHash on short keys, and no attacker chooses the keys.
impl std::hash::Hasher for Fnv64 {
    fn write(&mut self, bytes: &[u8]) {
        Fnv64::write(self, bytes);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// The [`std::hash::BuildHasher`] of [`Fnv64`].
pub type FnvBuild = std::hash::BuildHasherDefault<Fnv64>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_known_values() {
        // Reference values of FNV-1a 64 (Fowler/Noll/Vo test suite).
        assert_eq!(Fnv64::default().finish(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fnv64::default().write(b"a").finish(), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(
            Fnv64::default().write(b"foobar").finish(),
            0x8594_4171_f739_67e8
        );
    }
}
