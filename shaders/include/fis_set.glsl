#ifndef BURNISH_INCLUDE_FIS_SET_GLSL
#define BURNISH_INCLUDE_FIS_SET_GLSL

// The shared FIS sample set, computed once per material and frame (issue 14;
// docs/fis.md, "The set computed once"). With one Hammersley set for every pixel
// (FIS_SHARED), a sampler whose distribution does not depend on wo draws the same
// half vectors (or, for its diffuse part, the same wi) in every pixel's tangent
// frame, so pass/fis_set.comp writes them once per material and every pixel only
// reflects about them. Per entry: xyz = h, w = p_s p_h(h) >= 0 (the half-vector
// density of the specular lobe times the probability of choosing it); or xyz = wi
// and w = -1 for a sample of the cosine (diffuse) part.
//
// View-independent samplers (fis_set_view_independent): Lambert (cosine), Blinn-Phong
// (cos^n of n.h, p_s from kd, ks), Ward and Ward-GMD (Walter 2005 slopes, p_s from
// kd, ks). Not: GGX (Heitz 2018 visible normals depend on wo, and p_s on the
// Fresnel at wo), Ashikhmin-Shirley (p_s from the Fresnel at wo), Phong (a lobe
// about the mirror direction of wo), Banks and the factored BRDFs (tables indexed by
// wo); those keep generating the shared points per pixel (sum_brdf_samples).

#include "env_lighting.glsl"

// Binding 11 of the FIS passes (src/pass/environment.rs FIS_BINDINGS); written only
// by pass/fis_set.comp, which defines FIS_SET_WRITER.
#ifdef FIS_SET_WRITER
layout(set = 0, binding = 11, std430) buffer FisSet { vec4 fis_set[]; };
#else
layout(set = 0, binding = 11, std430) readonly buffer FisSet { vec4 fis_set[]; };
#endif

// Entries the buffer holds (src/pass/environment.rs FIS_SET_CAPACITY): a frame whose
// materials x N exceed it generates the points per pixel, as without the set.
const uint FIS_SET_CAPACITY = 65536u;
// FIS_VARIANT bit: read the set (FisShared's variant 7); without it FIS_SHARED
// regenerates the same points in each pixel (variant 3, kept to compare).
const uint FIS_SET = 4u;

bool fis_set_fits() {
    return pc.p.samples <= FIS_SET_CAPACITY / max(pc.p.material_count, 1u);
}

// The kinds whose sampler does not depend on wo, so the set can hold their points. A
// macro, so that a test of the specialization constant (FIS_SET_VIEW_INDEPENDENT(
// BRDF_ONLY) in pass/env_fis.comp) stays a constant expression the op counter folds.
#define FIS_SET_VIEW_INDEPENDENT(kind) ((kind) == BRDF_LAMBERT || (kind) == BRDF_BLINN_PHONG || (kind) == BRDF_WARD || (kind) == BRDF_WARD_GMD)

bool fis_set_view_independent(uint kind) {
    return FIS_SET_VIEW_INDEPENDENT(kind);
}

// Whether this pixel's material reads the set.
bool fis_set_used(uint kind) {
    return (FIS_VARIANT & (FIS_SHARED | FIS_SET)) == (FIS_SHARED | FIS_SET) && fis_set_fits() && fis_set_view_independent(kind);
}

// The probability of the specular lobe, as the kind's sampler picks it (0: Lambert).
float fis_set_spec_prob(GpuMaterial m, uint kind) {
    return kind == BRDF_LAMBERT ? 0.0 : spec_probability(m.diffuse.rgb, m.specular.rgb);
}

// One entry from the sample point u: the kind's brdf_sample up to the reflection,
// the same arithmetic (shaders/brdf/<kind>.glsl), plus the half-vector density
// p_h (Blinn-Phong: (n + 1)/(2 pi) cos^n theta_h; Ward: Walter 2005,
// exp(-r^2)/(pi ax ay cos^3 theta_h) with r^2 = -ln u1 the slopes' exponent).
vec4 fis_set_entry(GpuMaterial m, uint kind, vec2 u) {
    if (kind == BRDF_LAMBERT) {
        return vec4(cosine_hemisphere(u), -1.0);
    }
    float ps = fis_set_spec_prob(m, kind);
    vec3 k = pick(u.x, ps);
    if (!(k.x > 0.5)) {
        return vec4(cosine_hemisphere_c(k.y, k.z, u.y), -1.0);
    }
    float phi = TWO_PI * u.y;
    if (kind == BRDF_BLINN_PHONG) {
        vec2 cs = power_cos_c(k.y, k.z, m.n);
        vec3 h = vec3(cs.y * cos(phi), cs.y * sin(phi), cs.x);
        return vec4(h, ps * (m.n + 1.0) * (0.5 * INV_PI) * pow_xy(cs.x, 1.0 - cs.x, m.n));
    }
    float ax = clamp_alpha(m.alpha_x);
    float ay = clamp_alpha(m.alpha_y);
    float r = sqrt(-log_c(k.y, k.z));
    vec3 hu = vec3(ax * r * cos(phi), ay * r * sin(phi), 1.0);
    float l = length(hu);
    return vec4(hu / l, ps * exp(-r * r) * l * l * l / (PI * ax * ay));
}

// sum_brdf_samples' FIS estimate (shared set), with the points read from the set: per
// sample only wi = 2 (wo.h) h - wo, the mixture pdf p_s p_h/(4 wo.h) + (1 - p_s)
// cos(theta_i)/pi (brdf_pdf for a diffuse sample, whose half vector is the pixel's),
// the BRDF and the filtered lookup. The horizon and failure rules are brdf_sample's.
vec3 sum_set_samples(ShadingPoint s, GpuMaterial m, uint kind) {
    vec3 sum = vec3(0.0);
    if (!(s.wo.z > 0.0)) {
        return sum;
    }
    uint n = pc.p.samples;
    uint base = s.material * n;
    float ps = fis_set_spec_prob(m, kind);
    float aspect = fis_lobe_aspect(m);
    for (uint i = 0u; i < n; i++) {
        vec4 e = fis_set[base + i];
        vec3 wi = e.xyz;
        float pdf;
        if (e.w >= 0.0) {
            float hw = dot(e.xyz, s.wo);
            // h facing away from wo: not a reflection off h (the samplers' failure).
            if (!(hw > 0.0)) {
                continue;
            }
            wi = 2.0 * hw * e.xyz - s.wo;
            pdf = e.w / (4.0 * hw) + (1.0 - ps) * cosine_pdf(wi);
        } else {
            pdf = brdf_pdf(m, s.wo, wi);
        }
        BrdfSample b = finish_sample(wi, pdf, brdf_eval(m, wi, s.wo));
        if (!b.ok) {
            continue;
        }
        sum += b.weight * fis_radiance(s.frame, s.wo, b.wi, b.pdf, n, aspect);
    }
    return sum;
}

#endif // BURNISH_INCLUDE_FIS_SET_GLSL
