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

use std::f64::consts::{FRAC_1_PI, PI};

use glam::{DVec2, DVec3};

use super::math::{lobe, DEN_MIN};
use super::warp::{cosine_hemisphere_c, cosine_pdf, finish, pick, spec_probability};
use super::{Params, Sample};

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

/// Scale of the logistic in θ that samples the specular lobe: cosⁿ δ ≈ exp(−n δ²/2) has
/// variance 1/n, and the logistic's is s²π²/3, so s = √(3/n)/π, capped at
/// [`LOGISTIC_S_MAX`] (n → 0: a nearly flat density in θ).
pub fn logistic_scale(n: f64) -> f64 {
    if n > 0.0 {
        ((3.0 / n).sqrt() * FRAC_1_PI).min(LOGISTIC_S_MAX)
    } else {
        LOGISTIC_S_MAX
    }
}

/// Largest logistic scale (radians); see [`logistic_scale`].
pub const LOGISTIC_S_MAX: f64 = 1.0;

/// Logistic CDF 1/(1 + e^(−x/s)), with e^(−x/s) capped (an overflowing exponential
/// gives the limit 0 anyway; the cap keeps the f32 twin away from inf).
fn logistic_cdf(x: f64, s: f64) -> f64 {
    1.0 / (1.0 + (-x / s).min(80.0).exp())
}

/// The lobe geometry for wo: c = wo·t, √(1 − c²), θ* = atan2(√(1 − c²), −c) (the angle
/// from t of the lobe's cone, wi·t = −wo·t), and the truncated logistic's
/// F(−θ*), 1 − F(π − θ*) and Z = F(π − θ*) − F(−θ*).
struct Cone {
    c: f64,
    sc: f64,
    theta: f64,
    s: f64,
    f_lo: f64,
    g_hi: f64,
    z: f64,
}

fn cone(p: &Params, wo: DVec3) -> Cone {
    // Clamp: |wo·t| may exceed 1 for non-unit inputs (as in eval).
    let c = wo.x.clamp(-1.0, 1.0);
    let sc = (1.0 - c * c).sqrt();
    let theta = sc.atan2(-c);
    let s = logistic_scale(p.n);
    let f_lo = logistic_cdf(-theta, s);
    let g_hi = logistic_cdf(-(PI - theta), s);
    Cone {
        c,
        sc,
        theta,
        s,
        f_lo,
        g_hi,
        z: 1.0 - f_lo - g_hi,
    }
}

/// Banks has no closed-form sampler. Documented choice: a mixture of cosine sampling
/// (the diffuse term, probability 1 − p_s, p_s = mean ks/(mean kd + mean ks),
/// [`spec_probability`]) and a lobe sampler in spherical coordinates about the tangent:
/// wi = (cos θ, sin θ cos ψ, sin θ sin ψ) with
/// - θ = θ* + δ, δ from a logistic of scale s ([`logistic_scale`]) truncated to
///   θ ∈ [0, π] (inverse CDF, closed form: δ = s ln(v/(1 − v)), v = F(−θ*) + u₁ Z, with
///   1 − v formed as a positive sum); the specular lobe is exactly cosⁿ(θ − θ*), a
///   function of θ alone, peaking on the cone wi·t = −wo·t;
/// - ψ ∈ (0, π) with density sin ψ/2 (cos ψ = 1 − 2u₂): the upper half of each cone,
///   weighted by the cos θi = sin θ sin ψ factor of the integrand.
///
/// Its density in solid angle (dω = sin θ dθ dψ) is
/// pdf_s = p_log(δ)/Z · sin ψ/(2 sin θ) = p_log(δ) wi.z/(2 Z (1 − (wi·t)²)).
/// **Unbiased:** pdf_s > 0 on the whole open upper hemisphere (the logistic and sin ψ
/// densities are positive on their open domains) and so is the cosine pdf, hence the
/// mixture's pdf is positive wherever f cos θi is, and E\[weight\] = ∫ f cos θi dωi.
/// The lobe never loses mass below the horizon.
pub fn sample(p: &Params, wo: DVec3, u: DVec2) -> Option<Sample> {
    let (spec, ux, cx) = pick(u.x, spec_probability(p.kd, p.ks));
    let wi = if spec {
        let k = cone(p, wo);
        let v = k.f_lo + ux * k.z;
        // 1 − u' is the complement from pick (u' may be within rounding of 1).
        let w = k.g_hi + cx * k.z;
        let d = (k.s * (v.ln() - w.ln())).clamp(-k.theta, PI - k.theta);
        let (sd, cd) = d.sin_cos();
        // cos θ, sin θ of θ = θ* + δ, with cos θ* = −c, sin θ* = √(1 − c²).
        let a = -k.c * cd - k.sc * sd;
        let st = (k.sc * cd - k.c * sd).max(0.0);
        let cpsi = 1.0 - 2.0 * u.y;
        let spsi = 2.0 * (u.y * (1.0 - u.y)).sqrt();
        DVec3::new(a, st * cpsi, st * spsi)
    } else {
        cosine_hemisphere_c(ux, cx, u.y)
    };
    finish(wi, pdf(p, wo, wi), |wi| eval(p, wi, wo))
}

/// (1 − p_s) cos θi/π + p_s p_log(δ) wi.z/(2 Z (1 − (wi·t)²)), with
/// δ = atan2(−(sa c + a sc), sa sc − a c) (a = wi·t, sa = √(1 − a²)) and
/// p_log(δ) = e/(s (1 + e)²), e = exp(−|δ|/s).
pub fn pdf(p: &Params, wo: DVec3, wi: DVec3) -> f64 {
    let ps = spec_probability(p.kd, p.ks);
    let mut pdf = (1.0 - ps) * cosine_pdf(wi);
    if ps > 0.0 {
        let k = cone(p, wo);
        // Clamp: |wi·t| may exceed 1 for non-unit inputs.
        let a = wi.x.clamp(-1.0, 1.0);
        // sin²θ = 1 − (wi·t)² as wi.y² + wi.z² (equal for unit wi): 1 − a² cancels
        // near wi = ±t, where the 1/sin²θ factor is largest.
        let sa2 = wi.y * wi.y + wi.z * wi.z;
        let sa = sa2.sqrt();
        let d = (-(sa * k.c + a * k.sc)).atan2(sa * k.sc - a * k.c);
        let e = (-d.abs() / k.s).exp();
        let plog = e / (k.s * (1.0 + e) * (1.0 + e));
        // Guard: wi ∥ ±t (sin θ = 0, only at the horizon): the 1/sin²θ would overflow.
        pdf += ps * plog * wi.z.max(0.0) / (2.0 * k.z * sa2.max(DEN_MIN));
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
