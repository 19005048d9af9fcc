//! Normalized Phong (Phong 1975, "Illumination for computer generated pictures";
//! energy-normalized, reciprocal form of Lewis 1994, "Making shaders more physically
//! plausible"):
//!
//! f(wi, wo) = kd/π + ks (n+2)/(2π) max(0, r·wo)^n,  r = 2(n·wi)n − wi = (−wi.x, −wi.y, wi.z).
//!
//! r·wo is evaluated as 1 − |r − wo|²/2, equal for unit vectors. This is the definition
//! both sides use: for the f32-rounded, nearly-unit inputs the two forms differ by
//! ~1e-7, which x^n amplifies n-fold (1e-3 at n = 1e4), while the deficit form is a
//! sum of squares the GPU gets to a few ulp (see `shaders/brdf/phong.glsl`).

use std::f64::consts::{FRAC_1_PI, TAU};

use glam::{DVec2, DVec3};

use super::math::lobe;
use super::warp::*;
use super::{Params, Sample};

/// Normalized Phong (reciprocal: |r(wi) − wo| = |r(wo) − wi|).
pub fn eval(p: &Params, wi: DVec3, wo: DVec3) -> DVec3 {
    let d = DVec3::new(-wi.x - wo.x, -wi.y - wo.y, wi.z - wo.z); // r − wo
    let r_dot_wo = 1.0 - 0.5 * d.length_squared();
    // n = 0: lobe 1 everywhere (0⁰ = 1); r·wo ≤ 0 with n > 0: lobe 0.
    p.kd * FRAC_1_PI + p.ks * ((p.n + 2.0) * 0.5 * FRAC_1_PI * lobe(r_dot_wo, p.n))
}

/// The probability of sampling the cosⁿ lobe: mean ks/(mean kd + mean ks)
/// ([`spec_probability`]), and 0 for n = 0, where the "lobe" is the constant ks (n+2)/(2π)
/// over the whole hemisphere, which only cosine sampling covers.
pub fn spec_prob(p: &Params) -> f64 {
    if p.n > 0.0 {
        spec_probability(p.kd, p.ks)
    } else {
        0.0
    }
}

/// Mixture of cosine sampling (kd part) and the normalized lobe (n+1)/(2π) cosⁿ α about the
/// mirror direction r = (−wo.x, −wo.y, wo.z) (Lafortune & Willems 1994, "Using the
/// modified Phong reflectance model for physically based rendering"):
/// cos α = u^(1/(n+1)), φ = 2π u₂ about r ([`power_cos`]); lobe directions below the
/// horizon fail.
pub fn sample(p: &Params, wo: DVec3, u: DVec2) -> Option<Sample> {
    let (spec, ux, cx) = pick(u.x, spec_prob(p));
    let wi = if spec {
        let r = DVec3::new(-wo.x, -wo.y, wo.z);
        let (c, s) = power_cos_c(ux, cx, p.n);
        around(r, c, s, TAU * u.y)
    } else {
        cosine_hemisphere_c(ux, cx, u.y)
    };
    finish(wi, pdf(p, wo, wi), |wi| eval(p, wi, wo))
}

/// (1 − p_s) cos θi/π + p_s (n+1)/(2π) max(0, r·wi)ⁿ, with r·wi = 1 − |r − wi|²/2 as in
/// [`eval`].
pub fn pdf(p: &Params, wo: DVec3, wi: DVec3) -> f64 {
    let ps = spec_prob(p);
    let mut pdf = (1.0 - ps) * cosine_pdf(wi);
    if ps > 0.0 {
        let d = DVec3::new(-wi.x - wo.x, -wi.y - wo.y, wi.z - wo.z);
        let x = 1.0 - 0.5 * d.length_squared();
        pdf += ps * (p.n + 1.0) * 0.5 * FRAC_1_PI * lobe(x, p.n);
    }
    pdf
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::brdf::math::test_util::*;

    fn params(n: f64) -> Params {
        Params {
            kd: DVec3::splat(0.2),
            ks: DVec3::splat(0.5),
            n,
            ..Params::default()
        }
    }

    #[test]
    fn known_values() {
        // Normal incidence, mirror direction: r·wo = 1 → kd/π + ks (n+2)/(2π).
        let f = eval(&params(50.0), dir(0.0, 0.0), dir(0.0, 0.0));
        assert_close3(
            f,
            DVec3::splat(0.2 / PI + 0.5 * 52.0 / (2.0 * PI)),
            1e-14,
            "normal",
        );
        // wi at 30°, wo its mirror (azimuth + 180°): r·wo = 1 again.
        let f = eval(&params(50.0), dir(30.0, 0.0), dir(30.0, 180.0));
        assert_close3(
            f,
            DVec3::splat(0.2 / PI + 0.5 * 52.0 / (2.0 * PI)),
            1e-14,
            "mirror",
        );
        // wi at 60°, wo = n: r·wo = cos 60° = 1/2; n = 2 → ks·4/(2π)·1/4.
        let f = eval(&params(2.0), dir(60.0, 0.0), dir(0.0, 0.0));
        assert_close3(
            f,
            DVec3::splat(0.2 / PI + 0.5 * 4.0 / (2.0 * PI) * 0.25),
            1e-14,
            "60°",
        );
        // wi = wo at 60°: r·wo = cos 120° < 0 → specular 0 (n > 0), constant ks/π at n = 0.
        let f = eval(&params(2.0), dir(60.0, 0.0), dir(60.0, 0.0));
        assert_close3(f, DVec3::splat(0.2 / PI), 1e-14, "back");
        let f = eval(&params(0.0), dir(60.0, 0.0), dir(60.0, 0.0));
        assert_close3(f, DVec3::splat(0.2 / PI + 0.5 / PI), 1e-14, "n = 0");
    }

    /// The deficit form equals the textbook r·wo for exact unit vectors.
    #[test]
    fn matches_textbook_form() {
        let mut rng = Rng(1);
        for _ in 0..10_000 {
            let (wi, wo) = (random_dir(&mut rng, 89.99), random_dir(&mut rng, 89.99));
            let n = rng.log_uniform(1.0, 1e3);
            let r = DVec3::new(-wi.x, -wi.y, wi.z);
            let x = r.dot(wo).max(0.0).powf(n);
            let want = 0.2 / PI + 0.5 * (n + 2.0) / (2.0 * PI) * x;
            let got = eval(&params(n), wi, wo);
            assert!(
                close(got.x, want, 1e-9, 1e-12),
                "{wi} {wo} {n}: {got} vs {want}"
            );
        }
    }
}
