#ifndef BURNISH_BRDF_LAMBERT_GLSL
#define BURNISH_BRDF_LAMBERT_GLSL

// Lambertian diffuse reflection (Lambert 1760, Photometria):
//
//   f(wi, wo) = kd / pi.
//
// f64 twin: src/brdf/lambert.rs.

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 lambert_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    return m.diffuse.rgb * INV_PI;
}

// Sampling (src/brdf/lambert.rs): cosine-weighted hemisphere, pdf = cos(theta_i)/pi.
float lambert_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    return cosine_pdf(wi);
}

BrdfSample lambert_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 wi = cosine_hemisphere(u);
    return finish_sample(wi, lambert_pdf(m, wo, wi), lambert_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_LAMBERT_GLSL
