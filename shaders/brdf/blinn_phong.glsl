#ifndef BURNISH_BRDF_BLINN_PHONG_GLSL
#define BURNISH_BRDF_BLINN_PHONG_GLSL

// Normalized Blinn-Phong (Blinn 1977, "Models of light reflection for computer
// synthesized pictures"; the (n+8)/(8 pi) normalization of Akenine-Moller, Haines &
// Hoffman, Real-Time Rendering):
//
//   f(wi, wo) = kd/pi + ks (n+8)/(8 pi) (n.h)^n,  h = (wi + wo)/|wi + wo|.
//
// f64 twin: src/brdf/blinn_phong.rs.
//
// Precision: n.h = ht.z/|ht| is within an ulp of 1 near the peak, so (n.h)^n would carry
// n ulps of error; the deficit 1 - n.h = (ht.x^2 + ht.y^2)/(L (L + ht.z)) (half_deficit)
// is a ratio of positive sums, accurate to a few ulp relative; far from the peak
// n.h = ht.z/L itself is the accurate one (pow_xy picks).

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 blinn_phong_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    vec3 diffuse = m.diffuse.rgb * INV_PI;
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // wi ~ -wo at the horizon: h undefined; specular 0.
    if (hh < HH_MIN) {
        return diffuse;
    }
    float l = sqrt(hh);
    float lobe = pow_xy(ht.z / l, half_deficit(ht, l), m.n);
    return diffuse + m.specular.rgb * ((m.n + 8.0) * (0.125 * INV_PI) * lobe);
}

// Sampling (src/brdf/blinn_phong.rs): cosine sampling mixed with the half-vector lobe
// p_h = (n+1)/(2 pi) (n.h)^n, pdf(wi) = p_h/(4 h.wo), h.wo = |wi + wo|/2;
// p_s = sum ks/(sum kd + sum ks).
float blinn_phong_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ps = spec_probability(m.diffuse.rgb, m.specular.rgb);
    float pdf = (1.0 - ps) * cosine_pdf(wi);
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // Guard: h undefined (wi ~ -wo at the horizon): no specular density.
    if (ps > 0.0 && hh >= HH_MIN) {
        float l = sqrt(hh);
        float lobe = pow_xy(ht.z / l, half_deficit(ht, l), m.n);
        pdf += ps * (m.n + 1.0) * (0.5 * INV_PI) * lobe / (2.0 * l);
    }
    return pdf;
}

BrdfSample blinn_phong_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 k = pick(u.x, spec_probability(m.diffuse.rgb, m.specular.rgb));
    vec3 wi;
    if (k.x > 0.5) {
        vec2 cs = power_cos_c(k.y, k.z, m.n);
        float phi = TWO_PI * u.y;
        vec3 h = vec3(cs.y * cos(phi), cs.y * sin(phi), cs.x);
        float hw = dot(h, wo);
        // h facing away from wo: not a reflection off h.
        if (!(hw > 0.0)) {
            return sample_failed();
        }
        wi = 2.0 * hw * h - wo;
    } else {
        wi = cosine_hemisphere_c(k.y, k.z, u.y);
    }
    return finish_sample(wi, blinn_phong_pdf(m, wo, wi), blinn_phong_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_BLINN_PHONG_GLSL
