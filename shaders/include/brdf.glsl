#ifndef BURNISH_INCLUDE_BRDF_GLSL
#define BURNISH_INCLUDE_BRDF_GLSL
// The BRDF library: brdf_eval(m, wi, wo) = f(wi, wo) in 1/sr per channel, cosine not
// included, for directions in the local shading frame (z = normal, x = tangent,
// y = bitangent). Conventions and the f64 references: src/brdf/.
//
// Every include file has an #ifndef guard: glslang's GL_GOOGLE_include_directive
// includes a file each time it is named (burnish's own preprocessor includes it once).

#include "layout.glsl"
#include "math.glsl"
#include "../brdf/lambert.glsl"
#include "../brdf/phong.glsl"
#include "../brdf/blinn_phong.glsl"
#include "../brdf/banks.glsl"
#include "../brdf/ward.glsl"
#include "../brdf/ward_gmd.glsl"
#include "../brdf/ashikhmin_shirley.glsl"
#include "../brdf/ggx_aniso.glsl"

// Specialization constant (naga override) selecting the BRDF at pipeline creation:
// BRDF_ALL (the default) dispatches on m.kind, the uber shader; a BRDF_* index
// builds a pass for that one model, and the switch folds away.
const uint BRDF_ALL = 0xFFFFFFFFu;
layout(constant_id = 0) const uint BRDF_ONLY = BRDF_ALL;

vec3 brdf_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    // Horizon rule: 0 if wi or wo is at or below the horizon. Written as !(a > 0 && b > 0)
    // so a NaN cosine also gives 0.
    if (!(wi.z > 0.0 && wo.z > 0.0)) {
        return vec3(0.0);
    }
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    switch (kind) {
    case BRDF_LAMBERT:
        return lambert_eval(m, wi, wo);
    case BRDF_PHONG:
        return phong_eval(m, wi, wo);
    case BRDF_BLINN_PHONG:
        return blinn_phong_eval(m, wi, wo);
    case BRDF_BANKS:
        return banks_eval(m, wi, wo);
    case BRDF_WARD:
        return ward_eval(m, wi, wo);
    case BRDF_WARD_GMD:
        return ward_gmd_eval(m, wi, wo);
    case BRDF_ASHIKHMIN_SHIRLEY:
        return ashikhmin_shirley_eval(m, wi, wo);
    case BRDF_GGX_ANISO:
        return ggx_aniso_eval(m, wi, wo);
    default:
        return vec3(0.0);
    }
}

#endif // BURNISH_INCLUDE_BRDF_GLSL
