//! Ward's anisotropic Gaussian model (Ward 1992, "Measuring and modeling anisotropic
//! reflection"):
//!
//! f(wi, wo) = kd/π + ks exp(−((h·t/αx)² + (h·b/αy)²)/(h·n)²) / (4π αx αy √(cos θi cos θo)),
//!
//! with h = wi + wo unnormalized (the exponent is homogeneous of degree 0 in h).
//! Roughnesses are clamped to [`ALPHA_MIN`](super::math::ALPHA_MIN),
//! [`ALPHA_MAX`](super::math::ALPHA_MAX).

use std::f64::consts::{FRAC_1_PI, PI, TAU};

use glam::{DVec2, DVec3};

use super::math::{clamp_alpha, ward_exp, DEN_MIN};
use super::warp::{cosine_hemisphere_c, cosine_pdf, finish, ln_c, pick, reflect, spec_probability};
use super::{Params, Sample};

/// Ward 1992 (reciprocal).
pub fn eval(p: &Params, wi: DVec3, wo: DVec3) -> DVec3 {
    let ax = clamp_alpha(p.alpha_x);
    let ay = clamp_alpha(p.alpha_y);
    let e = ward_exp(wi + wo, ax, ay);
    // Guard: both cosines tiny (√(cos θi cos θo) → 0): the quotient would overflow f32.
    let den = (4.0 * PI * ax * ay * (wi.z * wo.z).sqrt()).max(DEN_MIN);
    p.kd * FRAC_1_PI + p.ks * (e / den)
}

/// Walter 2005, "Notes on the Ward BRDF" (Tech. Rep. PCG-05-06), eqs. (6)–(9): the
/// half vector has slopes (αx √s cos 2πu₂, αy √s sin 2πu₂), s = −ln u₁ (Walter's
/// φh = atan(αy/αx tan 2πu₂), tan²θh = −ln u₁/(cos²φh/αx² + sin²φh/αy²), written without
/// atan: the slope is an anisotropic Gaussian), with density
/// p_h = exp(−tan²θh (cos²φh/αx² + sin²φh/αy²))/(π αx αy cos³θh); wi reflects wo about h,
/// pdf(wi) = p_h/(4 h·wo). h·wo ≤ 0 or wi below the horizon fails.
pub(crate) fn sample_half(p: &Params, wo: DVec3, u1: f64, c1: f64, u2: f64) -> Option<DVec3> {
    let (ax, ay) = (clamp_alpha(p.alpha_x), clamp_alpha(p.alpha_y));
    let r = (-ln_c(u1, c1)).sqrt();
    let (s, c) = (TAU * u2).sin_cos();
    let h = DVec3::new(ax * r * c, ay * r * s, 1.0).normalize();
    reflect(wo, h)
}

/// p_h/(4 h·wo) = exp(−q) |h̃|²/(2π αx αy (h̃·n)³) for the unnormalized h̃ = wi + wo.
pub(crate) fn pdf_half(p: &Params, wo: DVec3, wi: DVec3) -> f64 {
    let (ax, ay) = (clamp_alpha(p.alpha_x), clamp_alpha(p.alpha_y));
    let ht = wi + wo;
    let e = ward_exp(ht, ax, ay);
    // Guard: both cosines tiny, (h̃·n)³ → 0 (underflows in f32): the quotient would overflow.
    let den = (2.0 * PI * ax * ay * ht.z * ht.z * ht.z).max(DEN_MIN);
    ht.length_squared() * e / den
}

/// Mixture of cosine sampling (probability 1 − p_s) and Walter's half-vector sampling
/// (p_s = mean ks/(mean kd + mean ks), [`spec_probability`]).
pub fn sample(p: &Params, wo: DVec3, u: DVec2) -> Option<Sample> {
    let (spec, ux, cx) = pick(u.x, spec_probability(p.kd, p.ks));
    let wi = if spec {
        sample_half(p, wo, ux, cx, u.y)?
    } else {
        cosine_hemisphere_c(ux, cx, u.y)
    };
    finish(wi, pdf(p, wo, wi), |wi| eval(p, wi, wo))
}

/// (1 − p_s) cos θi/π + p_s p_h/(4 h·wo).
pub fn pdf(p: &Params, wo: DVec3, wi: DVec3) -> f64 {
    let ps = spec_probability(p.kd, p.ks);
    let mut pdf = (1.0 - ps) * cosine_pdf(wi);
    if ps > 0.0 {
        pdf += ps * pdf_half(p, wo, wi);
    }
    pdf
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::math::test_util::*;

    fn params(ax: f64, ay: f64) -> Params {
        Params {
            kd: DVec3::splat(0.2),
            ks: DVec3::splat(0.5),
            alpha_x: ax,
            alpha_y: ay,
            ..Params::default()
        }
    }

    #[test]
    fn known_values() {
        // wi = wo = n: h ∥ n, exponent 0 → kd/π + ks/(4π αx αy).
        let f = eval(&params(0.1, 0.3), dir(0.0, 0.0), dir(0.0, 0.0));
        assert_close3(
            f,
            DVec3::splat(0.2 / PI + 0.5 / (4.0 * PI * 0.03)),
            1e-14,
            "normal",
        );
        // wi = wo at θ along t: h = 2(sin θ, 0, cos θ), exponent tan²θ/αx²,
        // √(cos θi cos θo) = cos θ. θ = 45°, αx = 1: exp(−1).
        let f = eval(&params(1.0, 0.3), dir(45.0, 0.0), dir(45.0, 0.0));
        let want = 0.2 / PI + 0.5 * (-1.0f64).exp() / (4.0 * PI * 0.3 * 0.5f64.sqrt());
        assert_close3(f, DVec3::splat(want), 1e-13, "45°");
        // The same along b uses αy: exponent tan²θ/αy² = 1/0.09.
        let f = eval(&params(1.0, 0.3), dir(45.0, 90.0), dir(45.0, 90.0));
        let want = 0.2 / PI + 0.5 * (-1.0f64 / 0.09).exp() / (4.0 * PI * 0.3 * 0.5f64.sqrt());
        assert_close3(f, DVec3::splat(want), 1e-13, "45° along b");
    }

    /// Matches the formula written with the normalized half vector.
    #[test]
    fn matches_textbook_form() {
        let mut rng = Rng(4);
        for _ in 0..10_000 {
            let (wi, wo) = (random_dir(&mut rng, 89.99), random_dir(&mut rng, 89.99));
            let (ax, ay) = (rng.log_uniform(1e-2, 1.0), rng.log_uniform(1e-2, 1.0));
            let h = (wi + wo).normalize();
            let e = (-((h.x / ax).powi(2) + (h.y / ay).powi(2)) / (h.z * h.z)).exp();
            let want = 0.2 / PI + 0.5 * e / (4.0 * PI * ax * ay * (wi.z * wo.z).sqrt());
            let got = eval(&params(ax, ay), wi, wo);
            assert!(
                close(got.x, want, 1e-9, 1e-12),
                "{wi} {wo}: {got} vs {want}"
            );
        }
    }
}
