#ifndef BURNISH_BRDF_GGX_ANISO_GLSL
#define BURNISH_BRDF_GGX_ANISO_GLSL

// Anisotropic GGX / Trowbridge-Reitz in the form of the glTF KHR_materials_anisotropy
// extension (Walter et al. 2007, "Microfacet models for refraction through rough
// surfaces"; anisotropic D of Burley 2012; height-correlated Smith visibility of
// Heitz 2014, "Understanding the masking-shadowing function"):
//
//   f = kd/pi + F D V,
//   D = 1 / (pi ax ay ((h.t/ax)^2 + (h.b/ay)^2 + (h.n)^2)^2),  h = (wi + wo)/|wi + wo|,
//   V = 0.5 / (cos ti sqrt((ax wo.t)^2 + (ay wo.b)^2 + cos^2 to) + cos to sqrt((ax wi.t)^2 + (ay wi.b)^2 + cos^2 ti)),
//   F = f0 + (1 - f0)(1 - h.wi)^5,  h.wi = |wi + wo|/2.
//
// Roughnesses are clamped to [ALPHA_MIN, ALPHA_MAX].
// f64 twin: src/brdf/ggx_aniso.rs.
//
// Precision: the bracket is homogeneous of degree 0 in h, so it is evaluated as
// ((ht.x/ax)^2 + (ht.y/ay)^2 + ht.z^2)/|ht|^2 with the unnormalized ht = wi + wo: positive
// sums of exactly-summed components, no normalization error in ht.x/ax at alpha = 1e-3.
// V's square roots are of positive sums too. Range: D <= 1/(pi alpha^2) ~ 3e7 at
// alpha = 1e-4 (3e11 at ALPHA_MIN); ht.x/ax <= 2e6, squared 4e12; all well inside f32.

#include "../include/layout.glsl"
#include "../include/math.glsl"
#include "../include/warp.glsl"

vec3 ggx_aniso_eval(GpuMaterial m, vec3 wi, vec3 wo) {
    vec3 diffuse = m.diffuse.rgb * INV_PI;
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // wi ~ -wo at the horizon: h undefined; specular 0.
    if (hh < HH_MIN) {
        return diffuse;
    }
    float ax = clamp_alpha(m.alpha_x);
    float ay = clamp_alpha(m.alpha_y);
    float tx = ht.x / ax;
    float ty = ht.y / ay;
    // r = 1/bracket. nt > 0: hh >= HH_MIN and alpha <= ALPHA_MAX keep it a normal float.
    float r = hh / (tx * tx + ty * ty + ht.z * ht.z);
    float lo = sqrt((ax * wo.x) * (ax * wo.x) + (ay * wo.y) * (ay * wo.y) + wo.z * wo.z);
    float li = sqrt((ax * wi.x) * (ax * wi.x) + (ay * wi.y) * (ay * wi.y) + wi.z * wi.z);
    // D V = 0.5 r^2 / (pi ax ay (cos ti lo + cos to li)).
    // Guard: both cosines tiny, the denominator -> 0 and the quotient would overflow.
    float den = max(PI * ax * ay * (wi.z * lo + wo.z * li), DEN_MIN);
    float dv = 0.5 * r * r / den;
    return diffuse + schlick(m.specular.rgb, 0.5 * sqrt(hh)) * dv;
}

// Sampling (src/brdf/ggx_aniso.rs): visible normals, Heitz 2018, "Sampling the GGX
// distribution of visible normals", Listing 1; pdf(wi) = D_wo(h)/(4 wo.h)
// = D(h)/(2 (cos theta_o + lo)); mixed with cosine sampling,
// p_s = sum F(cos theta_o)/(sum F + sum kd).
float ggx_aniso_spec_prob(GpuMaterial m, vec3 wo) {
    return spec_probability(m.diffuse.rgb, schlick(m.specular.rgb, wo.z));
}

float ggx_aniso_pdf(GpuMaterial m, vec3 wo, vec3 wi) {
    float ps = ggx_aniso_spec_prob(m, wo);
    float pdf = (1.0 - ps) * cosine_pdf(wi);
    vec3 ht = wi + wo;
    float hh = dot(ht, ht);
    // Guard: h undefined (wi ~ -wo at the horizon): no specular density.
    if (ps > 0.0 && hh >= HH_MIN) {
        float ax = clamp_alpha(m.alpha_x);
        float ay = clamp_alpha(m.alpha_y);
        float tx = ht.x / ax;
        float ty = ht.y / ay;
        float r = hh / (tx * tx + ty * ty + ht.z * ht.z);
        float lo = sqrt((ax * wo.x) * (ax * wo.x) + (ay * wo.y) * (ay * wo.y) + wo.z * wo.z);
        pdf += ps * r * r / (2.0 * PI * ax * ay * (wo.z + lo));
    }
    return pdf;
}

BrdfSample ggx_aniso_sample(GpuMaterial m, vec3 wo, vec2 u) {
    vec3 k = pick(u.x, ggx_aniso_spec_prob(m, wo));
    vec3 wi;
    if (k.x > 0.5) {
        float ax = clamp_alpha(m.alpha_x);
        float ay = clamp_alpha(m.alpha_y);
        vec3 vh = normalize(vec3(ax * wo.x, ay * wo.y, wo.z));
        float lensq = vh.x * vh.x + vh.y * vh.y;
        // Guard: wo || n (Vh = n): any tangent will do.
        vec3 t1 = lensq > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
        vec3 t2 = cross(vh, t1);
        float r = sqrt(k.y);
        float phi = TWO_PI * u.y;
        float p1 = r * cos(phi);
        float s = 0.5 * (1.0 + vh.z);
        float sp = sin(phi);
        float q = sqrt(max(1.0 - p1 * p1, 0.0));
        float p2 = (1.0 - s) * q + s * r * sp;
        // 1 - p1^2 - p2^2 = s (q - r sin phi)(q + p2), q - r sin phi = (1 - r^2)/(q + r sin phi)
        // for sin phi > 0, 1 - r^2 = pick's complement: the direct form cancels at the rim.
        float d = sp > 0.0 ? k.z / (q + r * sp) : q - r * sp;
        vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(s * d * (q + p2), 0.0)) * vh;
        vec3 h = normalize(vec3(ax * nh.x, ay * nh.y, max(nh.z, 0.0)));
        float hw = dot(h, wo);
        // h facing away from wo (only by rounding for visible normals).
        if (!(hw > 0.0)) {
            return sample_failed();
        }
        wi = 2.0 * hw * h - wo;
    } else {
        wi = cosine_hemisphere_c(k.y, k.z, u.y);
    }
    return finish_sample(wi, ggx_aniso_pdf(m, wo, wi), ggx_aniso_eval(m, wi, wo));
}

#endif // BURNISH_BRDF_GGX_ANISO_GLSL
