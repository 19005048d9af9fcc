#ifndef BURNISH_INCLUDE_SPLIT_LIGHTS_GLSL
#define BURNISH_INCLUDE_SPLIT_LIGHTS_GLSL
// Per-pixel product sampling of the split's lights (Rust twin and documentation:
// src/env/split.rs LightCells, docs/split.md). The light map's bilinear lookup is a sum
// of bilinear patches between texel centres, grouped into at most SPLIT_MAX_CELLS
// blocks; per pixel, block B is drawn with p_B = P_B ((1 - eps) f_B / Q + eps), f_B the
// lobe's f cos at the block's centre and Q = sum P_B f_B (a defensive mixture,
// Hesterberg 1995), then a patch in proportion to its mass, then a point in it in
// proportion to its bilinear luminance. Listed after the light table (binding 9), f32:
// count, block, W H / S, per block (column, row, P_B, offset of its block^2 patch
// masses). Needs env_sampling.glsl, the shading includes and light_tex / env_smp.

const uint SPLIT_MAX_CELLS = 32u;
// Largest block side (MAX_BLOCK in src/env/split.rs).
const uint SPLIT_MAX_BLOCK = 4u;
const float SPLIT_DEFENSIVE = 0.1;

uint split_cells_base() {
    return env_header.height + 1u + env_header.height * (env_header.width + 1u);
}

// The lobe's weight at direction d: the mean over channels of f cos, 0 below the horizon.
float split_lobe_weight(ShadingPoint s, GpuMaterial m, vec3 d) {
    vec3 wi = to_local(s.frame, d);
    if (wi.z <= 0.0) {
        return 0.0;
    }
    vec3 f = brdf_eval(m, wi, s.wo);
    return (f.x + f.y + f.z) * (wi.z / 3.0);
}

// The centre direction of block (bx, by): the centre of its patches' rectangle.
vec3 split_block_centre(uint bx, uint by, uint block) {
    float w = float(env_header.width);
    float h = float(env_header.height);
    float nu = float(min(block, env_header.width - bx * block));
    float nv = float(min(block, env_header.height - 1u - by * block));
    vec2 uv = vec2((float(bx * block) + 0.5 + 0.5 * nu) / w, (float(by * block) + 0.5 + 0.5 * nv) / h);
    return env_uv_to_direction(uv);
}

// Luminance of light-map texel (x mod W, y).
float split_texel_luminance(uint x, uint y) {
    vec3 t = texelFetch(sampler2D(light_tex, env_smp), ivec2(int(x % env_header.width), int(y)), 0).rgb;
    return dot(t, vec3(0.2126, 0.7152, 0.0722));
}

// The inverse CDF at t of the density p0 (1 - s) + p1 s on [0, 1] (normalized):
// s = t (p0 + p1) / (p0 + sqrt(p0^2 (1 - t) + p1^2 t)).
float split_sample_linear(float t, float p0, float p1) {
    if (p0 + p1 <= 0.0) {
        return t;
    }
    return clamp(t * (p0 + p1) / (p0 + sqrt(max(p0 * p0 * (1.0 - t) + p1 * p1 * t, 0.0))), 0.0, 1.0);
}

// Per steradian, the density p(u, v) = factor L(u, v) W H / S at polar angle v of
// the bilinear luminance `lum` (factor = p_B / P_B; W H / S is `inv_total`).
float split_density(float factor, float lum, float inv_total, float v) {
    return factor * lum * inv_total / (2.0 * ENV_PI * ENV_PI * sin(ENV_PI * v));
}

#endif // BURNISH_INCLUDE_SPLIT_LIGHTS_GLSL
