#version 450
#extension GL_GOOGLE_include_directive : require
// Test pass (tests/env_gpu.rs): evaluates the environment-map GLSL functions for a list
// of queries so they can be compared with the Rust mirrors in src/env/. Not a PASSES
// entry (no committed SPIR-V); compiled at test time.
//
// Query i: queries[2i] = (u.x, u.y, uv.x, uv.y), queries[2i + 1] = (d.xyz, row).
// Result i: results[4i] = env_sample(u) as (direction, pdf);
//           results[4i + 1] = (env_pdf(d), env_direction_to_uv(d), env_texel_solid_angle(row));
//           results[4i + 2] = (env_uv_to_direction(uv), 0);
//           results[4i + 3] = (env_sample(u).uv, 0, 0).
// ENV_SAMPLER (specialization constant) picks the sampler under test.

#define ENV_SAMPLING_BINDING 0
#include "../include/env_sampling.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 1, std430) readonly buffer Queries { vec4 queries[]; };
layout(set = 0, binding = 2, std430) buffer Results { vec4 results[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(queries.length()) / 2u) {
        return;
    }
    vec4 q0 = queries[2u * i];
    vec4 q1 = queries[2u * i + 1u];
    EnvSample smp = env_sample(q0.xy);
    results[4u * i] = vec4(smp.direction, smp.pdf);
    vec2 uv = env_direction_to_uv(q1.xyz);
    float omega = env_texel_solid_angle(uint(q1.w), env_header.width, env_header.height);
    results[4u * i + 1u] = vec4(env_pdf(q1.xyz), uv, omega);
    results[4u * i + 2u] = vec4(env_uv_to_direction(q0.zw), 0.0);
    results[4u * i + 3u] = vec4(smp.uv, 0.0, 0.0);
}
