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
// last bits (tests/embed.rs bounds the effect on a mis frame). After its CDF each
// stage writes the alias table of what it built (alias_table: the twin of `sweep` in
// src/env/sampling.rs, in f32), the row's in stage 0, the marginal's in stage 1,
// then its guide table (guide_table: the twin of `guide_table` there, exact in f32).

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

// Float offset of the alias tables (after the CDFs; EnvSampling::alias_floats).
uint alias_base() {
    return pc.p.height + 1u + pc.p.height * (pc.p.width + 1u);
}

// Float offset of the guide tables (after the alias tables; EnvSampling::guide_floats),
// and the cells m of an n-entry CDF's table (the power of two >= n).
uint guide_base() {
    return alias_base() + 4u * (pc.p.height + pc.p.height * pc.p.width);
}

uint guide_cells(uint n) {
    return n <= 1u ? 1u : 2u << uint(findMSB(n - 1u));
}

// Writes the guide table of the n-entry CDF at `cdf_base` at `out_base`: entry j the
// largest i <= n - 1 with cdf[i] <= j / m, as u32 bits. cdf[i] * m and float(j) are
// exact (m a power of two, j <= 2^24), so the comparison is the CPU's f64 one.
void guide_table(uint cdf_base, uint n, uint out_base) {
    uint m = guide_cells(n);
    float mf = float(m);
    uint i = 0u;
    for (uint j = 0u; j <= m; j++) {
        float x = float(j);
        while (i + 1u < n && table.cdf[cdf_base + i + 1u] * mf <= x) {
            i++;
        }
        table.cdf[out_base + j] = uintBitsToFloat(i);
    }
}

// n p_k of the CDF at `cdf_base` (n + 1 entries): the weight of index k, mean 1.
float alias_weight(uint cdf_base, uint k, float n) {
    return (table.cdf[cdf_base + k + 1u] - table.cdf[cdf_base + k]) * n;
}

// Weights within this of 1 count as full (ALIAS_TOLERANCE in src/env/sampling.rs): a
// last-bit difference from the CPU's CDFs does not change the table.
const float ALIAS_TOLERANCE = 1.0 / 4096.0;

bool alias_light(uint cdf_base, uint k, float n) {
    return alias_weight(cdf_base, k, n) < 1.0 - ALIAS_TOLERANCE;
}

// Compensated (Kahan) add of v to entry e's float 2, its float 3 the compensation.
void alias_add(uint e, float v) {
    float y = v - table.cdf[e + 3u];
    float t = table.cdf[e + 2u] + y;
    table.cdf[e + 3u] = (t - table.cdf[e + 2u]) - y;
    table.cdf[e + 2u] = t;
}

// Writes the alias table (4 floats an entry, at `out_base`) of the n-entry CDF at
// `cdf_base` by the sweep (Huebschle-Schneider & Sanders 2019; the twin of `sweep` in
// src/env/sampling.rs): light entries in index order are filled from the current heavy
// one while its remaining weight exceeds 1 + ALIAS_TOLERANCE, then it is filled from
// the next heavy one. Then each entry's value: the probability the table draws its
// index with, summed from the thresholds (over Omega(row) for the marginal).
void alias_table(uint cdf_base, uint n, uint out_base, bool marginal) {
    float nf = float(n);
    for (uint k = 0u; k < n; k++) {
        uint e = out_base + 4u * k;
        table.cdf[e] = 1.0;
        table.cdf[e + 1u] = uintBitsToFloat(k);
        table.cdf[e + 2u] = 0.0;
        table.cdf[e + 3u] = 0.0;
    }
    uint i = 0u;
    while (i < n && !alias_light(cdf_base, i, nf)) {
        i++;
    }
    uint j = 0u;
    while (j < n && alias_light(cdf_base, j, nf)) {
        j++;
    }
    float wj = j < n ? alias_weight(cdf_base, j, nf) : 0.0;
    while (j < n) {
        if (wj > 1.0 + ALIAS_TOLERANCE && i < n) {
            float si = alias_weight(cdf_base, i, nf);
            uint e = out_base + 4u * i;
            table.cdf[e] = si;
            table.cdf[e + 1u] = uintBitsToFloat(j);
            wj -= 1.0 - si;
            i++;
            while (i < n && !alias_light(cdf_base, i, nf)) {
                i++;
            }
        } else {
            uint j2 = j + 1u;
            while (j2 < n && alias_light(cdf_base, j2, nf)) {
                j2++;
            }
            if (j2 >= n) {
                break;
            }
            uint e = out_base + 4u * j;
            table.cdf[e] = min(wj, 1.0);
            table.cdf[e + 1u] = uintBitsToFloat(j2);
            wj = alias_weight(cdf_base, j2, nf) - (1.0 - wj);
            j = j2;
        }
    }
    for (uint k = 0u; k < n; k++) {
        uint e = out_base + 4u * k;
        float q = table.cdf[e];
        alias_add(e, q);
        alias_add(out_base + 4u * floatBitsToUint(table.cdf[e + 1u]), 1.0 - q);
    }
    for (uint k = 0u; k < n; k++) {
        uint e = out_base + 4u * k;
        float v = table.cdf[e + 2u] / nf;
        table.cdf[e + 2u] = marginal ? v / env_texel_solid_angle(k, pc.p.width, pc.p.height) : v;
    }
    for (uint k = 0u; k < n; k++) {
        uint e = out_base + 4u * k;
        table.cdf[e + 3u] = table.cdf[out_base + 4u * floatBitsToUint(table.cdf[e + 1u]) + 2u];
    }
}

// Writes the normalized CDF of row `y` (W + 1 entries) from the prefix sums of its
// weights, and its alias table; a zero row gets the uniform CDF (never chosen, kept
// well formed).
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
    alias_table(base, w, alias_base() + 4u * (pc.p.height + y * w), false);
    guide_table(base, w, guide_base() + guide_cells(pc.p.height) + 1u + y * (guide_cells(w) + 1u));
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
    alias_table(0u, h, alias_base(), true);
    guide_table(0u, h, guide_base());
    table.header.width = pc.p.width;
    table.header.height = h;
    table.header.uniform_fallback = fallback ? 1u : 0u;
    table.header.guide_base = guide_base();
}
