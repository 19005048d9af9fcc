#ifndef BURNISH_BRDF_ASHIKHMIN_SHIRLEY_GLSL
#define BURNISH_BRDF_ASHIKHMIN_SHIRLEY_GLSL

// Ashikhmin & Shirley 2000, "An anisotropic Phong BRDF model":
//
//   f = f_spec + f_diff,
//   f_spec = sqrt((nu+1)(nv+1))/(8 pi) (n.h)^((nu (h.t)^2 + nv (h.b)^2)/(1 - (h.n)^2))
//            / ((h.wi) max(cos ti, cos to)) F(h.wi),   F(c) = rs + (1 - rs)(1 - c)^5,
//   f_diff = 28 rd/(23 pi) (1 - rs) (1 - (1 - cos ti/2)^5) (1 - (1 - cos to/2)^5),
//
// with h = (wi + wo)/|wi + wo|; 1 - (h.n)^2 is evaluated as (h.t)^2 + (h.b)^2 and
// h.wi = h.wo as |wi + wo|/2 (both exact for unit vectors; see the Rust twin).
// f64 twin: src/brdf/ashikhmin_shirley.rs. Needs layout.glsl and math.glsl.
//
// Precision:
// - base: n.h = ht.z/L and its deficit 1 - n.h = (ht.x^2 + ht.y^2)/(L (L + ht.z)) (positive
//   sums), combined by pow_xy as in Blinn-Phong. At grazing the lobe with small exponents
//   is far from its peak and multiplied by 1/cos, so there n.h itself must be used;
// - exponent: (nu ht.x^2 + nv ht.y^2)/(ht.x^2 + ht.y^2) from the unnormalized half vector
//   is a weighted mean of nu and nv, well conditioned, where 1 - (h.n)^2 cancels;
// - diffuse: 1 - q^5 with q = 1 - c/2 cancels at grazing; 1 - q^5 = (1 - q)(1 + q + q^2
//   + q^3 + q^4) with 1 - q = c/2 exactly is a product of positive terms.

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 ashikhmin_shirley_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    vec3 rd = m.diffuse.rgb;
    vec3 rs = m.specular.rgb;
    float qi = 1.0 - 0.5 * wi.z;
    float qo = 1.0 - 0.5 * wo.z;
    float gi = 0.5 * wi.z * (1.0 + qi * (1.0 + qi * (1.0 + qi * (1.0 + qi))));
    float go = 0.5 * wo.z * (1.0 + qo * (1.0 + qo * (1.0 + qo * (1.0 + qo))));
    vec3 diffuse = rd * (vec3(1.0) - rs) * ((28.0 / 23.0) * INV_PI * gi * go);
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // wi ~ -wo at the horizon: h undefined; specular 0.
    if (hh < HH_MIN) {
        return diffuse;
    }
    float l = sqrt(hh);
    float hx2 = ht.x * ht.x;
    float hy2 = ht.y * ht.y;
    float sxy = hx2 + hy2;
    // Guard h = n: the exponent is 0/0, but the base n.h is 1 (deficit 0), so the
    // factor is 1 for any finite exponent; take 0.
    float e = sxy > 0.0 ? (m.nu * hx2 + m.nv * hy2) / sxy : 0.0;
    float lobe = pow_xy(ht.z / l, sxy / (l * (l + ht.z)), e);
    float norm = sqrt((m.nu + 1.0) * (m.nv + 1.0)) * (0.125 * INV_PI);
    float h_dot_k = 0.5 * l;
    // Guard: both cosines tiny, the denominator -> 0 and the quotient would overflow.
    float den = max(h_dot_k * max(wi.z, wo.z), DEN_MIN);
    return diffuse + schlick(rs, h_dot_k) * (norm * lobe / den);
}

// Sampling (src/brdf/ashikhmin_shirley.rs): Ashikhmin & Shirley 2000, eqs. 9-10:
// (cos phi, sin phi) ~ (sqrt(nv+1) cos 2 pi u1, sqrt(nu+1) sin 2 pi u1) (the quadrant
// formula without atan), cos theta_h = u2^(1/(nu cos^2 + nv sin^2 + 1)),
// p_h = sqrt((nu+1)(nv+1))/(2 pi) (n.h)^e, pdf(wi) = p_h/(4 h.wo); mixed with cosine
// sampling, p_s = sum F(cos theta_o)/(sum F + sum rd (1 - rs)).
float ashikhmin_shirley_spec_prob(GpuMaterial m, vec3 wo) {
    vec3 rs = m.specular.rgb;
    return spec_probability(m.diffuse.rgb * (vec3(1.0) - rs), schlick(rs, wo.z));
}

float ashikhmin_shirley_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ps = ashikhmin_shirley_spec_prob(m, wo);
    float pdf = (1.0 - ps) * cosine_pdf(wi);
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // Guard: h undefined (wi ~ -wo at the horizon): no specular density.
    if (ps > 0.0 && hh >= HH_MIN) {
        float l = sqrt(hh);
        float hx2 = ht.x * ht.x;
        float hy2 = ht.y * ht.y;
        float sxy = hx2 + hy2;
        // Guard h = n: 0/0 exponent; the base is 1, take 0.
        float e = sxy > 0.0 ? (m.nu * hx2 + m.nv * hy2) / sxy : 0.0;
        float lobe = pow_xy(ht.z / l, sxy / (l * (l + ht.z)), e);
        float norm = sqrt((m.nu + 1.0) * (m.nv + 1.0)) * (0.5 * INV_PI);
        pdf += ps * norm * lobe / (2.0 * l);
    }
    return pdf;
}

BrdfSample ashikhmin_shirley_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 k = pick(u.x, ashikhmin_shirley_spec_prob(m, wo));
    vec3 wi;
    if (k.x > 0.5) {
        float xi = TWO_PI * k.y;
        vec2 d = vec2(sqrt(m.nv + 1.0) * cos(xi), sqrt(m.nu + 1.0) * sin(xi));
        d = d * inversesqrt(dot(d, d));
        float e = m.nu * d.x * d.x + m.nv * d.y * d.y;
        vec2 cs = power_cos(u.y, e);
        vec3 h = vec3(cs.y * d.x, cs.y * d.y, cs.x);
        float hw = dot(h, wo);
        // h facing away from wo: not a reflection off h.
        if (!(hw > 0.0)) {
            return sample_failed();
        }
        wi = 2.0 * hw * h - wo;
    } else {
        wi = cosine_hemisphere_c(k.y, k.z, u.y);
    }
    return finish_sample(wi, ashikhmin_shirley_pdf(m, wo, wi), ashikhmin_shirley_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_ASHIKHMIN_SHIRLEY_GLSL
