//! Ashikhmin & Shirley 2000, "An anisotropic Phong BRDF model":
//!
//! f = f_spec + f_diff,
//! f_spec = √((nu+1)(nv+1))/(8π) · (n·h)^((nu (h·t)² + nv (h·b)²)/(1 − (h·n)²))
//!          / ((h·wi) max(cos θi, cos θo)) · F(h·wi),   F(c) = rs + (1 − rs)(1 − c)⁵,
//! f_diff = 28 rd/(23π) (1 − rs) (1 − (1 − cos θi/2)⁵) (1 − (1 − cos θo/2)⁵),
//!
//! with h = (wi + wo)/|wi + wo|. Written for evaluation:
//! - the exponent's denominator 1 − (h·n)² is (h·t)² + (h·b)² (equal for unit h; the
//!   difference form cancels catastrophically near h = n, even in f64);
//! - h·wi = h·wo = |wi + wo|/2 for unit vectors, used so the model is exactly
//!   reciprocal for the nearly-unit f32-rounded inputs too.

use std::f64::consts::{FRAC_1_PI, PI, TAU};

use glam::{DVec2, DVec3};

use super::math::{lobe, pow5, schlick, DEN_MIN, HH_MIN};
use super::warp::*;
use super::{Params, Sample};

/// Ashikhmin–Shirley (reciprocal: symmetric in cos θi, cos θo and h·wi = h·wo).
pub fn eval(p: &Params, wi: DVec3, wo: DVec3) -> DVec3 {
    let g = |c: f64| 1.0 - pow5(1.0 - 0.5 * c);
    let diffuse = p.rd * (DVec3::ONE - p.rs) * (28.0 / 23.0 * FRAC_1_PI * g(wi.z) * g(wo.z));
    let ht = wi + wo;
    let hh = ht.length_squared();
    if hh < HH_MIN {
        // wi ≈ −wo at the horizon: h undefined; specular 0.
        return diffuse;
    }
    let l = hh.sqrt();
    let h = ht / l;
    let sxy = h.x * h.x + h.y * h.y;
    // Guard h = n: the exponent is 0/0, but the base n·h is 1, so the factor is 1 for
    // any finite exponent; take 0.
    let e = if sxy > 0.0 {
        (p.nu * h.x * h.x + p.nv * h.y * h.y) / sxy
    } else {
        0.0
    };
    let norm = ((p.nu + 1.0) * (p.nv + 1.0)).sqrt() / (8.0 * PI);
    let h_dot_k = 0.5 * l;
    // Guard: both cosines tiny, the denominator → 0 and the f32 quotient would overflow.
    let den = (h_dot_k * wi.z.max(wo.z)).max(DEN_MIN);
    diffuse + schlick(p.rs, h_dot_k) * (norm * lobe(h.z, e) / den)
}

/// The probability of sampling the specular lobe: p_s = mean F(cos θo)/(mean F(cos θo)
/// + mean rd (1 − rs)) with F Schlick's Fresnel of rs ([`spec_probability`]).
pub fn spec_prob(p: &Params, wo: DVec3) -> f64 {
    spec_probability(p.rd * (DVec3::ONE - p.rs), schlick(p.rs, wo.z))
}

/// Ashikhmin & Shirley 2000, §5 (eqs. 9–10): φh from the quadrant formula
/// φ = atan(√((nu+1)/(nv+1)) tan(π ξ/2)) — written without atan over the whole circle
/// as (cos φ, sin φ) ∝ (√(nv+1) cos 2πu₁, √(nu+1) sin 2πu₁), the same distribution —
/// and cos θh = u₂^(1/(nu cos²φ + nv sin²φ + 1)); p_h(h) = √((nu+1)(nv+1))/(2π)
/// (n·h)^(nu cos²φ + nv sin²φ), pdf(wi) = p_h/(4 h·wo). Mixed with cosine sampling for
/// the diffuse term (probability 1 − [`spec_prob`]). h·wo ≤ 0 or wi below the horizon
/// fails.
pub fn sample(p: &Params, wo: DVec3, u: DVec2) -> Option<Sample> {
    let (spec, ux, cx) = pick(u.x, spec_prob(p, wo));
    let wi = if spec {
        let (s, c) = (TAU * ux).sin_cos();
        let (x, y) = ((p.nv + 1.0).sqrt() * c, (p.nu + 1.0).sqrt() * s);
        let l = (x * x + y * y).sqrt();
        let (cp, sp) = (x / l, y / l);
        let e = p.nu * cp * cp + p.nv * sp * sp;
        let (ct, st) = power_cos(u.y, e);
        reflect(wo, DVec3::new(st * cp, st * sp, ct))?
    } else {
        cosine_hemisphere_c(ux, cx, u.y)
    };
    finish(wi, pdf(p, wo, wi), |wi| eval(p, wi, wo))
}

/// (1 − p_s) cos θi/π + p_s p_h/(4 h·wo), h·wo = |wi + wo|/2; the exponent is evaluated
/// as in [`eval`] (and is 0 at h = n, where the lobe factor is 1).
pub fn pdf(p: &Params, wo: DVec3, wi: DVec3) -> f64 {
    let ps = spec_prob(p, wo);
    let mut pdf = (1.0 - ps) * cosine_pdf(wi);
    let ht = wi + wo;
    let hh = ht.length_squared();
    // Guard: h undefined (wi ≈ −wo at the horizon): no specular density.
    if ps > 0.0 && hh >= HH_MIN {
        let l = hh.sqrt();
        let h = ht / l;
        let sxy = h.x * h.x + h.y * h.y;
        // Guard h = n: 0/0 exponent; the base is 1, take 0.
        let e = if sxy > 0.0 {
            (p.nu * h.x * h.x + p.nv * h.y * h.y) / sxy
        } else {
            0.0
        };
        let norm = ((p.nu + 1.0) * (p.nv + 1.0)).sqrt() * 0.5 * FRAC_1_PI;
        pdf += ps * norm * lobe(h.z, e) / (2.0 * l);
    }
    pdf
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::math::test_util::*;

    fn params(nu: f64, nv: f64) -> Params {
        Params {
            rd: DVec3::splat(0.2),
            rs: DVec3::splat(0.5),
            nu,
            nv,
            ..Params::default()
        }
    }

    #[test]
    fn known_values() {
        // wi = wo = n: h = n, lobe 1, h·wi = 1, max cos = 1, F = rs;
        // diffuse 28/(23π) rd (1 − rs) (1 − 2⁻⁵)².
        let f = eval(&params(100.0, 10.0), dir(0.0, 0.0), dir(0.0, 0.0));
        let spec = (101.0f64 * 11.0).sqrt() / (8.0 * PI) * 0.5;
        let diff = 28.0 / (23.0 * PI) * 0.2 * 0.5 * (31.0f64 / 32.0).powi(2);
        assert_close3(f, DVec3::splat(spec + diff), 1e-14, "normal");
        // wi at 60° along t, wo = n: h at 30° along t, exponent nu, n·h = cos 30°,
        // h·wi = cos 30°, max cos = 1, F = rs + (1 − rs)(1 − cos 30°)⁵.
        let c30 = 0.75f64.sqrt();
        let f = eval(&params(4.0, 10.0), dir(60.0, 0.0), dir(0.0, 0.0));
        let spec = (5.0f64 * 11.0).sqrt() / (8.0 * PI) * c30.powi(4) / c30
            * (0.5 + 0.5 * (1.0 - c30).powi(5));
        let diff = 28.0 / (23.0 * PI) * 0.2 * 0.5 * (1.0 - 0.75f64.powi(5)) * (31.0 / 32.0);
        assert_close3(f, DVec3::splat(spec + diff), 1e-13, "60° along t");
    }

    /// Matches the paper's formula written with dot products and 1 − (h·n)² (for
    /// exponents and angles where that form is itself accurate in f64).
    #[test]
    fn matches_textbook_form() {
        let mut rng = Rng(6);
        for _ in 0..10_000 {
            let (wi, wo) = (random_dir(&mut rng, 89.99), random_dir(&mut rng, 89.99));
            let (nu, nv) = (rng.log_uniform(1.0, 1e3), rng.log_uniform(1.0, 1e3));
            let h = (wi + wo).normalize();
            if 1.0 - h.z * h.z < 1e-6 {
                continue;
            }
            let e = (nu * h.x * h.x + nv * h.y * h.y) / (1.0 - h.z * h.z);
            let hk = h.dot(wi);
            let fr = 0.5 + 0.5 * (1.0 - hk).powi(5);
            let spec = ((nu + 1.0) * (nv + 1.0)).sqrt() / (8.0 * PI) * h.z.powf(e)
                / (hk * wi.z.max(wo.z))
                * fr;
            let diff = 28.0 / (23.0 * PI)
                * 0.2
                * 0.5
                * (1.0 - (1.0 - wi.z / 2.0).powi(5))
                * (1.0 - (1.0 - wo.z / 2.0).powi(5));
            let got = eval(&params(nu, nv), wi, wo);
            assert!(
                close(got.x, spec + diff, 1e-8, 1e-12),
                "{wi} {wo}: {got} vs {}",
                spec + diff
            );
        }
    }
}
