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
#include "warp.glsl"
#include "../brdf/lambert.glsl"
#include "../brdf/phong.glsl"
#include "../brdf/blinn_phong.glsl"
#include "../brdf/banks.glsl"
#include "../brdf/ward.glsl"
#include "../brdf/ward_gmd.glsl"
#include "../brdf/ashikhmin_shirley.glsl"
#include "../brdf/ggx_aniso.glsl"

// The factored BRDFs' tables (src/brdf/factorized.rs), packed: a pass that shades
// it defines FACTOR_BINDING (its slot) before including this file; without it the kind
// is not compiled in and shades as 0 (its samples fail).
#ifdef FACTOR_BINDING
layout(set = 0, binding = FACTOR_BINDING, std430) readonly buffer FactorTable { float factor_words[]; };
#include "../brdf/factorized.glsl"
#endif

// Specialization constant (naga override) selecting the BRDF at pipeline creation:
// BRDF_ALL (the default) dispatches on m.kind, the uber shader; a BRDF_* index
// builds a pass for that one model, and the switch folds away.
const uint BRDF_ALL = 0xFFFFFFFFu;
layout(constant_id = BRDF_ONLY_CONSTANT_ID) const uint BRDF_ONLY = BRDF_ALL;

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
#ifdef FACTOR_BINDING
    case BRDF_FACTORIZED:
        return factorized_eval(m, wi, wo);
#endif
    default:
        return vec3(0.0);
    }
}

// Importance sampling (conventions: src/brdf/mod.rs): a failed sample, or wo at or
// below the horizon, has ok = false, pdf = 0, weight = 0.
BrdfSample brdf_sample(GpuMaterial m, vec3 wo, vec2 u) {
    // Horizon rule, written so that a NaN cosine also fails.
    if (!(wo.z > 0.0)) {
        return sample_failed();
    }
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    switch (kind) {
    case BRDF_LAMBERT:
        return lambert_sample(m, wo, u);
    case BRDF_PHONG:
        return phong_sample(m, wo, u);
    case BRDF_BLINN_PHONG:
        return blinn_phong_sample(m, wo, u);
    case BRDF_BANKS:
        return banks_sample(m, wo, u);
    case BRDF_WARD:
        return ward_sample(m, wo, u);
    case BRDF_WARD_GMD:
        return ward_gmd_sample(m, wo, u);
    case BRDF_ASHIKHMIN_SHIRLEY:
        return ashikhmin_shirley_sample(m, wo, u);
    case BRDF_GGX_ANISO:
        return ggx_aniso_sample(m, wo, u);
#ifdef FACTOR_BINDING
    case BRDF_FACTORIZED:
        return factorized_sample(m, wo, u);
#endif
    default:
        return sample_failed();
    }
}

// The solid-angle density of brdf_sample at wi; 0 when wi or wo is at or below the horizon.
float brdf_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    if (!(wi.z > 0.0 && wo.z > 0.0)) {
        return 0.0;
    }
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    switch (kind) {
    case BRDF_LAMBERT:
        return lambert_pdf(m, wo, wi);
    case BRDF_PHONG:
        return phong_pdf(m, wo, wi);
    case BRDF_BLINN_PHONG:
        return blinn_phong_pdf(m, wo, wi);
    case BRDF_BANKS:
        return banks_pdf(m, wo, wi);
    case BRDF_WARD:
        return ward_pdf(m, wo, wi);
    case BRDF_WARD_GMD:
        return ward_gmd_pdf(m, wo, wi);
    case BRDF_ASHIKHMIN_SHIRLEY:
        return ashikhmin_shirley_pdf(m, wo, wi);
    case BRDF_GGX_ANISO:
        return ggx_aniso_pdf(m, wo, wi);
#ifdef FACTOR_BINDING
    case BRDF_FACTORIZED:
        return factorized_pdf(m, wo, wi);
#endif
    default:
        return 0.0;
    }
}

#endif // BURNISH_INCLUDE_BRDF_GLSL
