//! The shading frame built from a G-buffer normal and tangent: f64 twin of
//! `shaders/include/frame.glsl`, same rules.
//!
//! - **Invalid** (`None`) when any component of n or t (including t.w) is not finite,
//!   or when n or t.xyz is (nearly) zero: max |component| < [`FRAME_TINY`]. Testing the
//!   largest component rather than |v|² is denormal-safe (|v|² of a 1e-20 vector
//!   underflows in f32) and overflow-safe: vectors are divided by that component
//!   before normalizing, so 1e30-long inputs work too.
//! - n ← normalize(n); t′ = t − n (n·t) (Gram–Schmidt).
//! - If |t′|² ≤ 1e-8 |t|² (tangent parallel to n within 1e-4 rad), the tangent is
//!   replaced by the branchless one of Duff et al. 2017, "Building an orthonormal basis,
//!   revisited" (JCGT 6(1)), computed from n alone: s = sign(n.z) (+1 for n.z = ±0),
//!   a = −1/(s + n.z), b = n.x n.y a, t = (1 + s n.x² a, s b, −s n.x).
//!   Otherwise t ← normalize(t′).
//! - Handedness: sign = −1 if t.w < 0, else +1 (t.w = 0 and −0 count as +1);
//!   b = sign · cross(n, t).

use glam::{DVec3, DVec4};

/// Vectors whose largest |component| is below this are treated as zero. 1e-30 is a
/// normal f32 (≥ 1.2e-38) with room to spare, so the GLSL division by it is exact enough
/// even on hardware that flushes denormals.
pub const FRAME_TINY: f64 = 1e-30;

/// An orthonormal shading frame: t (tangent, local x), b (bitangent, local y),
/// n (normal, local z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Tangent (local x).
    pub t: DVec3,
    /// Bitangent (local y).
    pub b: DVec3,
    /// Normal (local z).
    pub n: DVec3,
}

fn max_abs(v: DVec3) -> f64 {
    v.abs().max_element()
}

impl Frame {
    /// Builds the frame from a normal and a tangent with handedness in w (see the module
    /// docs); `None` for invalid input.
    pub fn new(n: DVec3, t: DVec4) -> Option<Frame> {
        if !n.is_finite() || !t.is_finite() {
            return None;
        }
        let (mn, mt) = (max_abs(n), max_abs(t.truncate()));
        if mn < FRAME_TINY || mt < FRAME_TINY {
            return None;
        }
        let n = (n / mn).normalize();
        let t3 = t.truncate() / mt;
        let tp = t3 - n * n.dot(t3);
        let tp2 = tp.length_squared();
        let tt = if tp2 <= 1e-8 * t3.length_squared() {
            // Duff et al. 2017, Listing 3.
            let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
            let a = -1.0 / (s + n.z);
            let b = n.x * n.y * a;
            DVec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x)
        } else {
            tp / tp2.sqrt()
        };
        let sign = if t.w < 0.0 { -1.0 } else { 1.0 };
        Some(Frame {
            t: tt,
            b: sign * n.cross(tt),
            n,
        })
    }

    /// World → local: (v·t, v·b, v·n).
    pub fn to_local(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.t), v.dot(self.b), v.dot(self.n))
    }

    /// Local → world: v.x t + v.y b + v.z n.
    pub fn to_world(&self, v: DVec3) -> DVec3 {
        v.x * self.t + v.y * self.b + v.z * self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::math::test_util::Rng;

    fn assert_orthonormal(f: &Frame) {
        for v in [f.t, f.b, f.n] {
            assert!((v.length() - 1.0).abs() < 1e-12, "{f:?}");
        }
        assert!(
            f.t.dot(f.b).abs() < 1e-12 && f.t.dot(f.n).abs() < 1e-12 && f.b.dot(f.n).abs() < 1e-12,
            "{f:?}"
        );
    }

    #[test]
    fn basic_and_handedness() {
        let f = Frame::new(DVec3::new(0.0, 0.0, 2.0), DVec4::new(3.0, 0.0, 1.0, 1.0)).unwrap();
        assert!((f.n - DVec3::Z).length() < 1e-15 && (f.t - DVec3::X).length() < 1e-15);
        assert!((f.b - DVec3::Y).length() < 1e-15);
        let g = Frame::new(DVec3::Z, DVec4::new(1.0, 0.0, 0.0, -1.0)).unwrap();
        assert!((g.b + DVec3::Y).length() < 1e-15);
        // w = 0 and w = −0 count as +1.
        for w in [0.0, -0.0] {
            let h = Frame::new(DVec3::Z, DVec4::new(1.0, 0.0, 0.0, w)).unwrap();
            assert!((h.b - DVec3::Y).length() < 1e-15);
        }
    }

    #[test]
    fn invalid_inputs() {
        let t = DVec4::new(1.0, 0.0, 0.0, 1.0);
        for n in [
            DVec3::ZERO,
            DVec3::splat(1e-31),
            DVec3::new(f64::NAN, 0.0, 1.0),
            DVec3::new(0.0, f64::INFINITY, 1.0),
        ] {
            assert!(Frame::new(n, t).is_none(), "{n}");
        }
        for t in [
            DVec4::ZERO,
            DVec4::new(0.0, 0.0, 0.0, 1.0),
            DVec4::new(1.0, 0.0, 0.0, f64::NAN),
            DVec4::new(f64::NEG_INFINITY, 0.0, 0.0, 1.0),
        ] {
            assert!(Frame::new(DVec3::Z, t).is_none(), "{t}");
        }
    }

    #[test]
    fn parallel_tangent_falls_back() {
        let mut rng = Rng(9);
        for _ in 0..1000 {
            let n = DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5).normalize();
            for t in [n, -n, n + DVec3::splat(1e-6)] {
                let f = Frame::new(n, t.extend(1.0)).unwrap();
                assert_orthonormal(&f);
                assert!((f.n - n).length() < 1e-12);
                assert!((f.b - f.n.cross(f.t)).length() < 1e-12);
            }
        }
        // n = −z exactly (the s = −1 branch) and n = +z.
        for n in [DVec3::NEG_Z, DVec3::Z] {
            assert_orthonormal(&Frame::new(n, n.extend(-1.0)).unwrap());
        }
    }

    #[test]
    fn random_frames_round_trip() {
        let mut rng = Rng(10);
        let mut r = || DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5);
        for i in 0..10_000 {
            let scale = [1e-25, 1.0, 1e30][i % 3];
            let (n, t, v) = (r() * scale, r() * scale, r());
            let Some(f) = Frame::new(n, t.extend(if i % 2 == 0 { 1.0 } else { -1.0 })) else {
                continue;
            };
            assert_orthonormal(&f);
            let l = f.to_local(v);
            assert!((f.to_world(l) - v).length() < 1e-12);
            assert!((l.z - v.dot(n.normalize())).abs() < 1e-12);
        }
    }
}
