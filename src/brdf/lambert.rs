//! Lambertian diffuse reflection (Lambert 1760, *Photometria*):
//!
//! f(wi, wo) = kd / π.

use std::f64::consts::FRAC_1_PI;

use glam::{DVec2, DVec3};

use super::warp::{cosine_hemisphere, cosine_pdf, finish};
use super::{Params, Sample};

/// f(wi, wo) = kd/π (reciprocal).
pub fn eval(p: &Params, _wi: DVec3, _wo: DVec3) -> DVec3 {
    p.kd * FRAC_1_PI
}

/// Cosine-weighted hemisphere sampling (Malley's method; Pharr, Jakob & Humphreys,
/// *PBRT* 3rd ed. §13.6.3): pdf(wi) = cos θi/π, so weight = kd exactly.
pub fn sample(p: &Params, wo: DVec3, u: DVec2) -> Option<Sample> {
    let wi = cosine_hemisphere(u);
    finish(wi, pdf(p, wo, wi), |wi| eval(p, wi, wo))
}

/// pdf(wi) = cos θi/π.
pub fn pdf(_p: &Params, _wo: DVec3, wi: DVec3) -> f64 {
    cosine_pdf(wi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::math::test_util::*;

    #[test]
    fn known_value() {
        let p = Params {
            kd: DVec3::new(0.5, 0.25, 1.0),
            ..Params::default()
        };
        // Independent of the directions: kd/π.
        for (wi, wo) in [
            (dir(0.0, 0.0), dir(0.0, 0.0)),
            (dir(89.99, 30.0), dir(45.0, 200.0)),
        ] {
            assert_close3(
                eval(&p, wi, wo),
                DVec3::new(0.5, 0.25, 1.0) / std::f64::consts::PI,
                1e-15,
                "lambert",
            );
        }
    }
}
