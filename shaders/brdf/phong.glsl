#ifndef BURNISH_BRDF_PHONG_GLSL
#define BURNISH_BRDF_PHONG_GLSL

// Normalized Phong (Phong 1975, "Illumination for computer generated pictures";
// energy-normalized, reciprocal form of Lewis 1994, "Making shaders more physically
// plausible"):
//
//   f(wi, wo) = kd/pi + ks (n+2)/(2 pi) max(0, r.wo)^n,  r = 2(n.wi)n - wi = (-wi.x, -wi.y, wi.z).
//
// f64 twin: src/brdf/phong.rs.
//
// Precision: dot(r, wo) has ~1e-7 absolute error, which x^n turns into n * 1e-7 relative
// (1e-3 at n = 1e4). For unit vectors 1 - r.wo = |r - wo|^2 / 2, and r - wo is formed
// component-wise from the inputs (one rounding each), so the deficit keeps a few-ulp
// relative accuracy; pow1m then evaluates (1 - y)^n without losing it.

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 phong_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    vec3 d = vec3(-wi.x - wo.x, -wi.y - wo.y, wi.z - wo.z);
    float lobe = pow1m(0.5 * dot(d, d), m.n);
    return m.diffuse.rgb * INV_PI + m.specular.rgb * ((m.n + 2.0) * (0.5 * INV_PI) * lobe);
}

// Sampling (src/brdf/phong.rs): cosine sampling mixed with the (n+1)/(2 pi) cos^n lobe
// about r = (-wo.x, -wo.y, wo.z) (Lafortune & Willems 1994); p_s = sum ks/(sum kd +
// sum ks), 0 for n = 0. The pdf's lobe uses the same deficit form as the eval.
float phong_spec_prob(GpuMaterial m) {
    return m.n > 0.0 ? spec_probability(m.diffuse.rgb, m.specular.rgb) : 0.0;
}

float phong_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ps = phong_spec_prob(m);
    float pdf = (1.0 - ps) * cosine_pdf(wi);
    if (ps > 0.0) {
        vec3 d = vec3(-wi.x - wo.x, -wi.y - wo.y, wi.z - wo.z);
        pdf += ps * (m.n + 1.0) * (0.5 * INV_PI) * pow1m(0.5 * dot(d, d), m.n);
    }
    return pdf;
}

BrdfSample phong_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 k = pick(u.x, phong_spec_prob(m));
    vec3 wi;
    if (k.x > 0.5) {
        vec2 cs = power_cos_c(k.y, k.z, m.n);
        wi = around(vec3(-wo.x, -wo.y, wo.z), cs.x, cs.y, TWO_PI * u.y);
    } else {
        wi = cosine_hemisphere_c(k.y, k.z, u.y);
    }
    return finish_sample(wi, phong_pdf(m, wo, wi), phong_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_PHONG_GLSL
