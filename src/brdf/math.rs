//! Shared f64 helpers and guard constants of the BRDF references, mirrored one to one by
//! `shaders/include/math.glsl`.
//!
//! The guards exist so the f32 GLSL stays finite for every finite input; the references
//! apply the same guards so both sides compute the same function. None of them engages
//! for unit directions with cos θ ≥ 1e-5 (≈ 89.9994°) and α in [1e-4, 1], so in the
//! tested domain the references are the plain formulas.

use glam::DVec3;

/// Smallest value a guarded denominator may take. Every guarded denominator is at least
/// ~1e-26 in the tested domain (α ≥ 1e-6, cos θ ≥ 1.7e-4); below, the f32 quotient would
/// overflow. Numerators are bounded (≤ ~1e5 · colour), so results stay under ~1e35.
pub const DEN_MIN: f64 = 1e-30;

/// Smallest |wi + wo|² for which the half vector is used. Below it (only when both
/// cosines are < ~1e-15 and wi ≈ −wo) h is undefined; the specular term is set to 0.
pub const HH_MIN: f64 = 1e-30;

/// Roughness range the models accept (they are meant for α ≲ 1): below 1e-6 the f32
/// peaks 1/(π α²) (times 1/cos² at grazing) approach the f32 range; above 10 the GGX
/// bracket (≥ 1/α²) gets small enough that D = 1/(π α² bracket²) times the guarded
/// 1/[`DEN_MIN`] could overflow.
pub const ALPHA_MIN: f64 = 1e-6;
/// See [`ALPHA_MIN`].
pub const ALPHA_MAX: f64 = 10.0;

/// Clamps a roughness to [`ALPHA_MIN`, `ALPHA_MAX`].
pub fn clamp_alpha(a: f64) -> f64 {
    a.clamp(ALPHA_MIN, ALPHA_MAX)
}

/// x⁵ by multiplication.
pub fn pow5(x: f64) -> f64 {
    let x2 = x * x;
    x2 * x2 * x
}

/// max(0, x)^e with 0⁰ = 1 (IEEE `pow`; so an exponent of 0 gives a constant lobe of 1
/// everywhere, and e > 0 gives 0 where x ≤ 0).
pub fn lobe(x: f64, e: f64) -> f64 {
    x.max(0.0).powf(e)
}

/// Schlick's Fresnel approximation F = f0 + (1 − f0)(1 − c)⁵, per channel.
/// `1 − c` is clamped at 0 (c may exceed 1 by rounding for nearly-unit inputs).
pub fn schlick(f0: DVec3, c: f64) -> DVec3 {
    f0 + (DVec3::ONE - f0) * pow5((1.0 - c).max(0.0))
}

/// The Ward exponential exp(−((h̃·t/αx)² + (h̃·b/αy)²)/(h̃·n)²) for the unnormalized
/// half vector h̃ = wi + wo (the exponent is homogeneous of degree 0 in h̃).
/// Guard: (h̃·n)² is clamped at [`DEN_MIN`] (both cosines tiny, (h̃·n)² underflows in f32:
/// 0/0 when h̃ ∥ n).
pub fn ward_exp(ht: DVec3, ax: f64, ay: f64) -> f64 {
    let tx = ht.x / ax;
    let ty = ht.y / ay;
    (-(tx * tx + ty * ty) / (ht.z * ht.z).max(DEN_MIN)).exp()
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Shared test helpers: a deterministic generator and direction sweeps.

    use glam::DVec3;

    /// SplitMix64: small, deterministic, good enough for sweeps.
    pub struct Rng(pub u64);

    impl Rng {
        pub fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [0, 1).
        pub fn f64(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        /// Log-uniform in [lo, hi].
        pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
            (lo.ln() + self.f64() * (hi.ln() - lo.ln())).exp()
        }
    }

    /// The unit direction at polar angle θ (degrees, from the normal) and azimuth φ
    /// (degrees, from the tangent).
    pub fn dir(theta_deg: f64, phi_deg: f64) -> DVec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }

    /// A direction rounded to f32 per component, as the GPU sees it.
    pub fn round32(v: DVec3) -> DVec3 {
        DVec3::new(v.x as f32 as f64, v.y as f32 as f64, v.z as f32 as f64)
    }

    /// A random upper-hemisphere direction, θ up to `max_theta_deg`, biased so that
    /// grazing angles and the normal are both well represented.
    pub fn random_dir(rng: &mut Rng, max_theta_deg: f64) -> DVec3 {
        let u = rng.f64();
        let theta = match rng.next_u64() % 4 {
            0 => max_theta_deg - u * 0.1, // grazing
            1 => u * 1e-2,                // near the normal
            _ => u * max_theta_deg,
        };
        dir(theta.clamp(0.0, max_theta_deg), rng.f64() * 360.0)
    }

    /// Relative difference with an absolute floor.
    pub fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
    }

    /// Asserts two colours are close per channel.
    #[track_caller]
    pub fn assert_close3(a: DVec3, b: DVec3, rel: f64, what: &str) {
        for i in 0..3 {
            assert!(
                close(a[i], b[i], rel, 1e-300),
                "{what}: {a} vs {b} (channel {i})"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_util::*;
    use super::*;
    use crate::brdf::{BrdfKind, Material, Params};

    #[test]
    fn helpers_known_values() {
        assert_eq!(pow5(2.0), 32.0);
        assert_eq!(lobe(0.0, 0.0), 1.0);
        assert_eq!(lobe(-0.5, 0.0), 1.0);
        assert_eq!(lobe(-0.5, 3.0), 0.0);
        assert_eq!(lobe(0.5, 2.0), 0.25);
        // Schlick at normal incidence (c = 1) is f0; at c = 0 it is 1.
        assert_eq!(schlick(DVec3::splat(0.04), 1.0), DVec3::splat(0.04));
        assert_eq!(schlick(DVec3::splat(0.04), 0.0), DVec3::ONE);
        assert_eq!(ward_exp(DVec3::new(0.0, 0.0, 2.0), 1e-4, 1e-4), 1.0);
        // tan²θ/α² = 1 at h̃ = (1, 0, 1), α = 1.
        assert!((ward_exp(DVec3::new(1.0, 0.0, 1.0), 1.0, 0.5) - (-1.0f64).exp()).abs() < 1e-15);
    }

    fn random_params(rng: &mut Rng) -> Params {
        let exps = [0.0, 1.0, 10.0, 1e3, 1e4, 1e6];
        let e = |rng: &mut Rng| {
            if rng.next_u64().is_multiple_of(2) {
                exps[(rng.next_u64() % exps.len() as u64) as usize]
            } else {
                rng.log_uniform(1.0, 1e6)
            }
        };
        let c = |rng: &mut Rng| DVec3::new(rng.f64(), rng.f64(), rng.f64());
        Params {
            kd: c(rng),
            ks: c(rng),
            n: e(rng),
            alpha_x: rng.log_uniform(1e-4, 1.0),
            alpha_y: rng.log_uniform(1e-4, 1.0),
            nu: e(rng),
            nv: e(rng),
            rd: c(rng),
            rs: c(rng),
            f0: c(rng),
            factor: 0,
        }
        .rounded_to_f32()
    }

    /// Non-negativity, finiteness and (for the reciprocal models) reciprocity over a
    /// sweep: θ up to 89.99°, α 1e-4..1, exponents 0..1e6, f32-rounded inputs.
    #[test]
    fn sweep_nonnegative_finite_reciprocal() {
        let mut rng = Rng(7);
        for kind in BrdfKind::ALL {
            for _ in 0..20_000 {
                let mut m = Material::new(kind);
                m.params = random_params(&mut rng);
                let wi = round32(random_dir(&mut rng, 89.99));
                let wo = round32(random_dir(&mut rng, 89.99));
                let f = m.eval(wi, wo);
                assert!(
                    f.is_finite() && f.min_element() >= 0.0,
                    "{kind:?} {m:?} {wi} {wo}: {f}"
                );
                let mut spec_only = m;
                if kind == BrdfKind::Banks {
                    // Banks's diffuse term kd √(1 − (wi·t)²) depends on wi alone: only
                    // the specular term is reciprocal.
                    spec_only.params.kd = DVec3::ZERO;
                }
                let a = spec_only.eval(wi, wo);
                let b = spec_only.eval(wo, wi);
                assert_close3(a, b, 1e-12, &format!("{kind:?} reciprocity {wi} {wo}"));
            }
        }
    }

    /// Extreme but finite inputs: tiny (denormal) cosines, exponents to 1e8, α out of range.
    #[test]
    fn extremes_stay_finite() {
        let zs: [f64; 7] = [1e-45, 1e-38, 1e-20, 1e-8, 1e-5, 0.5, 1.0];
        let mut rng = Rng(11);
        for kind in BrdfKind::ALL {
            for &z1 in &zs {
                for &z2 in &zs {
                    for &(e, a) in &[(0.0, 1e-9), (1e8, 1e-4), (1.0, 1e3), (1e6, 1.0)] {
                        let mut m = Material::new(kind);
                        m.params.n = e;
                        m.params.nu = e;
                        m.params.nv = e * 0.5;
                        m.params.alpha_x = a;
                        m.params.alpha_y = a * 2.0;
                        let p = rng.f64() * std::f64::consts::TAU;
                        let s = (1.0 - z1 * z1).sqrt();
                        let wi = DVec3::new(s * p.cos(), s * p.sin(), z1);
                        let s2 = (1.0 - z2 * z2).sqrt();
                        for wo in [DVec3::new(-s2 * p.cos(), -s2 * p.sin(), z2), wi] {
                            let f = m.eval(wi, wo);
                            assert!(
                                f.is_finite() && f.min_element() >= 0.0,
                                "{kind:?} {wi} {wo} {f}"
                            );
                            assert!(f.max_element() < 1e37, "{kind:?} {wi} {wo} {f}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn horizon_rule() {
        for kind in BrdfKind::ALL {
            let m = Material::new(kind);
            let up = dir(10.0, 0.0);
            let down = DVec3::new(0.3, 0.0, -0.9);
            let flat = DVec3::new(1.0, 0.0, 0.0);
            assert_eq!(m.eval(up, down), DVec3::ZERO);
            assert_eq!(m.eval(down, up), DVec3::ZERO);
            assert_eq!(m.eval(flat, up), DVec3::ZERO);
        }
    }
}
