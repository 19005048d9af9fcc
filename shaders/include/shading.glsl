#ifndef BURNISH_INCLUDE_SHADING_GLSL
#define BURNISH_INCLUDE_SHADING_GLSL

// What every shading pass shares: the G-buffer (bindings 0-3), the output radiance
// image (4), the material table (5), and the per-pixel setup that turns a G-buffer
// texel into a shading point, applying the invalid-pixel rules of src/gbuffer/mod.rs
// in one place.

#include "gbuffer.glsl"
#include "frame.glsl"
#include "brdf.glsl"

layout(set = 0, binding = 4, rgba32f) uniform image2D out_radiance;
layout(set = 0, binding = 5, std430) readonly buffer Materials { GpuMaterial materials[]; };

// Shown where the G-buffer names a material the table does not have: loud on
// purpose, and finite, so the mistake is visible rather than a GPU fault.
const vec3 MATERIAL_ERROR_COLOR = vec3(1.0, 0.0, 1.0);
const float FLT_MAX = 3.4028235e38;

const uint SHADE_OK = 0u;
const uint SHADE_BACKGROUND = 1u;
// Non-finite position, normal or tangent, or a zero-length normal or tangent: radiance 0.
const uint SHADE_INVALID = 2u;
// A material id outside the table: MATERIAL_ERROR_COLOR.
const uint SHADE_BAD_MATERIAL = 3u;

struct ShadingPoint {
    uint state;
    vec3 pos;
    Frame frame;
    // Direction to the viewer, local frame.
    vec3 wo;
    uint material;
};

bool finite3(vec3 v) {
    // Ordered comparisons are false for NaN, and |inf| > FLT_MAX.
    return all(lessThanEqual(abs(v), vec3(FLT_MAX)));
}

// eye: GpuView.eye (w = 1: camera position; w = 0: unit direction to the viewer).
ShadingPoint load_shading_point(ivec2 px, vec4 eye, uint material_count) {
    ShadingPoint s;
    s.material = imageLoad(g_material, px).x;
    s.pos = vec3(0.0);
    s.wo = vec3(0.0, 0.0, 1.0);
    s.frame = make_frame(vec3(0.0, 0.0, 1.0), vec4(1.0, 0.0, 0.0, 1.0));
    if (s.material == BACKGROUND_ID) {
        s.state = SHADE_BACKGROUND;
        return s;
    }
    if (s.material >= material_count) {
        s.state = SHADE_BAD_MATERIAL;
        return s;
    }
    s.pos = imageLoad(g_position, px).xyz;
    s.frame = make_frame(imageLoad(g_normal, px).xyz, imageLoad(g_tangent, px));
    if (!s.frame.valid || !finite3(s.pos)) {
        s.state = SHADE_INVALID;
        return s;
    }
    vec3 wo_world = eye.w > 0.5 ? normalize(eye.xyz - s.pos) : eye.xyz;
    s.wo = to_local(s.frame, wo_world);
    s.state = SHADE_OK;
    return s;
}

// The value written for a pixel that is not SHADE_OK (alpha 0 marks background).
vec4 unshaded_value(ShadingPoint s) {
    if (s.state == SHADE_BACKGROUND) {
        return vec4(0.0);
    }
    return vec4(s.state == SHADE_BAD_MATERIAL ? MATERIAL_ERROR_COLOR : vec3(0.0), 1.0);
}

#endif // BURNISH_INCLUDE_SHADING_GLSL
