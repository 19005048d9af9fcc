#version 450
#extension GL_GOOGLE_include_directive : require
// The importance-sampling table of an environment map, built on the GPU from its level
// 0: the GPU twin of EnvSampling::build_bilinear (src/env/sampling.rs, whose module docs
// give the distribution and the table layout). Stage 0, one invocation per row: texel
// weights (luminance of the bilinear footprint, kernel (1/8, 3/4, 1/8) in x and y, u
// wrapping, v clamped, times the row's solid angle), the row's normalized CDF, and its
// sum parked in the marginal slot of the row. Stage 1, one invocation: the marginal CDF
// from those sums and the header; an all-black map gets the uniform-in-solid-angle
// fallback (every row's CDF rewritten uniform, the marginal by solid angle). Sums are
// compensated (Kahan) f32 where the CPU sums in f64, so entries may differ in their
// last bits (tests/embed.rs bounds the effect on a mis frame).

#include "../include/layout.glsl"
#include "../include/env.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba32f) uniform readonly image2D level0;
layout(set = 0, binding = 1, std430) buffer Table {
    GpuEnvTableHeader header;
    float cdf[];
} table;

layout(push_constant) uniform Push { GpuEnvBuild p; } pc;

float lum(int x, int y) {
    int w = int(pc.p.width);
    int h = int(pc.p.height);
    int xi = ((x % w) + w) % w;
    int yi = clamp(y, 0, h - 1);
    vec3 t = imageLoad(level0, ivec2(xi, yi)).rgb;
    return 0.2126 * t.r + 0.7152 * t.g + 0.0722 * t.b;
}

float weight(int x, int y, float omega) {
    const float k[3] = float[3](0.125, 0.75, 0.125);
    float m = 0.0;
    for (int dy = -1; dy <= 1; dy++) {
        float row = 0.0;
        for (int dx = -1; dx <= 1; dx++) {
            row += k[dx + 1] * lum(x + dx, y + dy);
        }
        m += k[dy + 1] * row;
    }
    return m * omega;
}

// Writes the normalized CDF of row `y` (W + 1 entries) from the prefix sums of its
// weights; a zero row gets the uniform CDF (never chosen, kept well formed).
void row_cdf(uint y, bool uniform_weights) {
    uint w = pc.p.width;
    uint base = pc.p.height + 1u + y * (w + 1u);
    float omega = env_texel_solid_angle(y, w, pc.p.height);
    float sum = 0.0;
    float c = 0.0;
    for (uint x = 0u; x < w; x++) {
        float v = (uniform_weights ? omega : weight(int(x), int(y), omega)) - c;
        float t = sum + v;
        c = (t - sum) - v;
        sum = t;
    }
    table.cdf[base] = 0.0;
    float acc = 0.0;
    c = 0.0;
    for (uint x = 0u; x + 1u < w; x++) {
        float v = (uniform_weights ? omega : weight(int(x), int(y), omega)) - c;
        float t = acc + v;
        c = (t - acc) - v;
        acc = t;
        table.cdf[base + x + 1u] = sum > 0.0 ? min(acc / sum, 1.0) : float(x + 1u) / float(w);
    }
    table.cdf[base + w] = 1.0;
    table.cdf[y + 1u] = sum;
}

void main() {
    uint h = pc.p.height;
    if (pc.p.stage == 0u) {
        uint y = gl_GlobalInvocationID.x;
        if (y < h) {
            row_cdf(y, false);
        }
        return;
    }
    if (gl_GlobalInvocationID.x != 0u) {
        return;
    }
    float total = 0.0;
    float c = 0.0;
    for (uint y = 0u; y < h; y++) {
        float v = table.cdf[y + 1u] - c;
        float t = total + v;
        c = (t - total) - v;
        total = t;
    }
    bool fallback = !(total > 0.0 && !isinf(total));
    if (fallback) {
        total = 0.0;
        c = 0.0;
        for (uint y = 0u; y < h; y++) {
            row_cdf(y, true);
            float v = table.cdf[y + 1u] - c;
            float t = total + v;
            c = (t - total) - v;
            total = t;
        }
    }
    table.cdf[0] = 0.0;
    float acc = 0.0;
    c = 0.0;
    for (uint y = 0u; y + 1u < h; y++) {
        float v = table.cdf[y + 1u] - c;
        float t = acc + v;
        c = (t - acc) - v;
        acc = t;
        table.cdf[y + 1u] = min(acc / total, 1.0);
    }
    table.cdf[h] = 1.0;
    table.header.width = pc.p.width;
    table.header.height = h;
    table.header.uniform_fallback = fallback ? 1u : 0u;
    table.header.pad0 = 0u;
}
