//! Banks's anisotropic model (Banks 1994, "Illumination in diverse codimensions"), in the
//! form of Heidrich & Seidel 1998, "Efficient rendering of anisotropic surfaces using
//! computer graphics hardware":
//!
//! f(wi, wo) = (kd √(1−(wi·t)²) + ks max(0, √(1−(wi·t)²) √(1−(wo·t)²) − (wi·t)(wo·t))^n) / π.
//!
//! **Not reciprocal**: the diffuse term kd √(1 − (wi·t)²) depends on wi alone. The
//! specular term is symmetric in wi and wo.
//!
//! The model depends on the directions only through a = wi·t and c = wo·t (clamped to
//! [−1, 1] so that non-unit inputs keep the square roots real); √(1 − a²) is taken
//! literally, which makes it exact in f64 for f32 inputs.

use std::f64::consts::FRAC_1_PI;

use glam::DVec3;

use super::math::lobe;
use super::Params;

/// Banks / Heidrich–Seidel (specular part reciprocal, diffuse part not).
pub fn eval(p: &Params, wi: DVec3, wo: DVec3) -> DVec3 {
    // Clamp: |wi·t| may exceed 1 for non-unit inputs; 1 − a² < 0 would give NaN.
    let a = wi.x.clamp(-1.0, 1.0);
    let c = wo.x.clamp(-1.0, 1.0);
    let sa = (1.0 - a * a).sqrt();
    let sc = (1.0 - c * c).sqrt();
    // n = 0: lobe 1 everywhere (0⁰ = 1); x ≤ 0 with n > 0: lobe 0.
    (p.kd * sa + p.ks * lobe(sa * sc - a * c, p.n)) * FRAC_1_PI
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
        // wi = wo = n: a = c = 0, x = 1 → (kd + ks)/π.
        let f = eval(&params(50.0), dir(0.0, 0.0), dir(0.0, 0.0));
        assert_close3(f, DVec3::splat(0.7 / PI), 1e-14, "normal");
        // wi at 30° along t, wo its mirror: a = 1/2, c = −1/2, x = 3/4 + 1/4 = 1
        // → (kd cos 30° + ks)/π.
        let f = eval(&params(50.0), dir(30.0, 0.0), dir(30.0, 180.0));
        assert_close3(
            f,
            DVec3::splat((0.2 * 0.75f64.sqrt() + 0.5) / PI),
            1e-14,
            "mirror",
        );
        // wi = wo at 30° along t: x = 3/4 − 1/4 = 1/2; n = 3 → 1/8.
        let f = eval(&params(3.0), dir(30.0, 0.0), dir(30.0, 0.0));
        assert_close3(
            f,
            DVec3::splat((0.2 * 0.75f64.sqrt() + 0.5 / 8.0) / PI),
            1e-14,
            "same",
        );
        // Directions ⟂ t (in the bitangent–normal plane): a = c = 0 → x = 1 whatever the angles.
        let f = eval(&params(1e4), dir(70.0, 90.0), dir(20.0, 270.0));
        assert_close3(f, DVec3::splat(0.7 / PI), 1e-14, "perpendicular");
    }

    #[test]
    fn diffuse_not_reciprocal() {
        let p = params(10.0);
        let (wi, wo) = (dir(60.0, 0.0), dir(10.0, 90.0));
        assert!((eval(&p, wi, wo) - eval(&p, wo, wi)).length() > 1e-3);
    }

    /// Matches the formula written with dot products and √(1 − (w·t)²) for unit vectors
    /// (the GLSL's deficit identity is checked against this form there).
    #[test]
    fn matches_textbook_form() {
        let mut rng = Rng(3);
        let t = DVec3::X;
        for _ in 0..10_000 {
            let (wi, wo) = (random_dir(&mut rng, 89.99), random_dir(&mut rng, 89.99));
            let n = rng.log_uniform(1.0, 1e3);
            let (a, c) = (wi.dot(t), wo.dot(t));
            let (sa, sc) = (wi.cross(t).length(), wo.cross(t).length());
            let want = (0.2 * sa + 0.5 * (sa * sc - a * c).max(0.0).powf(n)) / PI;
            let got = eval(&params(n), wi, wo);
            assert!(
                close(got.x, want, 1e-9, 1e-12),
                "{wi} {wo} {n}: {got} vs {want}"
            );
        }
    }
}
