//! Shared f64 pieces of the BRDF samplers, mirrored by `shaders/include/warp.glsl`:
//! cosine-weighted hemisphere sampling, the cosⁿ-lobe warp, an orthonormal basis around
//! an axis, mirror reflection about a half vector, lobe selection and the common tail
//! of every sampler ([`finish`]).

use std::f64::consts::{FRAC_1_PI, TAU};

use glam::{DVec2, DVec3};

use super::Sample;
use crate::sampling::{U_MAX, U_MIN};

/// Cosine-weighted hemisphere (Malley's method in polar form): r = √u₁, φ = 2π u₂,
/// wi = (r cos φ, r sin φ, √(1 − u₁)); pdf cos θ/π. `1 − u₁` is exact for the
/// f32 grid of [`crate::sampling::sequence`], so z is accurate at grazing too.
pub fn cosine_hemisphere(u: DVec2) -> DVec3 {
    cosine_hemisphere_c(u.x, 1.0 - u.x, u.y)
}

/// [`cosine_hemisphere`] given u₁, its complement c₁ = 1 − u₁ (computed accurately by
/// the caller, see [`pick`]) and u₂: z = √c₁.
pub fn cosine_hemisphere_c(u1: f64, c1: f64, u2: f64) -> DVec3 {
    let r = u1.sqrt();
    let (s, c) = (TAU * u2).sin_cos();
    DVec3::new(r * c, r * s, c1.max(0.0).sqrt())
}

/// ln u given u and its complement c = 1 − u, accurate for u near 1 (ln(1 − c)).
pub fn ln_c(u: f64, c: f64) -> f64 {
    if u > 0.5 {
        (-c).ln_1p()
    } else {
        u.ln()
    }
}

/// The cosine-weighted hemisphere pdf, cos θ/π (0 below the horizon).
pub fn cosine_pdf(wi: DVec3) -> f64 {
    wi.z.max(0.0) * FRAC_1_PI
}

/// Samples the polar angle of the normalized lobe (e+1)/(2π) cosᵉ α about an axis:
/// cos α = u^(1/(e+1)). Returns (cos α, sin α) computed from the deficit
/// y = 1 − cos α = −expm1(ln u/(e+1)) so that sin α = √(y(2 − y)) stays accurate for
/// e up to 10⁶ (where 1 − cos² α would cancel completely in f32).
pub fn power_cos(u: f64, e: f64) -> (f64, f64) {
    power_cos_c(u, 1.0 - u, e)
}

/// [`power_cos`] given u and its complement c = 1 − u (see [`pick`]).
pub fn power_cos_c(u: f64, c: f64, e: f64) -> (f64, f64) {
    let y = -(ln_c(u, c) / (e + 1.0)).exp_m1();
    let y = y.clamp(0.0, 1.0);
    (1.0 - y, (y * (2.0 - y)).sqrt())
}

/// An orthonormal basis (t, b) completing the unit vector a (Duff et al. 2017,
/// "Building an orthonormal basis, revisited", Listing 3, as in [`super::frame`]).
pub fn basis(a: DVec3) -> (DVec3, DVec3) {
    let s = if a.z >= 0.0 { 1.0 } else { -1.0 };
    let k = -1.0 / (s + a.z);
    let b = a.x * a.y * k;
    (
        DVec3::new(1.0 + s * a.x * a.x * k, s * b, -s * a.x),
        DVec3::new(b, s + a.y * a.y * k, -a.y),
    )
}

/// The direction at (cos α, sin α, φ) about the unit axis a.
pub fn around(a: DVec3, cos_a: f64, sin_a: f64, phi: f64) -> DVec3 {
    let (t, b) = basis(a);
    let (s, c) = phi.sin_cos();
    (t * c + b * s) * sin_a + a * cos_a
}

/// wi = 2 (h·wo) h − wo, or `None` when the microfacet h faces away from wo (h·wo ≤ 0:
/// the reflected direction would not be a reflection off h).
pub fn reflect(wo: DVec3, h: DVec3) -> Option<DVec3> {
    let hw = h.dot(wo);
    (hw > 0.0).then(|| 2.0 * hw * h - wo)
}

/// The probability of choosing the specular lobe from the mean diffuse and specular
/// weights: ws/(wd + ws), and 0 (cosine sampling) when both are 0 — the BRDF is then
/// 0 and any valid direction will do.
pub fn spec_probability(wd: DVec3, ws: DVec3) -> f64 {
    let (d, s) = (wd.element_sum().max(0.0), ws.element_sum().max(0.0));
    if d + s > 0.0 {
        s / (d + s)
    } else {
        0.0
    }
}

/// Picks a lobe with u: `(true, u', c')` for the specular lobe when u < p,
/// `(false, u', c')` otherwise, with u' the remapped number and c' = 1 − u' its
/// complement, formed directly ((p − u)/p, (1 − u)/(1 − p)) because u' may lie within
/// rounding of 1, where 1 − u' would keep no digits (and the samplers' inverse CDFs
/// amplify them: cos θ = √c' at grazing, the logistic's tail, the GGX disk's rim).
/// Both are kept in [U_MIN, U_MAX] (the divisions may round onto 0 or 1).
pub fn pick(u: f64, p: f64) -> (bool, f64, f64) {
    let k = |x: f64| x.clamp(U_MIN, U_MAX);
    if u < p {
        (true, k(u / p), k((p - u) / p))
    } else {
        (false, k((u - p) / (1.0 - p)), k((1.0 - u) / (1.0 - p)))
    }
}

/// The common tail of every sampler: rejects a direction at or below the horizon, a
/// pdf that is not positive and finite, or a non-finite weight (the failure cases of
/// the sampling conventions); otherwise weight = f cos θi / pdf.
pub fn finish(wi: DVec3, pdf: f64, f: impl FnOnce(DVec3) -> DVec3) -> Option<Sample> {
    // Below the horizon (mass lost by the lobe) or NaN: failed.
    if wi.z.is_nan() || wi.z <= 0.0 {
        return None;
    }
    // pdf = 0 (e.g. an underflowed lobe) or non-finite: failed, never a weight.
    if !(pdf > 0.0 && pdf.is_finite()) {
        return None;
    }
    let weight = f(wi) * (wi.z / pdf);
    // Guard: an overflowing quotient is reported as a failure, not as inf.
    if !weight.is_finite() {
        return None;
    }
    Some(Sample { wi, pdf, weight })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_orthonormal() {
        for a in [
            DVec3::Z,
            DVec3::NEG_Z,
            DVec3::new(0.6, 0.0, 0.8),
            DVec3::new(0.0, -0.6, -0.8),
        ] {
            let (t, b) = basis(a);
            for (x, y) in [(t, b), (t, a), (b, a)] {
                assert!(x.dot(y).abs() < 1e-15);
            }
            assert!((t.length() - 1.0).abs() < 1e-15 && (b.length() - 1.0).abs() < 1e-15);
            assert!((t.cross(b) - a).length() < 1e-15);
        }
    }

    #[test]
    fn power_cos_accurate() {
        for e in [0.0, 1.0, 1e3, 1e6] {
            for u in [U_MIN, 0.3, U_MAX] {
                let (c, s) = power_cos(u, e);
                assert!((c - u.powf(1.0 / (e + 1.0))).abs() < 1e-12);
                assert!((c * c + s * s - 1.0).abs() < 1e-12);
            }
        }
    }
}
