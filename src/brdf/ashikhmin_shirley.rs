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

use std::f64::consts::{FRAC_1_PI, PI};

use glam::DVec3;

use super::math::{lobe, pow5, schlick, DEN_MIN, HH_MIN};
use super::Params;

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
