#ifndef BURNISH_INCLUDE_ENV_LIGHTING_GLSL
#define BURNISH_INCLUDE_ENV_LIGHTING_GLSL

// What every environment-lighting pass shares: the shading bindings (0-6), the
// environment map as a mip-chained texture with a sampler (7, 8), the push
// constants, and the estimators. Each pass file (shaders/pass/env_<strategy>.comp)
// is a thin main() choosing its estimator, so the strategies differ only where
// they really differ. All estimators return the full reflected radiance (diffuse
// and specular): the BRDF samplers sample the whole mixture.

// The factored BRDF's table (shaders/include/brdf.glsl), after the env slots 7-9.
#define FACTOR_BINDING 10
#include "shading.glsl"
#include "env.glsl"
#include "sequence.glsl"

layout(set = 0, binding = 7) uniform texture2D env_tex;
layout(set = 0, binding = 8) uniform sampler env_smp;

layout(push_constant) uniform Push { GpuEnvParams p; } pc;

const float ENV_INV_PI = 0.318309886183791;

// Radiance arriving from world direction `dir`, read at mip level `lod`.
vec3 env_radiance(vec3 dir, float lod) {
    return textureLod(sampler2D(env_tex, env_smp), env_direction_to_uv(dir), lod).rgb;
}

// Solid angle of one level-0 texel around `dir`: (2 pi / W)(pi / H) sin(theta), the
// equirect distortion. Clamped away from 0 at the poles, where the true value of the
// pole row is still positive (about pi^2 / (W H^2)).
float env_texel_solid_angle_at(vec3 dir) {
    float sin_theta = sqrt(max(0.0, 1.0 - dir.y * dir.y));
    float w = float(pc.p.env_width);
    float h = float(pc.p.env_height);
    return (ENV_TWO_PI / w) * (ENV_PI / h) * max(sin_theta, 0.5 / h);
}

// FIS variant (specialization constant, id from src/shader/mod.rs FIS_CONSTANT_ID):
// bit 0 = anisotropic footprint (fis_radiance), bit 1 = one sample set shared by every
// pixel instead of a per-pixel rotation. 0 is isotropic FIS with rotated sets.
layout(constant_id = FIS_VARIANT_CONSTANT_ID) const uint FIS_VARIANT = 0u;
const uint FIS_ANISOTROPIC = 1u;
const uint FIS_SHARED = 2u;
// Most probes of one anisotropic footprint: k = min(ceil(rho), FIS_MAX_PROBES).
const uint FIS_MAX_PROBES = 4u;

// Filtered importance sampling (Colbert & Krivanek, GPU Gems 3 ch. 20, eq. 13):
// read the map at the level whose texels cover the sample's share of the lobe,
// lod = max(0, 1/2 log2(Omega_s / Omega_p) + bias) with Omega_s = 1 / (N pdf).
// Unclamped; the caller clamps to the chain.
float fis_lod_unclamped(vec3 dir, float pdf, uint n) {
    float omega_s = 1.0 / (float(n) * pdf);
    float omega_p = env_texel_solid_angle_at(dir);
    return 0.5 * log2(omega_s / omega_p) + pc.p.lod_bias;
}

float fis_clamp_lod(float lod) {
    return clamp(lod, 0.0, float(pc.p.env_levels - 1u));
}

float fis_lod(vec3 dir, float pdf, uint n) {
    return fis_clamp_lod(fis_lod_unclamped(dir, pdf, n));
}

// The lobe's width along the tangent over its width along the bitangent: the ratio of
// the half-vector slope deviations, alpha_x / alpha_y for GGX and Ward (Walter et al.
// 2007 eq. 33 generalized; Ward 1992), sqrt((n_v + 1) / (n_u + 1)) for
// Ashikhmin-Shirley (2000, whose lobe is cos^(n_u cos^2 phi + n_v sin^2 phi)); 1 for
// the isotropic models.
float fis_lobe_aspect(GpuMaterial m) {
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    if (kind == BRDF_GGX_ANISO || kind == BRDF_WARD || kind == BRDF_WARD_GMD) {
        return max(m.alpha_x, 1e-4) / max(m.alpha_y, 1e-4);
    }
    if (kind == BRDF_ASHIKHMIN_SHIRLEY) {
        return sqrt((max(m.nv, 0.0) + 1.0) / (max(m.nu, 0.0) + 1.0));
    }
    return 1.0;
}

// The radiance one FIS sample reads (docs/environment.md, "Anisotropic footprints").
// Isotropic: one lookup at fis_lod. Anisotropic: the sample's share of the lobe,
// Omega_s = 1 / (N pdf), becomes an ellipse of the lobe's aspect rho >= 1 with the
// same area, its major side a = sqrt(Omega_s rho) along the lobe's wide axis and its
// minor side b = sqrt(Omega_s / rho); the wide axis (tangent or bitangent, from
// `aspect`) is moved to wi by the reflection's differential d wi = 2((wo.dh) h +
// (wo.h) dh) (wi = 2 (wo.h) h - wo) and projected perpendicular to wi. It is read by
// k = min(ceil(rho), FIS_MAX_PROBES) probes spaced a/k along the axis, each at the
// level of a square of side max(b, a/k): lod = lod_iso + 1/2 log2(max(1/rho, rho/k^2)).
// rho = 1 gives k = 1, one probe at wi and lod_iso: the isotropic footprint.
vec3 fis_radiance(Frame f, vec3 wo, vec3 wi, float pdf, uint n, float aspect) {
    vec3 dir = to_world(f, wi);
    float lod_iso = fis_lod_unclamped(dir, pdf, n);
    if ((FIS_VARIANT & FIS_ANISOTROPIC) == 0u) {
        return env_radiance(dir, fis_clamp_lod(lod_iso));
    }
    float rho = max(aspect, 1.0 / aspect);
    vec3 h = normalize(wi + wo);
    vec3 axis = aspect >= 1.0 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 dh = axis - dot(axis, h) * h;
    vec3 dwi = 2.0 * (dot(wo, dh) * h + dot(wo, h) * dh);
    dwi -= dot(dwi, wi) * wi;
    float len2 = dot(dwi, dwi);
    if (!(len2 > 1e-12)) {
        // Degenerate axis (the lobe's axis along wi): no direction to stretch along.
        return env_radiance(dir, fis_clamp_lod(lod_iso));
    }
    vec3 e = to_world(f, dwi * inversesqrt(len2));
    uint k = min(uint(ceil(rho - 1e-3)), FIS_MAX_PROBES);
    float fk = float(k);
    float lod = fis_clamp_lod(lod_iso + 0.5 * log2(max(1.0 / rho, rho / (fk * fk))));
    float major = sqrt(rho / (float(n) * pdf));
    vec3 sum = vec3(0.0);
    // A constant trip count (unrolled): see env_search on lavapipe's loop limit.
    for (uint j = 0u; j < FIS_MAX_PROBES; j++) {
        if (j < k) {
            float t = major * ((float(j) + 0.5) / fk - 0.5);
            sum += env_radiance(normalize(dir + t * e), lod);
        }
    }
    return sum / fk;
}

// Per-pixel seed of the Cranley-Patterson rotation, decorrelating neighbouring
// pixels (mirrored by pixel_seed in src/pass/environment.rs).
uint pixel_seed(ivec2 px) {
    return pcg_hash(uint(px.x) ^ pcg_hash(uint(px.y) ^ pcg_hash(pc.p.seed)));
}

// Monte Carlo with BRDF importance sampling over sample indices [first, first + n)
// of a Hammersley set of `total` points; `filtered` selects FIS (its footprint and
// sample set by FIS_VARIANT). Returns the sum of the estimates (divide by the sample
// count).
vec3 sum_brdf_samples(ShadingPoint s, GpuMaterial m, ivec2 px, uint first, uint n, uint total, bool filtered) {
    // A shared set: every pixel draws the same rotated Hammersley points, so the
    // half vectors (NDF sampling) are the same in every tangent frame.
    bool shared_set = filtered && (FIS_VARIANT & FIS_SHARED) != 0u;
    uint seed = shared_set ? pcg_hash(pc.p.seed) : pixel_seed(px);
    float aspect = filtered ? fis_lobe_aspect(m) : 1.0;
    vec3 sum = vec3(0.0);
    for (uint i = first; i < first + n; i++) {
        vec2 u = sequence_point(SEQ_HAMMERSLEY, total, true, i, seed);
        BrdfSample b = brdf_sample(m, s.wo, u);
        if (!b.ok) {
            continue;
        }
        if (filtered) {
            sum += b.weight * fis_radiance(s.frame, s.wo, b.wi, b.pdf, total, aspect);
        } else {
            sum += b.weight * env_radiance(to_world(s.frame, b.wi), 0.0);
        }
    }
    return sum;
}

// Grid sampling: `n` fixed directions at the centres of equal-solid-angle cells of
// the hemisphere (rows uniform in cos(theta), columns in phi), each weighted by
// f cos(theta) dOmega. rows * cols <= n directions are used: rows = max(1,
// floor(sqrt(n / 2))), cols = n / rows.
vec3 grid_estimate(ShadingPoint s, GpuMaterial m, uint n) {
    uint rows = max(1u, uint(floor(sqrt(float(n) * 0.5))));
    uint cols = max(1u, n / rows);
    float d_omega = ENV_TWO_PI / float(rows * cols);
    vec3 sum = vec3(0.0);
    for (uint r = 0u; r < rows; r++) {
        float cos_t = (float(r) + 0.5) / float(rows);
        float sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
        for (uint c = 0u; c < cols; c++) {
            float phi = ENV_TWO_PI * (float(c) + 0.5) / float(cols);
            vec3 wi = vec3(sin_t * cos(phi), sin_t * sin(phi), cos_t);
            sum += brdf_eval(m, wi, s.wo) * cos_t * env_radiance(to_world(s.frame, wi), 0.0);
        }
    }
    return sum * d_omega;
}

#endif // BURNISH_INCLUDE_ENV_LIGHTING_GLSL
