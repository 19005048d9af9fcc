#version 450
#extension GL_GOOGLE_include_directive : require
// Importance-samples wi for a list of (wo, material, sequence index, seed) queries in the
// local frame: what `burnish brdf sample --device gpu` runs, and how the GLSL samplers
// are checked against their f64 references. Output per query: two vec4,
// (wi, pdf) and (weight, ok); a failed sample has pdf = 0, weight = 0, ok = 0.

// The factored BRDF's table (shaders/include/brdf.glsl).
#define FACTOR_BINDING 3
#include "../include/brdf.glsl"
#include "../include/sequence.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) readonly buffer Queries { GpuSampleQuery queries[]; };
layout(set = 0, binding = 1, std430) readonly buffer Materials { GpuMaterial materials[]; };
layout(set = 0, binding = 2, std430) buffer Results { vec4 results[]; };

layout(push_constant) uniform Push {
    uint count;
    uint material_count;
    // Sequence: SEQ_* kind, point count N, Cranley-Patterson rotation (0/1).
    uint seq_kind;
    uint seq_count;
    uint rotate;
    // 1: use the queries' explicit u instead of the sequence.
    uint explicit_u;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    GpuSampleQuery q = queries[i];
    // The CPU validates material ids; this clamp only keeps a bad id from faulting.
    GpuMaterial m = materials[min(q.material, pc.material_count - 1u)];
    vec2 u = pc.explicit_u != 0u
        ? q.u.xy
        : sequence_point(pc.seq_kind, pc.seq_count, pc.rotate != 0u, q.index, q.seed);
    BrdfSample s = brdf_sample(m, q.wo.xyz, u);
    results[2u * i] = vec4(s.wi, s.pdf);
    results[2u * i + 1u] = vec4(s.weight, s.ok ? 1.0 : 0.0);
}
