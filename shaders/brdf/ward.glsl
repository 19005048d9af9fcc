#ifndef BURNISH_BRDF_WARD_GLSL
#define BURNISH_BRDF_WARD_GLSL

// Ward's anisotropic Gaussian model (Ward 1992, "Measuring and modeling anisotropic
// reflection"):
//
//   f(wi, wo) = kd/pi + ks exp(-((h.t/ax)^2 + (h.b/ay)^2)/(h.n)^2) / (4 pi ax ay sqrt(cos ti cos to)),
//
// with h = wi + wo unnormalized (the exponent is homogeneous of degree 0 in h).
// Roughnesses are clamped to [ALPHA_MIN, ALPHA_MAX].
// f64 twin: src/brdf/ward.rs.
//
// Precision: see ward_exp (unnormalized h, sums of positive terms). At alpha = 1e-4 the
// peak ks/(4 pi ax ay sqrt(cos cos)) is ~5e10 at 89.99 degrees: well inside f32.

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 ward_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    float ax = clamp_alpha(m.alpha_x);
    float ay = clamp_alpha(m.alpha_y);
    float e = ward_exp(wi + wo, ax, ay);
    // Guard: both cosines tiny (sqrt(cos cos) -> 0): the quotient would overflow.
    float den = max(4.0 * PI * ax * ay * sqrt(wi.z * wo.z), DEN_MIN);
    return m.diffuse.rgb * INV_PI + m.specular.rgb * (e / den);
}

// Sampling (src/brdf/ward.rs): Walter 2005, "Notes on the Ward BRDF": half-vector slopes
// (ax sqrt(s) cos 2 pi u2, ay sqrt(s) sin 2 pi u2), s = -ln u1; p_h = exp(-q)/(pi ax ay
// cos^3 theta_h), pdf(wi) = p_h/(4 h.wo) = exp(-q) |ht|^2/(2 pi ax ay ht.z^3); mixed with
// cosine sampling, p_s = sum ks/(sum kd + sum ks). Shared by ward_gmd.
float ward_half_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ax = clamp_alpha(m.alpha_x);
    float ay = clamp_alpha(m.alpha_y);
    vec3 ht = wi + wo;
    float e = ward_exp(ht, ax, ay);
    // Guard: both cosines tiny, ht.z^3 underflows: the quotient would overflow.
    float den = max(2.0 * PI * ax * ay * ht.z * ht.z * ht.z, DEN_MIN);
    return dot(ht, ht) * e / den;
}

// u = (u1, 1 - u1, u2). The sampled direction in xyz, w = 1 on success, 0 when h
// faces away from wo.
vec4 ward_half_sample(GpuMaterial m, vec3 wo, vec3 u) {
    float ax = clamp_alpha(m.alpha_x);
    float ay = clamp_alpha(m.alpha_y);
    float r = sqrt(-log_c(u.x, u.y));
    float phi = TWO_PI * u.z;
    vec3 h = normalize(vec3(ax * r * cos(phi), ay * r * sin(phi), 1.0));
    float hw = dot(h, wo);
    return vec4(2.0 * hw * h - wo, hw > 0.0 ? 1.0 : 0.0);
}

float ward_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ps = spec_probability(m.diffuse.rgb, m.specular.rgb);
    float pdf = (1.0 - ps) * cosine_pdf(wi);
    if (ps > 0.0) {
        pdf += ps * ward_half_pdf(m, wo, wi);
    }
    return pdf;
}

vec4 ward_mixture_direction(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 k = pick(u.x, spec_probability(m.diffuse.rgb, m.specular.rgb));
    if (k.x > 0.5) {
        return ward_half_sample(m, wo, vec3(k.y, k.z, u.y));
    }
    return vec4(cosine_hemisphere_c(k.y, k.z, u.y), 1.0);
}

BrdfSample ward_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec4 d = ward_mixture_direction(m, wo, u);
    if (d.w < 0.5) {
        return sample_failed();
    }
    return finish_sample(d.xyz, ward_pdf(m, wo, d.xyz), ward_eval(m, d.xyz, wo));
}

#endif // BURNISH_BRDF_WARD_GLSL
