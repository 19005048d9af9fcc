#ifndef BURNISH_INCLUDE_ENV_SAMPLING_GLSL
#define BURNISH_INCLUDE_ENV_SAMPLING_GLSL
// Environment importance sampling (Rust twin and documentation: src/env/sampling.rs).
//
// The including shader must `#define ENV_SAMPLING_BINDING <n>` first: the table buffer
// (EnvSampling::upload) is declared here at set 0, that binding, as a storage buffer.
// Layout: GpuEnvTableHeader, then marginal[0..=H], then row r's conditional CDF at
// float offset (H + 1) + r * (W + 1).

#include "layout.glsl"
#include "env.glsl"

layout(set = 0, binding = ENV_SAMPLING_BINDING, std430) readonly buffer EnvSamplingTable {
    GpuEnvTableHeader env_header;
    float env_table[];
};

// The largest f32 below 1 (1 - 2^-24); sample coordinates are clamped to it.
const float ENV_ONE_MINUS_EPSILON = 0.99999994;

struct EnvSample {
    vec3 direction; // unit, towards the environment
    float pdf;      // per steradian
};

// The i with cdf[i] <= u < cdf[i + 1] for the n + 1 entries env_table[base ..= base + n]
// (cdf[0] = 0, cdf[n] = 1): zero-width intervals are never returned.
//
// A fixed 24 steps (enough for 2^24 entries) rather than `while (hi - lo > 1)`: a loop
// with a constant trip count is unrolled, while a data-dependent one inside a sample
// loop counts against llvmpipe's limit of 65,535 loop iterations per invocation
// (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS), past which lavapipe silently ends the
// *outer* loop early. Measured: a 4,096-sample MIS loop stopped after 3,641 samples.
uint env_search(uint base, uint n, float u) {
    uint lo = 0u;
    uint hi = n;
    for (int k = 0; k < 24; k++) {
        if (hi - lo > 1u) {
            uint mid = (lo + hi) / 2u;
            if (env_table[base + mid] <= u) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    return lo;
}

// Draws a direction from u in [0, 1)^2 with density proportional to luminance.
EnvSample env_sample(vec2 u) {
    uint w = env_header.width;
    uint h = env_header.height;
    u = clamp(u, vec2(0.0), vec2(ENV_ONE_MINUS_EPSILON));
    uint row = env_search(0u, h, u.y);
    float m0 = env_table[row];
    float m1 = env_table[row + 1u];
    float dv = (u.y - m0) / (m1 - m0);
    uint base = h + 1u + row * (w + 1u);
    uint col = env_search(base, w, u.x);
    float c0 = env_table[base + col];
    float c1 = env_table[base + col + 1u];
    float du = (u.x - c0) / (c1 - c0);

    float phi = ENV_TWO_PI * (float(col) + du) / float(w);
    float t0 = ENV_PI * float(row) / float(h);
    float t1 = ENV_PI * float(row + 1u) / float(h);
    float cos_t;
    float sin_t;
    // cos(theta) is interpolated via 1 - cos (upper half) or 1 + cos (lower half) written
    // with half-angle sines/cosines: direct cosines near +-1 would lose the polar rows'
    // precision in f32.
    if (2u * row < h) {
        float a = sin(0.5 * t0);
        float b = sin(0.5 * t1);
        float s = 2.0 * a * a + dv * (2.0 * b * b - 2.0 * a * a);
        cos_t = 1.0 - s;
        sin_t = sqrt(max(s * (2.0 - s), 0.0));
    } else {
        float a = cos(0.5 * t0);
        float b = cos(0.5 * t1);
        float t = 2.0 * a * a + dv * (2.0 * b * b - 2.0 * a * a);
        cos_t = t - 1.0;
        sin_t = sqrt(max(t * (2.0 - t), 0.0));
    }
    EnvSample smp;
    smp.direction = vec3(sin_t * sin(phi), cos_t, -sin_t * cos(phi));
    smp.pdf = (m1 - m0) * (c1 - c0) / env_texel_solid_angle(row, w, h);
    return smp;
}

// Density (per steradian) with which env_sample produces direction d.
float env_pdf(vec3 d) {
    uint w = env_header.width;
    uint h = env_header.height;
    vec2 uv = env_direction_to_uv(d);
    uint x = min(uint(uv.x * float(w)), w - 1u);
    uint y = min(uint(uv.y * float(h)), h - 1u);
    uint base = h + 1u + y * (w + 1u);
    float p = (env_table[y + 1u] - env_table[y]) * (env_table[base + x + 1u] - env_table[base + x]);
    return p / env_texel_solid_angle(y, w, h);
}

#endif // BURNISH_INCLUDE_ENV_SAMPLING_GLSL
