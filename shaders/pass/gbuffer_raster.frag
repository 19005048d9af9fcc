#version 450
#extension GL_GOOGLE_include_directive : require
// Raster G-buffer pass, fragment stage: writes the G-buffer of src/gbuffer/mod.rs
// (position, normal, tangent with handedness, material id) for the nearest surface;
// the render pass clears to the background (zero vectors, BACKGROUND_ID).

#include "../include/layout.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;

layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 rotation;
    uint material;
    uint double_sided;
    uint pad0;
    uint pad1;
} pc;

layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_tangent;
layout(location = 3) out uint o_material;

void main() {
    vec3 n = normalize(v_normal);
    vec3 t = v_tangent.xyz;
    // glTF: w is the bitangent sign, bitangent = w * cross(n, t).
    float w = v_tangent.w < 0.0 ? -1.0 : 1.0;
    if (!gl_FrontFacing) {
        if (pc.double_sided == 0u) {
            discard;
        }
        // glTF double-sided: the back face is lit with its normal reversed; t flips with
        // it so the bitangent w * cross(n, t) keeps its direction on the surface.
        n = -n;
        t = -t;
    }
    // KHR_materials_anisotropy: the anisotropy direction is the tangent rotated by
    // anisotropyRotation towards the bitangent, in the tangent-bitangent plane.
    t = t - n * dot(n, t);
    if (dot(t, t) < 1.0e-12) {
        // No usable tangent (parallel to n or absent): any one in the tangent plane,
        // as the G-buffer's own fallback does; only anisotropic materials notice.
        t = cross(abs(n.y) < 0.999 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), n);
    }
    t = normalize(t);
    vec3 b = w * cross(n, t);
    vec3 ta = pc.rotation.x * t + pc.rotation.y * b;
    o_position = vec4(v_position, 1.0);
    o_normal = vec4(n, 0.0);
    o_tangent = vec4(ta, w);
    o_material = pc.material;
}
