#ifndef BURNISH_BRDF_BLINN_PHONG_GLSL
#define BURNISH_BRDF_BLINN_PHONG_GLSL

// Normalized Blinn-Phong (Blinn 1977, "Models of light reflection for computer
// synthesized pictures"; the (n+8)/(8 pi) normalization of Akenine-Moller, Haines &
// Hoffman, Real-Time Rendering):
//
//   f(wi, wo) = kd/pi + ks (n+8)/(8 pi) (n.h)^n,  h = (wi + wo)/|wi + wo|.
//
// f64 twin: src/brdf/blinn_phong.rs.
//
// Precision: n.h = ht.z/|ht| is within an ulp of 1 near the peak, so (n.h)^n would carry
// n ulps of error; the deficit 1 - n.h = (ht.x^2 + ht.y^2)/(L (L + ht.z)) (half_deficit)
// is a ratio of positive sums, accurate to a few ulp relative; far from the peak
// n.h = ht.z/L itself is the accurate one (pow_xy picks).

#include "../include/layout.glsl"
#include "../include/math.glsl"

vec3 blinn_phong_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    vec3 diffuse = m.diffuse.rgb * INV_PI;
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // wi ~ -wo at the horizon: h undefined; specular 0.
    if (hh < HH_MIN) {
        return diffuse;
    }
    float l = sqrt(hh);
    float lobe = pow_xy(ht.z / l, half_deficit(ht, l), m.n);
    return diffuse + m.specular.rgb * ((m.n + 8.0) * (0.125 * INV_PI) * lobe);
}

#endif // BURNISH_BRDF_BLINN_PHONG_GLSL
