#ifndef BURNISH_BRDF_LAMBERT_GLSL
#define BURNISH_BRDF_LAMBERT_GLSL

// Lambertian diffuse reflection (Lambert 1760, Photometria):
//
//   f(wi, wo) = kd / pi.
//
// f64 twin: src/brdf/lambert.rs.

#include "../include/layout.glsl"
#include "../include/math.glsl"

vec3 lambert_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    return m.diffuse.rgb * INV_PI;
}

#endif // BURNISH_BRDF_LAMBERT_GLSL
