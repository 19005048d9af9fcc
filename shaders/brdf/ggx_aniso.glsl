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

#endif // BURNISH_BRDF_GGX_ANISO_GLSL
