#ifndef BURNISH_BRDF_WARD_GLSL
#define BURNISH_BRDF_WARD_GLSL

// Ward's anisotropic Gaussian model (Ward 1992, "Measuring and modeling anisotropic
// reflection"):
//
//   f(wi, wo) = kd/pi + ks exp(-((h.t/ax)^2 + (h.b/ay)^2)/(h.n)^2) / (4 pi ax ay sqrt(cos ti cos to)),
//
// with h = wi + wo unnormalized (the exponent is homogeneous of degree 0 in h).
// Roughnesses are clamped to [ALPHA_MIN, ALPHA_MAX].
// f64 twin: src/brdf/ward.rs.
//
// Precision: see ward_exp (unnormalized h, sums of positive terms). At alpha = 1e-4 the
// peak ks/(4 pi ax ay sqrt(cos cos)) is ~5e10 at 89.99 degrees: well inside f32.

#include "../include/layout.glsl"
#include "../include/math.glsl"

vec3 ward_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    float ax = clamp_alpha(m.alpha_x);
    float ay = clamp_alpha(m.alpha_y);
    float e = ward_exp(wi + wo, ax, ay);
    // Guard: both cosines tiny (sqrt(cos cos) -> 0): the quotient would overflow.
    float den = max(4.0 * PI * ax * ay * sqrt(wi.z * wo.z), DEN_MIN);
    return m.diffuse.rgb * INV_PI + m.specular.rgb * (e / den);
}

#endif // BURNISH_BRDF_WARD_GLSL
