//! Ward's anisotropic Gaussian model (Ward 1992, "Measuring and modeling anisotropic
//! reflection"):
//!
//! f(wi, wo) = kd/π + ks exp(−((h·t/αx)² + (h·b/αy)²)/(h·n)²) / (4π αx αy √(cos θi cos θo)),
//!
//! with h = wi + wo unnormalized (the exponent is homogeneous of degree 0 in h).
//! Roughnesses are clamped to [`ALPHA_MIN`](super::math::ALPHA_MIN),
//! [`ALPHA_MAX`](super::math::ALPHA_MAX).

use std::f64::consts::{FRAC_1_PI, PI};

use glam::DVec3;

use super::math::{clamp_alpha, ward_exp, DEN_MIN};
use super::Params;

/// Ward 1992 (reciprocal).
pub fn eval(p: &Params, wi: DVec3, wo: DVec3) -> DVec3 {
    let ax = clamp_alpha(p.alpha_x);
    let ay = clamp_alpha(p.alpha_y);
    let e = ward_exp(wi + wo, ax, ay);
    // Guard: both cosines tiny (√(cos θi cos θo) → 0): the quotient would overflow f32.
    let den = (4.0 * PI * ax * ay * (wi.z * wo.z).sqrt()).max(DEN_MIN);
    p.kd * FRAC_1_PI + p.ks * (e / den)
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
