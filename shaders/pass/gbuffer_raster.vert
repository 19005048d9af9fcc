#version 450
// Raster G-buffer pass, vertex stage: world-space vertices (the loader applies each
// node's transform on the host) projected by the camera's view-projection matrix.
// The push block is shared with gbuffer_raster.frag and mirrored by
// `RasterPush` in src/gbuffer/raster.rs.

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_tangent;
layout(location = 3) in vec4 a_uv;

layout(push_constant) uniform Push {
    mat4 view_proj;
    // KHR_texture_transform of the normal and anisotropy textures as 2x3 matrices,
    // uv' = (dot(r0, (u, v, 1)), dot(r1, (u, v, 1))), rows in xyz; in w the cosine and
    // sine of the material's anisotropy rotation (KHR_materials_anisotropy) and the
    // normal texture's scale.
    vec4 normal_uv0;
    vec4 normal_uv1;
    vec4 aniso_uv0;
    vec3 aniso_uv1;
    // Material id in the low RASTER_MATERIAL_BITS, RASTER_* flags above (src/gpu.rs).
    uint packed;
} pc;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec4 v_tangent;
layout(location = 3) out vec4 v_uv;
// The draw's row of the per-draw table (its firstInstance, src/gbuffer/raster.rs).
layout(location = 4) flat out uint v_draw;

void main() {
    v_position = a_position;
    v_normal = a_normal;
    v_tangent = a_tangent;
    v_uv = a_uv;
    v_draw = uint(gl_InstanceIndex);
    gl_Position = pc.view_proj * vec4(a_position, 1.0);
}
