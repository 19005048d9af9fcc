#version 450
#extension GL_GOOGLE_include_directive : require
// Direct lighting: point and directional lights, L = f(wi, wo) * E * cos(theta_i),
// with E = I / r^2 for a point light of intensity I (W/sr) at distance r, and the
// light's irradiance for a directional light.

// The factored BRDF's table (shaders/include/brdf.glsl).
#define FACTOR_BINDING 8
#include "../include/shading.glsl"
#include "../include/baseline.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 7, std430) readonly buffer Lights { GpuLight lights[]; };

layout(push_constant) uniform Push { GpuView view; } pc;

// Point lights closer than this (squared distance) are skipped: E = I / r^2 would
// overflow, and a light inside the surface illuminates nothing meaningful.
const float MIN_LIGHT_DIST2 = 1.0e-12;

// The kernel since issue 16 (BASELINE_KERNELS = 0) reads the tables' first entries
// before any branch, where llvmpipe loads them once per SIMD group rather than lane by
// lane (shaders/include/shading.glsl, preload_material0): lights 0 to PRELOADED - 1
// and material 0 are read at the top of main(), at constant indices (the tables hold
// at least MIN_TABLE_ENTRIES, src/gpu.rs), and picked from there by selects; only
// later lights and other materials come from the tables. More preloaded materials were
// slower (measured, docs/roofline.md): each value is a SIMD register kept live.
const uint PRELOADED = MIN_TABLE_ENTRIES;

struct Preloaded {
    GpuLight l0;
    GpuLight l1;
    GpuLight l2;
    GpuLight l3;
    GpuMaterial m0;
};

Preloaded preload_tables() {
    Preloaded p;
    p.l0 = lights[0];
    p.l1 = lights[1];
    p.l2 = lights[2];
    p.l3 = lights[3];
    p.m0 = preload_material0();
    return p;
}

// Light i < PRELOADED (no loads in any branch).
GpuLight preloaded_light(uint i, Preloaded p) {
    if (i == 0u) {
        return p.l0;
    }
    if (i == 1u) {
        return p.l1;
    }
    return i == 2u ? p.l2 : p.l3;
}

// Light's contribution to the radiance towards s.wo (both kernels' arithmetic).
vec3 light_term(ShadingPoint s, GpuMaterial m, GpuLight light) {
    vec3 wi_world;
    vec3 e;
    if (light.kind != 1u) {
        vec3 d = light.position.xyz - s.pos;
        float r2 = dot(d, d);
        if (r2 < MIN_LIGHT_DIST2) {
            return vec3(0.0);
        }
        wi_world = d * inversesqrt(r2);
        e = light.color.rgb / r2;
        if (light.kind == 2u) {
            // KHR_lights_punctual spot cone: a = clamp(cos(theta) * scale + offset,
            // 0, 1), intensity * a^2, theta between the axis and the light-to-point
            // direction.
            float a = clamp(dot(-wi_world, light.spot.xyz) * light.spot.w + light.spot_offset, 0.0, 1.0);
            e *= a * a;
        }
    } else {
        wi_world = light.position.xyz;
        e = light.color.rgb;
    }
    vec3 wi = to_local(s.frame, wi_world);
    return wi.z > 0.0 ? brdf_eval(m, wi, s.wo) * e * wi.z : vec3(0.0);
}

// The kernel before issue 16 (BASELINE_KERNELS = 1): each light read in the loop,
// the material through pixel_material.
vec3 shade_baseline(ShadingPoint s, ivec2 px) {
    GpuMaterial m = pixel_material(s, px);
    vec3 radiance = vec3(0.0);
    for (uint i = 0u; i < pc.view.light_count; i++) {
        radiance += light_term(s, m, lights[i]);
    }
    return radiance;
}

// Two loops, so that a frame of at most PRELOADED lights has no load in any loop
// (gallivm runs both sides of a branch, each lane masked).
vec3 shade(ShadingPoint s, GpuMaterial m, Preloaded p) {
    vec3 radiance = vec3(0.0);
    uint n = pc.view.light_count;
    for (uint i = 0u; i < min(n, PRELOADED); i++) {
        radiance += light_term(s, m, preloaded_light(i, p));
    }
    for (uint i = PRELOADED; i < n; i++) {
        radiance += light_term(s, m, lights[i]);
    }
    return radiance;
}

void main_baseline() {
    ivec2 px = shading_pixel(pc.view.width, pc.view.height, pc.view.material_count);
    if (px.x < 0) {
        return;
    }
    ShadingPoint s = load_shading_point(px, pc.view.eye, pc.view.material_count);
    vec4 value = s.state == SHADE_OK ? vec4(shade_baseline(s, px), 1.0) : unshaded_value(s);
    if (pc.view.accumulate != 0u && s.state == SHADE_OK) {
        value.rgb += imageLoad(out_radiance, px).rgb;
    }
    imageStore(out_radiance, px, value);
}

void main() {
    if (BASELINE_KERNELS != 0u) {
        main_baseline();
        return;
    }
    Preloaded tables = preload_tables();
    // The material id loaded once (shading_pixel_and_id), not again for the shading point.
    uint id;
    ivec2 px = shading_pixel_and_id(pc.view.width, pc.view.height, pc.view.material_count, true, id);
    if (px.x < 0) {
        return;
    }
    ShadingPoint s = shading_point_of(px, id, pc.view.eye, pc.view.material_count);
    vec4 value = s.state == SHADE_OK ? vec4(shade(s, pixel_material_preloaded(s.material, px, tables.m0), tables), 1.0) : unshaded_value(s);
    if (pc.view.accumulate != 0u && s.state == SHADE_OK) {
        value.rgb += imageLoad(out_radiance, px).rgb;
    }
    imageStore(out_radiance, px, value);
}
