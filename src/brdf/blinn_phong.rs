//! Normalized Blinn-Phong (Blinn 1977, "Models of light reflection for computer
//! synthesized pictures"; the (n+8)/(8π) normalization of Akenine-Möller, Haines &
//! Hoffman, *Real-Time Rendering*):
//!
//! f(wi, wo) = kd/π + ks (n+8)/(8π) (n·h)^n,  h = (wi + wo)/|wi + wo|.

use std::f64::consts::{FRAC_1_PI, TAU};

use glam::{DVec2, DVec3};

use super::math::{lobe, HH_MIN};
use super::warp::*;
use super::{Params, Sample};

/// Normalized Blinn-Phong (reciprocal).
pub fn eval(p: &Params, wi: DVec3, wo: DVec3) -> DVec3 {
    let diffuse = p.kd * FRAC_1_PI;
    let ht = wi + wo;
    let hh = ht.length_squared();
    if hh < HH_MIN {
        // wi ≈ −wo at the horizon: h undefined; specular 0.
        return diffuse;
    }
    let n_dot_h = ht.z / hh.sqrt();
    diffuse + p.ks * ((p.n + 8.0) * 0.125 * FRAC_1_PI * lobe(n_dot_h, p.n))
}

/// Mixture of cosine sampling (kd part, probability 1 − p_s) and the half-vector lobe
/// (probability p_s = mean ks/(mean kd + mean ks), [`spec_probability`]).
/// Half-vector lobe (Walter 2005, "Notes on the Ward BRDF", §4; Ashikhmin & Shirley
/// 2000): p_h(h) = (n+1)/(2π) (n·h)ⁿ, cos θh = u^(1/(n+1)), φh = 2π u₂; wi is the
/// reflection of wo about h and pdf(wi) = p_h/(4 h·wo). h·wo ≤ 0 or wi below the horizon
/// fails.
pub fn sample(p: &Params, wo: DVec3, u: DVec2) -> Option<Sample> {
    let (spec, ux, cx) = pick(u.x, spec_probability(p.kd, p.ks));
    let wi = if spec {
        let (c, s) = power_cos_c(ux, cx, p.n);
        reflect(wo, around(DVec3::Z, c, s, TAU * u.y))?
    } else {
        cosine_hemisphere_c(ux, cx, u.y)
    };
    finish(wi, pdf(p, wo, wi), |wi| eval(p, wi, wo))
}

/// (1 − p_s) cos θi/π + p_s (n+1)/(2π) (n·h)ⁿ/(4 h·wo), with h·wo = |wi + wo|/2.
pub fn pdf(p: &Params, wo: DVec3, wi: DVec3) -> f64 {
    let ps = spec_probability(p.kd, p.ks);
    let mut pdf = (1.0 - ps) * cosine_pdf(wi);
    let ht = wi + wo;
    let hh = ht.length_squared();
    // Guard: h undefined (wi ≈ −wo at the horizon): no specular density.
    if ps > 0.0 && hh >= HH_MIN {
        let l = hh.sqrt();
        pdf += ps * (p.n + 1.0) * 0.5 * FRAC_1_PI * lobe(ht.z / l, p.n) / (2.0 * l);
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
        // wi = wo = n: h = n → kd/π + ks (n+8)/(8π).
        let f = eval(&params(50.0), dir(0.0, 0.0), dir(0.0, 0.0));
        assert_close3(
            f,
            DVec3::splat(0.2 / PI + 0.5 * 58.0 / (8.0 * PI)),
            1e-14,
            "normal",
        );
        // wi at 60°, wo = n: h at 30° → (cos 30°)^n, n = 2 → 3/4.
        let f = eval(&params(2.0), dir(60.0, 0.0), dir(0.0, 0.0));
        assert_close3(
            f,
            DVec3::splat(0.2 / PI + 0.5 * 10.0 / (8.0 * PI) * 0.75),
            1e-14,
            "60°",
        );
    }
}
