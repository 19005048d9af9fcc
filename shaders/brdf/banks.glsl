#ifndef BURNISH_BRDF_BANKS_GLSL
#define BURNISH_BRDF_BANKS_GLSL

// Banks's anisotropic model (Banks 1994, "Illumination in diverse codimensions"), in the
// form of Heidrich & Seidel 1998, "Efficient rendering of anisotropic surfaces using
// computer graphics hardware":
//
//   f(wi, wo) = (kd sqrt(1-(wi.t)^2) + ks max(0, sqrt(1-(wi.t)^2) sqrt(1-(wo.t)^2) - (wi.t)(wo.t))^n) / pi.
//
// Not reciprocal: the diffuse term depends on wi alone.
// f64 twin: src/brdf/banks.rs.
//
// Precision: with a = wi.t, c = wo.t, sa = sqrt(1 - a^2), sc = sqrt(1 - c^2), the lobe
// base is x = sa sc - a c, and 1 - x = ((sa - sc)^2 + (a + c)^2)/2 exactly. sa - sc is
// itself a cancellation, so it is rewritten as (c - a)(c + a)/(sa + sc): every factor is
// one rounding of the inputs, and the deficit stays accurate to a few ulp at any
// exponent. 1 - a^2 is formed as (1 - a)(1 + a) (no cancellation near |a| = 1).

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 banks_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    // Clamp: |wi.t| may exceed 1 for non-unit inputs; 1 - a^2 < 0 would give NaN.
    float a = clamp(wi.x, -1.0, 1.0);
    float c = clamp(wo.x, -1.0, 1.0);
    float sa = sqrt((1.0 - a) * (1.0 + a));
    float sc = sqrt((1.0 - c) * (1.0 + c));
    float s = sa + sc;
    // s = 0 only when sa = sc = 0 (both along +-t), and then sa - sc = 0.
    // (For f32 inputs s is otherwise >= 3e-4, so the quotient is bounded.)
    float d = s > 0.0 ? (c - a) * (c + a) / s : 0.0;
    float apc = a + c;
    float lobe = pow1m(0.5 * (d * d + apc * apc), m.n);
    return (m.diffuse.rgb * sa + m.specular.rgb * lobe) * INV_PI;
}

// Sampling (src/brdf/banks.rs, where the choice is documented and shown unbiased):
// cosine sampling mixed with a lobe sampler about the tangent,
// wi = (cos theta, sin theta cos psi, sin theta sin psi), theta = theta* + delta with
// delta from a logistic of scale s truncated to theta in [0, pi] (theta* = atan2(sc, -c),
// the cone wi.t = -wo.t), cos psi = 1 - 2 u2 (density sin psi / 2 on (0, pi));
// pdf_s = p_log(delta) wi.z / (2 Z (1 - (wi.t)^2)); p_s = sum ks/(sum kd + sum ks).
const float BANKS_S_MAX = 1.0;

float banks_logistic_scale(float n) {
    return n > 0.0 ? min(sqrt(3.0 / n) * INV_PI, BANKS_S_MAX) : BANKS_S_MAX;
}

// x: c = wo.t, y: sqrt(1 - c^2), z: theta*, w: s; and F(-theta*), 1 - F(pi - theta*), Z.
struct BanksCone {
    vec4 g;
    vec3 f;
};

BanksCone banks_cone(GpuMaterial m, vec3 wo) {
    float c = clamp(wo.x, -1.0, 1.0);
    float sc = sqrt((1.0 - c) * (1.0 + c));
    float theta = atan(sc, -c);
    float s = banks_logistic_scale(m.n);
    // Logistic CDF 1/(1 + e^(-x/s)), the exponential capped (f32 overflow).
    float f_lo = 1.0 / (1.0 + exp(min(theta / s, 80.0)));
    float g_hi = 1.0 / (1.0 + exp(min((PI - theta) / s, 80.0)));
    return BanksCone(vec4(c, sc, theta, s), vec3(f_lo, g_hi, 1.0 - f_lo - g_hi));
}

float banks_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ps = spec_probability(m.diffuse.rgb, m.specular.rgb);
    float pdf = (1.0 - ps) * cosine_pdf(wi);
    if (ps > 0.0) {
        BanksCone k = banks_cone(m, wo);
        float c = k.g.x;
        float sc = k.g.y;
        // Clamp: |wi.t| may exceed 1 for non-unit inputs.
        float a = clamp(wi.x, -1.0, 1.0);
        // sin^2 theta as wi.y^2 + wi.z^2: 1 - a^2 cancels near wi = +-t.
        float sa2 = wi.y * wi.y + wi.z * wi.z;
        float sa = sqrt(sa2);
        float d = atan(-(sa * c + a * sc), sa * sc - a * c);
        float e = exp(-abs(d) / k.g.w);
        float plog = e / (k.g.w * (1.0 + e) * (1.0 + e));
        // Guard: wi || +-t (sin theta = 0, only at the horizon): 1/sin^2 would overflow.
        pdf += ps * plog * max(wi.z, 0.0) / (2.0 * k.f.z * max(sa2, DEN_MIN));
    }
    return pdf;
}

BrdfSample banks_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 k = pick(u.x, spec_probability(m.diffuse.rgb, m.specular.rgb));
    vec3 wi;
    if (k.x > 0.5) {
        BanksCone g = banks_cone(m, wo);
        float c = g.g.x;
        float sc = g.g.y;
        float theta = g.g.z;
        float v = g.f.x + k.y * g.f.z;
        // 1 - u' is pick's complement (u' may be within rounding of 1).
        float w = g.f.y + k.z * g.f.z;
        float d = clamp(g.g.w * (log(v) - log(w)), -theta, PI - theta);
        float sd = sin(d);
        float cd = cos(d);
        float a = -c * cd - sc * sd;
        float st = max(sc * cd - c * sd, 0.0);
        float cpsi = 1.0 - 2.0 * u.y;
        float spsi = 2.0 * sqrt(u.y * (1.0 - u.y));
        wi = vec3(a, st * cpsi, st * spsi);
    } else {
        wi = cosine_hemisphere_c(k.y, k.z, u.y);
    }
    return finish_sample(wi, banks_pdf(m, wo, wi), banks_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_BANKS_GLSL
