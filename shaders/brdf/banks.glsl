#ifndef BURNISH_BRDF_BANKS_GLSL
#define BURNISH_BRDF_BANKS_GLSL

// Banks's anisotropic model (Banks 1994, "Illumination in diverse codimensions"), in the
// form of Heidrich & Seidel 1998, "Efficient rendering of anisotropic surfaces using
// computer graphics hardware":
//
//   f(wi, wo) = (kd sqrt(1-(wi.t)^2) + ks max(0, sqrt(1-(wi.t)^2) sqrt(1-(wo.t)^2) - (wi.t)(wo.t))^n) / pi.
//
// Not reciprocal: the diffuse term depends on wi alone.
// f64 twin: src/brdf/banks.rs.
//
// Precision: with a = wi.t, c = wo.t, sa = sqrt(1 - a^2), sc = sqrt(1 - c^2), the lobe
// base is x = sa sc - a c, and 1 - x = ((sa - sc)^2 + (a + c)^2)/2 exactly. sa - sc is
// itself a cancellation, so it is rewritten as (c - a)(c + a)/(sa + sc): every factor is
// one rounding of the inputs, and the deficit stays accurate to a few ulp at any
// exponent. 1 - a^2 is formed as (1 - a)(1 + a) (no cancellation near |a| = 1).

#include "../include/layout.glsl"
#include "../include/math.glsl"

vec3 banks_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    // Clamp: |wi.t| may exceed 1 for non-unit inputs; 1 - a^2 < 0 would give NaN.
    float a = clamp(wi.x, -1.0, 1.0);
    float c = clamp(wo.x, -1.0, 1.0);
    float sa = sqrt((1.0 - a) * (1.0 + a));
    float sc = sqrt((1.0 - c) * (1.0 + c));
    float s = sa + sc;
    // s = 0 only when sa = sc = 0 (both along +-t), and then sa - sc = 0.
    // (For f32 inputs s is otherwise >= 3e-4, so the quotient is bounded.)
    float d = s > 0.0 ? (c - a) * (c + a) / s : 0.0;
    float apc = a + c;
    float lobe = pow1m(0.5 * (d * d + apc * apc), m.n);
    return (m.diffuse.rgb * sa + m.specular.rgb * lobe) * INV_PI;
}

#endif // BURNISH_BRDF_BANKS_GLSL
