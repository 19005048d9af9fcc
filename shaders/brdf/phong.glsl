#ifndef BURNISH_BRDF_PHONG_GLSL
#define BURNISH_BRDF_PHONG_GLSL

// Normalized Phong (Phong 1975, "Illumination for computer generated pictures";
// energy-normalized, reciprocal form of Lewis 1994, "Making shaders more physically
// plausible"):
//
//   f(wi, wo) = kd/pi + ks (n+2)/(2 pi) max(0, r.wo)^n,  r = 2(n.wi)n - wi = (-wi.x, -wi.y, wi.z).
//
// f64 twin: src/brdf/phong.rs.
//
// Precision: dot(r, wo) has ~1e-7 absolute error, which x^n turns into n * 1e-7 relative
// (1e-3 at n = 1e4). For unit vectors 1 - r.wo = |r - wo|^2 / 2, and r - wo is formed
// component-wise from the inputs (one rounding each), so the deficit keeps a few-ulp
// relative accuracy; pow1m then evaluates (1 - y)^n without losing it.

#include "../include/layout.glsl"
#include "../include/math.glsl"

vec3 phong_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    vec3 d = vec3(-wi.x - wo.x, -wi.y - wo.y, wi.z - wo.z);
    float lobe = pow1m(0.5 * dot(d, d), m.n);
    return m.diffuse.rgb * INV_PI + m.specular.rgb * ((m.n + 2.0) * (0.5 * INV_PI) * lobe);
}

#endif // BURNISH_BRDF_PHONG_GLSL
