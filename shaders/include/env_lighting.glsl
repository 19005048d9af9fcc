#ifndef BURNISH_INCLUDE_ENV_LIGHTING_GLSL
#define BURNISH_INCLUDE_ENV_LIGHTING_GLSL

// What every environment-lighting pass shares: the shading bindings (0-6), the
// environment map as a mip-chained texture with a sampler (7, 8), the push
// constants, and the estimators. Each pass file (shaders/pass/env_<strategy>.comp)
// is a thin main() choosing its estimator, so the strategies differ only where
// they really differ. All estimators return the full reflected radiance (diffuse
// and specular): the BRDF samplers sample the whole mixture.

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

// Filtered importance sampling (Colbert & Krivanek, GPU Gems 3 ch. 20, eq. 13):
// read the map at the level whose texels cover the sample's share of the lobe,
// lod = max(0, 1/2 log2(Omega_s / Omega_p) + bias) with Omega_s = 1 / (N pdf).
float fis_lod(vec3 dir, float pdf, uint n) {
    float omega_s = 1.0 / (float(n) * pdf);
    float omega_p = env_texel_solid_angle_at(dir);
    float lod = 0.5 * log2(omega_s / omega_p) + pc.p.lod_bias;
    return clamp(lod, 0.0, float(pc.p.env_levels - 1u));
}

// Per-pixel seed of the Cranley-Patterson rotation, decorrelating neighbouring
// pixels (mirrored by pixel_seed in src/pass/environment.rs).
uint pixel_seed(ivec2 px) {
    return pcg_hash(uint(px.x) ^ pcg_hash(uint(px.y) ^ pcg_hash(pc.p.seed)));
}

// Monte Carlo with BRDF importance sampling over sample indices [first, first + n)
// of a Hammersley set of `total` points; `filtered` selects FIS. Returns the sum of
// the estimates (divide by the sample count).
vec3 sum_brdf_samples(ShadingPoint s, GpuMaterial m, ivec2 px, uint first, uint n, uint total, bool filtered) {
    uint seed = pixel_seed(px);
    vec3 sum = vec3(0.0);
    for (uint i = first; i < first + n; i++) {
        vec2 u = sequence_point(SEQ_HAMMERSLEY, total, true, i, seed);
        BrdfSample b = brdf_sample(m, s.wo, u);
        if (!b.ok) {
            continue;
        }
        vec3 dir = to_world(s.frame, b.wi);
        float lod = filtered ? fis_lod(dir, b.pdf, total) : 0.0;
        sum += b.weight * env_radiance(dir, lod);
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
