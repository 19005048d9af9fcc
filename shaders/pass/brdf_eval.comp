#version 450
#extension GL_GOOGLE_include_directive : require
// Tabulates f(wi, wo) and the sampling pdf(wo, wi) for a list of (wi, wo, material)
// queries in the local frame: what `burnish brdf eval --device gpu` runs, and how the
// GLSL BRDFs are checked against their f64 references. Output: vec4(f.rgb, pdf).

// The factored BRDF's table (shaders/include/brdf.glsl).
#define FACTOR_BINDING 3
#include "../include/brdf.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) readonly buffer Queries { GpuEvalQuery queries[]; };
layout(set = 0, binding = 1, std430) readonly buffer Materials { GpuMaterial materials[]; };
layout(set = 0, binding = 2, std430) buffer Results { vec4 results[]; };

layout(push_constant) uniform Push {
    uint count;
    uint material_count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    GpuEvalQuery q = queries[i];
    // The CPU validates material ids; this clamp only keeps a bad id from faulting.
    GpuMaterial m = materials[min(q.material, pc.material_count - 1u)];
    results[i] = vec4(brdf_eval(m, q.wi.xyz, q.wo.xyz), brdf_pdf(m, q.wo.xyz, q.wi.xyz));
}
