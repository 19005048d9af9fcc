#ifndef BURNISH_INCLUDE_ENV_SAMPLING_GLSL
#define BURNISH_INCLUDE_ENV_SAMPLING_GLSL
// Environment importance sampling (Rust twin and documentation: src/env/sampling.rs).
//
// The including shader must `#define ENV_SAMPLING_BINDING <n>` first: the table buffer
// (EnvSampling::upload) is declared here at set 0, that binding, as a storage buffer.
// Layout: GpuEnvTableHeader, then marginal[0..=H], then row r's conditional CDF at
// float offset (H + 1) + r * (W + 1); then (EnvSampling::alias_floats, only in the
// buffers GpuEnvironment holds) the alias tables: H marginal entries, then W entries
// per row, 4 floats each (ENV_ALIAS_* below). The guide tables (EnvSampling::
// guide_floats) at float offset env_header.guide_base: the marginal's m_H + 1 u32
// entries, then m_W + 1 per row (m = env_guide_cells(n), the power of two >= n).
//
// ENV_SAMPLER (specialization constant ENV_SAMPLER_CONSTANT_ID) picks how a texel is
// drawn: ENV_SAMPLER_BISECT (the default) searches the whole CDFs (2 x 24 guarded
// dependent steps), ENV_SAMPLER_GUIDED only the bracket the guide tables give (Chen &
// Asau 1974; `mis_guided`): the same texel for every u, bit for bit
// (src/env/sampling.rs, "Guide tables"); on llvmpipe, which runs the masked steps
// anyway, the guided search is not faster (docs/roofline.md); ENV_SAMPLER_ALIAS reads one marginal and one conditional alias entry
// (Walker 1977; Vose 1991), O(1). The alias tables are built from the CDFs' f32
// differences and draw their distribution to within 2^-12 (relative); the pdf either
// returns is the exact density of what it draws. The alias one maps u to texels
// differently and loses the stratification of Hammersley points (docs/roofline.md).
// Its default is ENV_SAMPLER_DEFAULT, which a shader may #define before including.

#include "layout.glsl"
#include "env.glsl"

layout(set = 0, binding = ENV_SAMPLING_BINDING, std430) readonly buffer EnvSamplingTable {
    GpuEnvTableHeader env_header;
    float env_table[];
};

// The largest f32 below 1 (1 - 2^-24); sample coordinates are clamped to it.
const float ENV_ONE_MINUS_EPSILON = 0.99999994;

const uint ENV_SAMPLER_BISECT = 0u;
const uint ENV_SAMPLER_ALIAS = 1u;
const uint ENV_SAMPLER_GUIDED = 2u;
#ifndef ENV_SAMPLER_DEFAULT
#define ENV_SAMPLER_DEFAULT 0u
#endif
layout(constant_id = ENV_SAMPLER_CONSTANT_ID) const uint ENV_SAMPLER = ENV_SAMPLER_DEFAULT;

// An alias entry (src/env/sampling.rs, EnvSampling::alias_floats): the threshold q, the
// alias index (bits), the value of the entry's own index and of its alias. Values:
// P(row) / Omega(row) for the marginal (so no solid angle is computed per sample),
// P(column | row) for the conditional; pdf = marginal value x conditional value.
const uint ENV_ALIAS_FLOATS = 4u;

struct EnvSample {
    vec3 direction; // unit, towards the environment
    float pdf;      // per steradian
    vec2 uv;        // env_direction_to_uv(direction), known from the texel (alias path)
};

// Float offset of the alias tables in env_table.
uint env_alias_base() {
    uint w = env_header.width;
    uint h = env_header.height;
    return h + 1u + h * (w + 1u);
}

struct EnvAliasPick {
    uint index;  // the drawn index
    float rest;  // the remainder of u, rescaled to [0, 1): the position inside it
    float value; // the entry's value for that index
};

// PCG hash (O'Neill 2014, the RXS-M-XS output of one LCG step); Rust twin
// `alias_hash` in src/env/sampling.rs.
uint env_alias_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Draws an index of the n-entry alias table at float offset `base` from u in [0, 1):
// cell i = floor(u n), then i itself if the variate f is below q_i, else its alias.
// f is not the fraction of u n: for the Hammersley points the passes use, u n is an
// integer plus a per-pixel constant (i / N times a power of two), so every sample of
// a pixel would share one fraction. f is a hash of u's bits instead: uniform, and
// independent of the cell.
EnvAliasPick env_alias_pick(uint base, uint n, float u) {
    float x = u * float(n);
    uint i = min(uint(x), n - 1u);
    float f = float(env_alias_hash(floatBitsToUint(u)) >> 8u) * (1.0 / 16777216.0);
    uint e = base + ENV_ALIAS_FLOATS * i;
    float q = env_table[e];
    bool own = f < q;
    EnvAliasPick p;
    p.index = own ? i : floatBitsToUint(env_table[e + 1u]);
    p.rest = min(own ? f / q : (f - q) / (1.0 - q), ENV_ONE_MINUS_EPSILON);
    p.value = env_table[e + (own ? 2u : 3u)];
    return p;
}

// The i with cdf[i] <= u < cdf[i + 1] for the n + 1 entries env_table[base ..= base + n]
// (cdf[0] = 0, cdf[n] = 1): zero-width intervals are never returned.
//
// A fixed 24 steps (enough for 2^24 entries) rather than `while (hi - lo > 1)`: a loop
// with a constant trip count is unrolled, while a data-dependent one inside a sample
// loop counts against llvmpipe's limit of 65,535 loop iterations per invocation
// (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS), past which lavapipe silently ends the
// *outer* loop early. Measured: a 4,096-sample MIS loop stopped after 3,641 samples.
//
// env_bisect is that search within [lo, hi), given cdf[lo] <= u < cdf[hi]. Still 24
// guarded steps from a guide table's bracket (which can be wide: a peaky map puts
// many entries in one cell); the steps past the bracket's width are masked off, and
// so are their loads.
uint env_bisect(uint base, uint lo, uint hi, float u) {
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

uint env_search(uint base, uint n, float u) {
    return env_bisect(base, 0u, n, u);
}

// Cells of the guide table of an n-entry CDF: the power of two >= n (guide_cells in
// src/env/sampling.rs), so u * m and its floor are exact.
uint env_guide_cells(uint n) {
    return n <= 1u ? 1u : 2u << uint(findMSB(n - 1u));
}

// env_search's answer for the CDF at `base`, bisecting only the bracket
// [g[k], g[k + 1] + 1) of u's cell k = floor(u m) in the guide table g at `guide`.
uint env_search_guided(uint base, uint guide, uint m, float u) {
    // min: only for u outside [0, 1).
    uint k = min(uint(u * float(m)), m - 1u);
    uint lo = floatBitsToUint(env_table[guide + k]);
    uint hi = floatBitsToUint(env_table[guide + k + 1u]) + 1u;
    return env_bisect(base, lo, hi, u);
}

// Draws a direction from u in [0, 1)^2 with density proportional to luminance.
EnvSample env_sample(vec2 u) {
    uint w = env_header.width;
    uint h = env_header.height;
    u = clamp(u, vec2(0.0), vec2(ENV_ONE_MINUS_EPSILON));
    uint row;
    uint col;
    float dv;
    float du;
    float pdf;
    if (ENV_SAMPLER == ENV_SAMPLER_ALIAS) {
        uint base = env_alias_base();
        EnvAliasPick r = env_alias_pick(base, h, u.y);
        EnvAliasPick c = env_alias_pick(base + ENV_ALIAS_FLOATS * (h + r.index * w), w, u.x);
        row = r.index;
        col = c.index;
        dv = r.rest;
        du = c.rest;
        pdf = r.value * c.value;
    } else {
        uint mh = env_guide_cells(h);
        uint mw = env_guide_cells(w);
        uint guide = env_header.guide_base;
        // if/else, not ?: (naga may emit both calls of a select).
        if (ENV_SAMPLER == ENV_SAMPLER_GUIDED) {
            row = env_search_guided(0u, guide, mh, u.y);
        } else {
            row = env_search(0u, h, u.y);
        }
        float m0 = env_table[row];
        float m1 = env_table[row + 1u];
        dv = (u.y - m0) / (m1 - m0);
        uint base = h + 1u + row * (w + 1u);
        uint row_guide = guide + mh + 1u + row * (mw + 1u);
        if (ENV_SAMPLER == ENV_SAMPLER_GUIDED) {
            col = env_search_guided(base, row_guide, mw, u.x);
        } else {
            col = env_search(base, w, u.x);
        }
        float c0 = env_table[base + col];
        float c1 = env_table[base + col + 1u];
        du = (u.x - c0) / (c1 - c0);
        pdf = (m1 - m0) * (c1 - c0) / env_texel_solid_angle(row, w, h);
    }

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
    smp.pdf = pdf;
    // v as env_direction_to_uv computes it (atan of sin, cos); u is the column's.
    smp.uv = vec2((float(col) + du) / float(w), atan(sin_t, cos_t) / ENV_PI);
    return smp;
}

// Density (per steradian) with which env_sample produces the direction whose
// env_direction_to_uv is uv.
float env_pdf_uv(vec2 uv) {
    uint w = env_header.width;
    uint h = env_header.height;
    uint x = min(uint(uv.x * float(w)), w - 1u);
    uint y = min(uint(uv.y * float(h)), h - 1u);
    if (ENV_SAMPLER == ENV_SAMPLER_ALIAS) {
        // The entries' own values: the same floats env_sample returns for this texel.
        uint base = env_alias_base();
        return env_table[base + ENV_ALIAS_FLOATS * y + 2u]
            * env_table[base + ENV_ALIAS_FLOATS * (h + y * w + x) + 2u];
    }
    uint base = h + 1u + y * (w + 1u);
    float p = (env_table[y + 1u] - env_table[y]) * (env_table[base + x + 1u] - env_table[base + x]);
    return p / env_texel_solid_angle(y, w, h);
}

// Density (per steradian) with which env_sample produces direction d.
float env_pdf(vec3 d) {
    return env_pdf_uv(env_direction_to_uv(d));
}

#endif // BURNISH_INCLUDE_ENV_SAMPLING_GLSL
