//! Normalized Blinn-Phong (Blinn 1977, "Models of light reflection for computer
//! synthesized pictures"; the (n+8)/(8π) normalization of Akenine-Möller, Haines &
//! Hoffman, *Real-Time Rendering*):
//!
//! f(wi, wo) = kd/π + ks (n+8)/(8π) (n·h)^n,  h = (wi + wo)/|wi + wo|.

use std::f64::consts::FRAC_1_PI;

use glam::DVec3;

use super::math::{lobe, HH_MIN};
use super::Params;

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
