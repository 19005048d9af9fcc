//! 2-D point sequences for importance sampling, the f32-exact twin of
//! `shaders/include/sequence.glsl` (same integer operations, same bits).
//!
//! Every coordinate is first a 24-bit fixed-point fraction `b` in [0, 2²⁴), then the
//! float `max(b, 1) · 2⁻²⁴`: exact in f32 on both sides, and inside
//! [[`U_MIN`], [`U_MAX`]] = [2⁻²⁴, 1 − 2⁻²⁴], so `log(u)`, `log(1 − u)` and `u^(1/k)`
//! stay finite.
//!
//! - **Hammersley** point i of N: (i/N, Φ₂(i)), with i/N as the exact 24-bit quotient
//!   floor(i · 2²⁴ / N) (integer long division) and the base-2 radical inverse
//!   Φ₂(i) = bit-reverse(i) · 2⁻³² truncated to 24 bits.
//! - **Folded Hammersley** (the "folded radical inverse" Φ₂⁺ of the Hammersley–Zaremba
//!   set, used by Colbert & Křivánek, *GPU Gems 3* ch. 20): digit l of i is replaced by
//!   (a_l + l) mod 2 before reversing, i.e. Φ₂⁺(i) = bit-reverse(i ⊕ 0xAAAAAAAA). The
//!   digits beyond log₂ N add a constant offset below 1/N.
//! - **Random**: the PCG hash of Jarzynski & Olano 2020 ("Hash functions for GPU
//!   rendering", JCGT 9(3)) of (index, seed); iid-like, for statistical tests.
//! - **Cranley–Patterson rotation** (optional, per seed, e.g. per pixel): a hashed
//!   offset added modulo 1 in 24-bit fixed point, (b + o) mod 2²⁴, exact.

/// Smallest uniform number produced: 2⁻²⁴.
pub const U_MIN: f64 = 1.0 / 16_777_216.0;
/// Largest uniform number produced: 1 − 2⁻²⁴.
pub const U_MAX: f64 = 1.0 - U_MIN;

/// Which point set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum SequenceKind {
    /// Hammersley (i/N, Φ₂(i)).
    Hammersley = 0,
    /// Hammersley with the folded radical inverse Φ₂⁺.
    FoldedHammersley = 1,
    /// Hashed pseudo-random numbers (PCG hash of index and seed).
    Random = 2,
}

impl SequenceKind {
    /// Every kind, in index order (the index the GPU receives).
    pub const ALL: [SequenceKind; 3] = [
        SequenceKind::Hammersley,
        SequenceKind::FoldedHammersley,
        SequenceKind::Random,
    ];
}

/// A 2-D point sequence: a kind, the point count N (Hammersley's i/N) and whether a
/// per-seed Cranley–Patterson rotation is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sequence {
    /// Which point set.
    pub kind: SequenceKind,
    /// Number of points N (Hammersley's first coordinate is i/N); ≥ 1.
    pub count: u32,
    /// Apply the per-seed Cranley–Patterson rotation.
    pub rotate: bool,
}

/// PCG hash (Jarzynski & Olano 2020, `pcg` in their listing).
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// floor(i · 2²⁴ / n) for i < n (i reduced mod n), the GPU's `frac24`, same operations:
/// for i < n ≤ 65,535 no loop and no integer division, else [`frac24_long`]. Requires
/// 1 ≤ n ≤ 2³¹.
///
/// Why it is exact: with s = floor(2²⁴ / n) and r = 2²⁴ − s·n (0 ≤ r < n),
/// i · 2²⁴ = i·s·n + i·r, so floor(i · 2²⁴ / n) = i·s + floor(i·r / n), and
/// i·r < n² < 2³² fits 32 bits. Each floor (of 2²⁴ / n and of a / n, a = i·r < 2³²) is
/// first estimated in f32 as trunc(x · fl(1/n)). With a correctly rounded fl(1/n)
/// (Rust's; lavapipe's too, as `gpu_frac24_edge_counts_bit_exact` in
/// tests/sampling_gpu.rs finds at N = 1…7 and beyond) the estimate is within 1 of the
/// true floor for every n: 2²⁴ · fl(1/n) is off by at most 2²⁴/n · 2⁻²⁴ = 1/n, and
/// fl(fl(a) · fl(1/n)) by less than 2⁻²² · a/n < 2⁻⁶ (a/n < n ≤ 2¹⁶); with Vulkan's
/// 2.5-ulp allowance for the division, for n ≥ 8. Then the exact remainder x − q·n, in
/// [−n, 2n) and so exact as a signed 32-bit value, says whether to step q by one.
/// `frac24_matches_u64` checks every n ≤ 65,535 at its extreme numerators.
pub fn frac24(i: u32, n: u32) -> u32 {
    let fast = n <= 65_535 && i < n;
    if !fast {
        return frac24_long(i, n);
    }
    let inv_n = 1.0 / n as f32;
    let correct = |x: u32, q: u32| {
        let d = x.wrapping_sub(q.wrapping_mul(n)) as i32;
        if d < 0 {
            q.wrapping_sub(1)
        } else if d >= n as i32 {
            q + 1
        } else {
            q
        }
    };
    let s = correct(1 << 24, (16_777_216.0 * inv_n) as u32);
    let a = i * ((1 << 24) - s * n);
    let q = correct(a, (a as f32 * inv_n) as u32);
    i * s + q
}

/// The low 24 bits of floor(i · 2²⁴ / n) = frac24(i, n) for any i, by 56 steps of
/// binary long division of the 56-bit i · 2²⁴ (no 64-bit arithmetic, which the GPU
/// side lacks). Requires 1 ≤ n ≤ 2³¹.
pub fn frac24_long(i: u32, n: u32) -> u32 {
    let mut r = 0u32;
    let mut q = 0u32;
    for k in 0..56 {
        let bit = if k < 32 { (i >> (31 - k)) & 1 } else { 0 };
        r = (r << 1) | bit; // r < n ≤ 2³¹: no overflow
        q <<= 1;
        if r >= n {
            r -= n;
            q |= 1;
        }
    }
    q & 0x00FF_FFFF
}

/// floor(i · 2²⁴ / n) by 24 steps of long division after reducing i mod n: the GPU's
/// `frac24_baseline` (the kernel before issue 16, `BASELINE_KERNELS = 1`), the same
/// bits as [`frac24`].
pub fn frac24_baseline(i: u32, n: u32) -> u32 {
    let mut r = i % n;
    let mut q = 0u32;
    for _ in 0..24 {
        r <<= 1; // r < n ≤ 2³¹: no overflow
        q <<= 1;
        if r >= n {
            r -= n;
            q |= 1;
        }
    }
    q
}

/// The base-2 radical inverse of i as a 24-bit fraction.
pub fn radical_inverse24(i: u32) -> u32 {
    i.reverse_bits() >> 8
}

/// The folded base-2 radical inverse of i as a 24-bit fraction.
pub fn folded_radical_inverse24(i: u32) -> u32 {
    (i ^ 0xAAAA_AAAA).reverse_bits() >> 8
}

/// A 24-bit fraction as a float in [U_MIN, U_MAX] (exact in f32).
pub fn to_unit(b: u32) -> f32 {
    (b & 0x00FF_FFFF).max(1) as f32 * (1.0 / 16_777_216.0)
}

impl Sequence {
    /// The 24-bit fixed-point coordinates of point `index` for `seed`.
    pub fn bits(&self, index: u32, seed: u32) -> [u32; 2] {
        let b = match self.kind {
            SequenceKind::Hammersley => {
                [frac24(index, self.count.max(1)), radical_inverse24(index)]
            }
            SequenceKind::FoldedHammersley => [
                frac24(index, self.count.max(1)),
                folded_radical_inverse24(index),
            ],
            SequenceKind::Random => {
                let h0 = pcg_hash(index.wrapping_add(pcg_hash(seed)));
                let h1 = pcg_hash(h0 ^ 0x9E37_79B9);
                [h0 >> 8, h1 >> 8]
            }
        };
        if self.rotate {
            let o0 = pcg_hash(seed ^ 0x5BD1_E995);
            let o1 = pcg_hash(o0);
            [
                b[0].wrapping_add(o0 >> 8) & 0x00FF_FFFF,
                b[1].wrapping_add(o1 >> 8) & 0x00FF_FFFF,
            ]
        } else {
            b
        }
    }

    /// Point `index` for `seed`, in [U_MIN, U_MAX]², exactly the f32 values the GPU uses.
    pub fn point(&self, index: u32, seed: u32) -> [f32; 2] {
        let b = self.bits(index, seed);
        [to_unit(b[0]), to_unit(b[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        assert_eq!(frac24(1, 2), 1 << 23);
        assert_eq!(frac24(1, 3), 0x55_5555);
        assert_eq!(frac24(0, 7), 0);
        assert_eq!(
            frac24(u32::MAX - 1, u32::MAX >> 1),
            frac24((u32::MAX - 1) % (u32::MAX >> 1), u32::MAX >> 1)
        );
        assert_eq!(radical_inverse24(1), 1 << 23);
        assert_eq!(radical_inverse24(2), 1 << 22);
        assert_eq!(radical_inverse24(3), 3 << 22);
        assert_eq!(to_unit(0), U_MIN as f32);
        assert_eq!(to_unit(0x00FF_FFFF) as f64, U_MAX);
        assert_eq!(to_unit(1 << 23), 0.5);
    }

    /// The three quotients agree with 64-bit arithmetic: random n up to 2³¹, and on
    /// the fast path every n ≤ 65,535 with its extreme numerators (i = n − 1, where i·r
    /// is largest) and hashed ones; i ≥ n through the long division.
    #[test]
    fn frac24_matches_u64() {
        let want = |i: u32, n: u32| ((((i % n) as u64) << 24) / n as u64) as u32;
        let mut x = 12345u32;
        for _ in 0..100_000 {
            x = pcg_hash(x);
            let n = (x >> 1).max(1);
            let i = pcg_hash(x) % n;
            assert_eq!(frac24(i, n), want(i, n), "i {i} n {n}");
            assert_eq!(frac24_baseline(i, n), want(i, n), "i {i} n {n}");
            let big = pcg_hash(i);
            assert_eq!(frac24(big, n), want(big, n), "i {big} n {n}");
        }
        for n in 1..=65_535u32 {
            let h = pcg_hash(n);
            for i in [0, 1, n / 2, n.saturating_sub(2), n - 1, h % n, (h >> 7) % n] {
                assert_eq!(frac24(i, n), want(i, n), "i {i} n {n}");
            }
            assert_eq!(frac24(n + 3, n), want(n + 3, n), "i {} n {n}", n + 3);
        }
    }

    /// Hammersley with N = 2^k is a (0, k, 2)-net: each of the 2^k elementary boxes of
    /// shape 2^-a × 2^-(k-a) holds exactly one point.
    #[test]
    fn hammersley_is_a_net() {
        for kind in [SequenceKind::Hammersley, SequenceKind::FoldedHammersley] {
            let k = 10u32;
            let seq = Sequence {
                kind,
                count: 1 << k,
                rotate: false,
            };
            for a in 0..=k {
                let mut seen = vec![false; 1 << k];
                for i in 0..(1u32 << k) {
                    let b = seq.bits(i, 0);
                    let cell = ((b[0] >> (24 - a)) << (k - a)) | (b[1] >> (24 - (k - a)));
                    assert!(!seen[cell as usize], "{kind:?} a = {a}");
                    seen[cell as usize] = true;
                }
            }
        }
    }

    #[test]
    fn points_in_range_and_rotation_wraps() {
        for kind in SequenceKind::ALL {
            for rotate in [false, true] {
                let seq = Sequence {
                    kind,
                    count: 1000,
                    rotate,
                };
                for i in 0..1000 {
                    for s in [0, 1, 77] {
                        for u in seq.point(i, s) {
                            assert!((U_MIN..=U_MAX).contains(&(u as f64)));
                        }
                    }
                }
            }
        }
        let plain = Sequence {
            kind: SequenceKind::Hammersley,
            count: 16,
            rotate: false,
        };
        let rot = Sequence {
            rotate: true,
            ..plain
        };
        let o = rot.bits(0, 5);
        for i in 0..16 {
            let (a, b) = (plain.bits(i, 5), rot.bits(i, 5));
            assert_eq!(b[0], (a[0] + o[0]) & 0xFF_FFFF);
        }
    }
}
