#version 450
#extension GL_GOOGLE_include_directive : require
// Split-sum environment lighting (the `prefiltered` strategy; Karis 2013, Filament,
// the Khronos glTF sample viewer), biased on purpose. Per pixel:
//   specular = prefiltered(R_bent, alpha) * (F0 A + B)     (DFG table: n.v x roughness)
//   diffuse  = kd' E(n) / pi                               (E from SH9 irradiance)
// Every BRDF is mapped to an equivalent isotropic GGX lobe (alpha), a specular scale
// and a diffuse albedo (lobe_of below; the mapping is documented in
// src/pass/prefiltered.rs; a factored BRDF carries its own lobe and tabulated albedo,
// src/brdf/factorized.rs). Anisotropy bends the reflection normal (Filament, at a
// quarter of its strength), and R leans towards n by alpha^2 (Filament).

// The factored BRDFs' tables (shaders/include/brdf.glsl): after the per-pixel slots.
#define FACTOR_BINDING 14
#include "../include/shading.glsl"
#include "../include/env.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 7) uniform texture2D pf_tex;
layout(set = 0, binding = 8) uniform sampler pf_smp;
layout(set = 0, binding = 9) uniform texture2D dfg_tex;
layout(set = 0, binding = 10) uniform sampler dfg_smp;
// SH9 irradiance, pre-convolved: E(n) = k0 + k1 x + k2 y + k3 z + k4 xy + k5 yz
// + k6 xz + k7 (3 y^2 - 1) + k8 (x^2 - z^2) (src/env/prefilter.rs, Irradiance).
layout(set = 0, binding = 11, std430) readonly buffer Sh { vec4 sh[9]; };

layout(push_constant) uniform Push { GpuPrefilteredParams p; } pc;

// The fraction of Filament's bend of the reflection normal applied (see main).
const float BEND_STRENGTH = 0.25;

// Banks' diffuse factor sin(wi, t) averaged over a cosine-weighted hemisphere: 8 / (3 pi).
const float BANKS_DIFFUSE_MEAN = 0.848826363156775;

struct Lobe {
    // Isotropic GGX alpha of the prefiltered lookup.
    float alpha;
    // Filament's anisotropy in [-1, 1]: alpha_t = alpha (1 + a), alpha_b = alpha (1 - a).
    float anisotropy;
    // specular = prefiltered * (f0 * A + B * f90) * scale.
    vec3 f0;
    float f90;
    vec3 scale;
    // Directional-albedo factor of the diffuse part (times E / pi).
    vec3 diffuse;
};

float alpha_from_blinn(float n) {
    return sqrt(2.0 / (max(n, 0.0) + 2.0));
}

// Filament's parametrization of an (alpha_t, alpha_b) pair.
void set_aniso(inout Lobe l, float at, float ab) {
    at = max(at, 1e-4);
    ab = max(ab, 1e-4);
    l.alpha = 0.5 * (at + ab);
    l.anisotropy = (at - ab) / (at + ab);
}

Lobe lobe_of(GpuMaterial m, float nv) {
    Lobe l;
    l.alpha = 1.0;
    l.anisotropy = 0.0;
    // No Fresnel: A + B, the GGX directional albedo, times ks.
    l.f0 = vec3(1.0);
    l.f90 = 1.0;
    l.scale = m.specular.rgb;
    l.diffuse = m.diffuse.rgb;
    // A variant specialized to one BRDF switches on the constant, as brdf.glsl does
    // (written out, so that the op counter folds it too): gallivm would otherwise run
    // every case, masked.
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    switch (kind) {
    case BRDF_LAMBERT:
        l.scale = vec3(0.0);
        break;
    case BRDF_PHONG:
        // A lobe around R: the half-vector angle is half the angle to R, so Phong n is
        // Blinn-Phong 4n.
        l.alpha = alpha_from_blinn(4.0 * m.n);
        break;
    case BRDF_BLINN_PHONG:
        l.alpha = alpha_from_blinn(m.n);
        break;
    case BRDF_BANKS:
        // Phong-like lobe of the same n, but unnormalized (ks lobe / pi): its energy is
        // that of Phong's times 2 / (n + 2); diffuse kd sin(wi, t) with sin averaged.
        l.alpha = alpha_from_blinn(4.0 * m.n);
        l.scale = m.specular.rgb * (2.0 / (max(m.n, 0.0) + 2.0));
        l.diffuse = m.diffuse.rgb * BANKS_DIFFUSE_MEAN;
        break;
    case BRDF_WARD:
    case BRDF_WARD_GMD:
        set_aniso(l, m.alpha_x, m.alpha_y);
        break;
    case BRDF_ASHIKHMIN_SHIRLEY: {
        set_aniso(l, alpha_from_blinn(m.nu), alpha_from_blinn(m.nv));
        vec3 rs = m.specular.rgb;
        l.f0 = rs;
        l.scale = vec3(1.0);
        // rd (1 - rs) (28 / 23 pi) g(wi) g(wo) has albedo rd (1 - rs) g(wo) under
        // uniform light (the g(wi) factor integrates to 23 / 28 against cos / pi).
        float q = 1.0 - 0.5 * nv;
        float go = 1.0 - q * q * q * q * q;
        l.diffuse = m.diffuse.rgb * (vec3(1.0) - rs) * go;
        break;
    }
    case BRDF_GGX_ANISO:
        set_aniso(l, m.alpha_x, m.alpha_y);
        l.f0 = m.specular.rgb;
        l.scale = vec3(1.0);
        break;
    case BRDF_FACTORIZED: {
        // The table's fitted lobe; its albedo replaces F0 A + B (main), diffuse in it.
        vec2 a = factorized_lobe(m.factor);
        set_aniso(l, a.x, a.y);
        l.diffuse = vec3(0.0);
        break;
    }
    default:
        l.scale = vec3(0.0);
        l.diffuse = vec3(0.0);
        break;
    }
    return l;
}

vec3 irradiance(vec3 n) {
    vec3 e = sh[0].rgb + sh[1].rgb * n.x + sh[2].rgb * n.y + sh[3].rgb * n.z
        + sh[4].rgb * (n.x * n.y) + sh[5].rgb * (n.y * n.z) + sh[6].rgb * (n.x * n.z)
        + sh[7].rgb * (3.0 * n.y * n.y - 1.0) + sh[8].rgb * (n.x * n.x - n.z * n.z);
    // Nine coefficients ring (go negative) opposite a strong sun; light is not negative.
    return max(e, vec3(0.0));
}

void main() {
    GpuMaterial m0 = preload_material0();
    uint id;
    ivec2 px = shading_pixel_and_id(pc.p.width, pc.p.height, pc.p.material_count, true, id);
    if (px.x < 0) {
        return;
    }
    ShadingPoint s = shading_point_of(px, id, pc.p.eye, pc.p.material_count);
    if (s.state != SHADE_OK) {
        imageStore(out_radiance, px, unshaded_value(s));
        return;
    }
    // Horizon rule, as in brdf_eval: nothing is reflected towards wo below the surface.
    if (!(s.wo.z > 0.0)) {
        imageStore(out_radiance, px, vec4(0.0, 0.0, 0.0, 1.0));
        return;
    }
    GpuMaterial m = pixel_material_preloaded(s.material, px, m0);
    float nv = clamp(s.wo.z, 1e-4, 1.0);
    Lobe l = lobe_of(m, nv);
    vec3 n = s.frame.n;
    vec3 v = to_world(s.frame, s.wo);
    float alpha = clamp(l.alpha, 0.0, 1.0);
    float rough = sqrt(alpha);
    // Filament's bent reflection normal (surface_light_indirect.fs, getReflectedVector):
    // the direction of the smaller roughness (the bitangent when alpha_t > alpha_b)
    // spans, with v, the plane the normal is bent in, towards v. At Filament's strength,
    // |a| saturate(5 r), R swings far past the lobe at grazing view (0.37 against 0.17
    // relative RMSE for the isotropic lookup at alpha_x/alpha_y = 2,
    // tests/environment_prefiltered.rs); a quarter of it beats the isotropic lookup at
    // every ratio measured (1.05 to 4, both orientations).
    vec3 r_normal = n;
    if (l.anisotropy != 0.0) {
        vec3 dir = l.anisotropy >= 0.0 ? s.frame.b : s.frame.t;
        vec3 a_tangent = cross(dir, v);
        vec3 a_normal = cross(a_tangent, dir);
        float bend = BEND_STRENGTH * abs(l.anisotropy) * clamp(5.0 * rough, 0.0, 1.0);
        vec3 bent = mix(n, a_normal, bend);
        float len = length(bent);
        r_normal = len > 1e-6 ? bent / len : n;
    }
    // Filament's dominant direction (getSpecularDominantDirection): the lobe's mass
    // leans from R towards n as alpha grows.
    vec3 r = normalize(mix(reflect(-v, r_normal), n, alpha * alpha));
    float lod = rough * float(pc.p.levels - 1u);
    vec3 pre = textureLod(sampler2D(pf_tex, pf_smp), env_direction_to_uv(r), lod).rgb;
    vec2 ab = textureLod(sampler2D(dfg_tex, dfg_smp), vec2(nv, rough), 0.0).rg;
    vec3 spec = pre * (l.f0 * ab.x + l.f90 * ab.y) * l.scale;
    if ((BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY) == BRDF_FACTORIZED) {
        // The tabulated directional albedo (the whole BRDF's: lobe and diffuse part).
        spec = pre * factorized_albedo(m.factor, s.wo);
    }
    vec3 diffuse = l.diffuse * irradiance(n) * INV_PI;
    imageStore(out_radiance, px, vec4(occluded(spec + diffuse, px), 1.0));
}
