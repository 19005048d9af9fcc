#ifndef BURNISH_BRDF_FACTORIZED_GLSL
#define BURNISH_BRDF_FACTORIZED_GLSL

// A factored BRDF (McCool, Ang & Ahmad 2001, "Homomorphic factorization of BRDFs for
// high-performance rendering"):
//
//   f(wi, wo) = alpha p(wi) q(h) p(wo) = exp(ln alpha + (ln p(wi) + ln p(wo)) + ln q(h)),
//
// h = normalize(wi + wo); ln p, ln q bilinear on vertex-centred N x N grids over the
// hemi-octahedral square c = (ox + oy, ox - oy), o = (x, y)/(|x| + |y| + z). Three
// lookups (four texel reads each) per evaluation; grey. Sampling: a tabulated CDF over
// the cells of q's square, h uniform in c within the cell, wi = reflect(wo, h),
// pdf(wi) = 2 p_c / s^3 / (4 wo.h), s = |hx| + |hy| + hz.
// f64 twin and the table layout: src/brdf/factorized.rs. The includer declares
// factor_words[] (shaders/include/brdf.glsl, FACTOR_BINDING): every table of the frame,
// packed; a material's table starts at word m.factor and all offsets below are from it.

#include "../include/layout.glsl"
#include "../include/warp.glsl"

uint factor_size(uint t) {
    return uint(factor_words[t]);
}

// hemi-octahedral square coordinates of w (z >= 0), in [-1, 1]^2.
vec2 factor_square(vec3 w) {
    float s = abs(w.x) + abs(w.y) + abs(w.z);
    if (!(s > 0.0)) {
        return vec2(0.0);
    }
    vec2 o = w.xy / s;
    return clamp(vec2(o.x + o.y, o.x - o.y), vec2(-1.0), vec2(1.0));
}

// Bilinear interpolation of the N x N grid at word offset base, at direction w.
float factor_lookup(uint base, uint n, vec3 w) {
    float m = float(n - 1u);
    vec2 g = (factor_square(w) + 1.0) * (0.5 * m);
    uint i = min(uint(max(floor(g.x), 0.0)), n - 2u);
    uint j = min(uint(max(floor(g.y), 0.0)), n - 2u);
    float fx = clamp(g.x - float(i), 0.0, 1.0);
    float fy = clamp(g.y - float(j), 0.0, 1.0);
    uint b = base + j * n + i;
    float a = mix(factor_words[b], factor_words[b + 1u], fx);
    float c = mix(factor_words[b + n], factor_words[b + n + 1u], fx);
    return mix(a, c, fy);
}

float factorized_value(uint t, vec3 wi, vec3 wo) {
    uint n = factor_size(t);
    uint p = t + FACTOR_HEADER_WORDS;
    uint q = p + n * n;
    vec3 h = normalize(wi + wo);
    // (ln p(wi) + ln p(wo)) first: commutative, so f is exactly reciprocal.
    float pp = factor_lookup(p, n, wi) + factor_lookup(p, n, wo);
    return exp(factor_words[t + 1u] + pp + factor_lookup(q, n, h));
}

vec3 factorized_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    return vec3(factorized_value(m.factor, wi, wo));
}

// Word offsets of the row CDF, the conditional CDFs and the cell densities.
uvec3 factor_tables(uint t, uint n) {
    uint rows = t + FACTOR_HEADER_WORDS + 2u * n * n;
    uint m = n - 1u;
    return uvec3(rows, rows + m, rows + m + m * m);
}

float factorized_half_pdf(uint t, vec3 h) {
    uint n = factor_size(t);
    uint m = n - 1u;
    vec2 g = (factor_square(h) + 1.0) * (0.5 * float(m));
    uint i = min(uint(max(floor(g.x), 0.0)), m - 1u);
    uint j = min(uint(max(floor(g.y), 0.0)), m - 1u);
    float s = abs(h.x) + abs(h.y) + h.z;
    return 2.0 * factor_words[factor_tables(t, n).z + j * m + i] / (s * s * s);
}

float factorized_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    vec3 h = normalize(wi + wo);
    float hw = dot(h, wo);
    if (!(hw > 0.0)) {
        return 0.0;
    }
    return factorized_half_pdf(m.factor, h) / (4.0 * hw);
}

// The prefiltered strategy's lobe: (alpha_x, alpha_y) of the equivalent GGX, and the
// directional albedo A(wo) = alpha p(wo) r(wo), r bilinear on its
// FACTOR_ALBEDO_SIZE^2 grid after the cell densities (src/brdf/factorized.rs, "The
// prefiltered strategy's lobe").
vec2 factorized_lobe(uint t) {
    return vec2(factor_words[t + 2u], factor_words[t + 3u]);
}

float factorized_albedo(uint t, vec3 wo) {
    uint n = factor_size(t);
    uint m = n - 1u;
    float r = factor_lookup(factor_tables(t, n).z + m * m, FACTOR_ALBEDO_SIZE, wo);
    return exp(factor_words[t + 1u] + factor_lookup(t + FACTOR_HEADER_WORDS, n, wo)) * r;
}

// First k in [0, len) with u < cdf[base + k] (len - 1 when none): binary search.
uint factor_pick(uint base, uint len, float u) {
    uint lo = 0u;
    uint hi = len - 1u;
    while (lo < hi) {
        uint mid = (lo + hi) / 2u;
        if (factor_words[base + mid] <= u) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// u's position within entry k of the CDF at base, in [0, 1].
float factor_remap(uint base, uint k, float u) {
    float lo = k > 0u ? factor_words[base + k - 1u] : 0.0;
    float hi = factor_words[base + k];
    return hi > lo ? clamp((u - lo) / (hi - lo), 0.0, 1.0) : 0.5;
}

BrdfSample factorized_sample(GpuMaterial m, vec3 wo, vec2 u) {
    uint n = factor_size(m.factor);
    uint cells = n - 1u;
    uvec3 t = factor_tables(m.factor, n);
    uint j = factor_pick(t.x, cells, u.x);
    uint row = t.y + j * cells;
    uint i = factor_pick(row, cells, u.y);
    float step = 2.0 / float(cells);
    vec2 c = vec2(-1.0) + (vec2(float(i), float(j))
        + vec2(factor_remap(row, i, u.y), factor_remap(t.x, j, u.x))) * step;
    // from_square: o = ((cx + cy)/2, (cx - cy)/2), z = 1 - |ox| - |oy|.
    vec2 o = 0.5 * vec2(c.x + c.y, c.x - c.y);
    vec3 h = normalize(vec3(o, max(1.0 - abs(o.x) - abs(o.y), 0.0)));
    float hw = dot(h, wo);
    if (!(hw > 0.0)) {
        return sample_failed();
    }
    vec3 wi = 2.0 * hw * h - wo;
    if (!(wi.z > 0.0)) {
        return sample_failed();
    }
    return finish_sample(wi, factorized_pdf(m, wo, wi), factorized_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_FACTORIZED_GLSL
