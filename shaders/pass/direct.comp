#version 450
#extension GL_GOOGLE_include_directive : require
// Direct lighting: point and directional lights, L = f(wi, wo) * E * cos(theta_i),
// with E = I / r^2 for a point light of intensity I (W/sr) at distance r, and the
// light's irradiance for a directional light.

#include "../include/gbuffer.glsl"
#include "../include/frame.glsl"
#include "../include/brdf.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 4, rgba32f) uniform writeonly image2D out_radiance;
layout(set = 0, binding = 5, std430) readonly buffer Materials { GpuMaterial materials[]; };
layout(set = 0, binding = 6, std430) readonly buffer Lights { GpuLight lights[]; };

layout(push_constant) uniform Push { GpuView view; } pc;

// Shown where the G-buffer names a material the table does not have: loud on
// purpose, and finite, so the mistake is visible rather than a GPU fault.
const vec3 MATERIAL_ERROR_COLOR = vec3(1.0, 0.0, 1.0);
const float FLT_MAX = 3.4028235e38;
// Point lights closer than this (squared distance) are skipped: E = I / r^2 would
// overflow, and a light inside the surface illuminates nothing meaningful.
const float MIN_LIGHT_DIST2 = 1.0e-12;

bool finite3(vec3 v) {
    // Ordered comparisons are false for NaN, and |inf| > FLT_MAX.
    return all(lessThanEqual(abs(v), vec3(FLT_MAX)));
}

vec3 shade(ivec2 px, uint id) {
    if (id >= pc.view.material_count) {
        return MATERIAL_ERROR_COLOR;
    }
    vec3 pos = imageLoad(g_position, px).xyz;
    Frame f = make_frame(imageLoad(g_normal, px).xyz, imageLoad(g_tangent, px));
    // Invalid G-buffer data (non-finite, or a zero-length normal or tangent)
    // shades to 0 without touching the neighbours.
    if (!f.valid || !finite3(pos)) {
        return vec3(0.0);
    }
    vec3 wo_world = pc.view.eye.w > 0.5 ? normalize(pc.view.eye.xyz - pos) : pc.view.eye.xyz;
    vec3 wo = to_local(f, wo_world);
    GpuMaterial m = materials[id];
    vec3 radiance = vec3(0.0);
    for (uint i = 0u; i < pc.view.light_count; i++) {
        GpuLight light = lights[i];
        vec3 wi_world;
        vec3 e;
        if (light.kind == 0u) {
            vec3 d = light.position.xyz - pos;
            float r2 = dot(d, d);
            if (r2 < MIN_LIGHT_DIST2) {
                continue;
            }
            wi_world = d * inversesqrt(r2);
            e = light.color.rgb / r2;
        } else {
            wi_world = light.position.xyz;
            e = light.color.rgb;
        }
        vec3 wi = to_local(f, wi_world);
        if (wi.z > 0.0) {
            radiance += brdf_eval(m, wi, wo) * e * wi.z;
        }
    }
    return radiance;
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(pc.view.width) || px.y >= int(pc.view.height)) {
        return;
    }
    uint id = imageLoad(g_material, px).x;
    if (id == BACKGROUND_ID) {
        imageStore(out_radiance, px, vec4(0.0));
        return;
    }
    imageStore(out_radiance, px, vec4(shade(px, id), 1.0));
}
