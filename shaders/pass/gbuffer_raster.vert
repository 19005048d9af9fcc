#version 450
// Raster G-buffer pass, vertex stage: world-space vertices (the loader applies each
// node's transform on the host) projected by the camera's view-projection matrix.
// The push block is shared with gbuffer_raster.frag and mirrored by
// `RasterPush` in src/gbuffer/raster.rs.

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_tangent;

layout(push_constant) uniform Push {
    mat4 view_proj;
    // xy: cos and sin of the material's anisotropy rotation (KHR_materials_anisotropy).
    vec4 rotation;
    uint material;
    // 1: back faces are drawn with flipped normals; 0: back faces are discarded.
    uint double_sided;
    uint pad0;
    uint pad1;
} pc;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec4 v_tangent;

void main() {
    v_position = a_position;
    v_normal = a_normal;
    v_tangent = a_tangent;
    gl_Position = pc.view_proj * vec4(a_position, 1.0);
}
