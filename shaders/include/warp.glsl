#ifndef BURNISH_INCLUDE_WARP_GLSL
#define BURNISH_INCLUDE_WARP_GLSL
// Shared f32 pieces of the BRDF samplers (f64 twin: src/brdf/warp.rs; sampling
// conventions: src/brdf/mod.rs). A sampler returns a BrdfSample: wi (local frame),
// pdf (solid angle), weight = f cos(theta_i) / pdf, and ok = false for a failed sample
// (then pdf = 0, weight = 0, never NaN).

#include "math.glsl"

struct BrdfSample {
    vec3 wi;
    float pdf;
    vec3 weight;
    bool ok;
};

const float TWO_PI = 6.28318530717959;
// The range of the uniform numbers (src/sampling/sequence.rs: U_MIN, U_MAX).
const float U_MIN = 5.9604644775390625e-8;
const float U_MAX = 0.99999994039535522;

BrdfSample sample_failed() {
    return BrdfSample(vec3(0.0, 0.0, 1.0), 0.0, vec3(0.0), false);
}

// True when no component is inf or NaN (exponent bits, which fast-math cannot fold).
bool sample_finite3(vec3 v) {
    uvec3 e = floatBitsToUint(v) & uvec3(0x7f800000u);
    return all(notEqual(e, uvec3(0x7f800000u)));
}

// exp(x) - 1 accurate near 0 (exp(x) - 1.0 loses everything to rounding there):
// Taylor series to x^8 for |x| < 0.25 (truncation < 1e-9 relative).
float expm1_acc(float x) {
    if (abs(x) < 0.25) {
        return x * (1.0 + x * (0.5 + x * (0.166666667 + x * (0.0416666667 + x * (0.00833333333
            + x * (0.00138888889 + x * (0.000198412698 + x * 0.0000248015873)))))));
    }
    return exp(x) - 1.0;
}

// ln(u) given u in (0, 1) and its complement c = 1 - u, accurate near 1.
float log_c(float u, float c) {
    return u > 0.5 ? log1p_acc(-c) : log(u);
}

// Cosine-weighted hemisphere from u1, its complement c1 = 1 - u1 (see pick) and u2:
// r = sqrt(u1), phi = 2 pi u2, z = sqrt(c1).
vec3 cosine_hemisphere_c(float u1, float c1, float u2) {
    float r = sqrt(u1);
    float phi = TWO_PI * u2;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(c1, 0.0)));
}

vec3 cosine_hemisphere(vec2 u) {
    return cosine_hemisphere_c(u.x, 1.0 - u.x, u.y);
}

float cosine_pdf(vec3 wi) {
    return max(wi.z, 0.0) * INV_PI;
}

// (cos a, sin a) of cos a = u^(1/(e+1)), from the deficit y = -expm1(ln u/(e+1));
// c = 1 - u.
vec2 power_cos_c(float u, float c, float e) {
    float y = clamp(-expm1_acc(log_c(u, c) / (e + 1.0)), 0.0, 1.0);
    return vec2(1.0 - y, sqrt(y * (2.0 - y)));
}

vec2 power_cos(float u, float e) {
    return power_cos_c(u, 1.0 - u, e);
}

// Duff et al. 2017, Listing 3: (t, b) completing the unit vector a; returns t, b via
// the direction at (cos, sin, phi) about a.
vec3 around(vec3 a, float cos_a, float sin_a, float phi) {
    float s = a.z >= 0.0 ? 1.0 : -1.0;
    float k = -1.0 / (s + a.z);
    float bb = a.x * a.y * k;
    vec3 t = vec3(1.0 + s * a.x * a.x * k, s * bb, -s * a.x);
    vec3 b = vec3(bb, s + a.y * a.y * k, -a.y);
    return (t * cos(phi) + b * sin(phi)) * sin_a + a * cos_a;
}

// Specular-lobe probability ws/(wd + ws) from the channel sums; 0 when both are 0.
float spec_probability(vec3 wd, vec3 ws) {
    float d = max(wd.x + wd.y + wd.z, 0.0);
    float s = max(ws.x + ws.y + ws.z, 0.0);
    return d + s > 0.0 ? s / (d + s) : 0.0;
}

// Lobe choice: x = 1 for the specular lobe (u < p), 0 otherwise; y = remapped u',
// z = its complement 1 - u' formed directly (u' may be within rounding of 1); both in
// [U_MIN, U_MAX].
vec3 pick(float u, float p) {
    if (u < p) {
        return vec3(1.0, clamp(u / p, U_MIN, U_MAX), clamp((p - u) / p, U_MIN, U_MAX));
    }
    return vec3(0.0, clamp((u - p) / (1.0 - p), U_MIN, U_MAX), clamp((1.0 - u) / (1.0 - p), U_MIN, U_MAX));
}

// The common tail: fail below the horizon (or NaN), for a pdf that is not positive and
// finite, or a non-finite weight; else weight = f cos / pdf.
BrdfSample finish_sample(vec3 wi, float pdf, vec3 f) {
    if (!(wi.z > 0.0) || !(pdf > 0.0) || !sample_finite3(vec3(pdf))) {
        return sample_failed();
    }
    vec3 w = f * (wi.z / pdf);
    if (!sample_finite3(w) || !sample_finite3(wi)) {
        return sample_failed();
    }
    return BrdfSample(wi, pdf, w, true);
}

#endif // BURNISH_INCLUDE_WARP_GLSL
