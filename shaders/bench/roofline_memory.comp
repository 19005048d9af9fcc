#version 450
// Memory ceiling (src/bench/roofline.rs, Lookups::Memory): how many storage-buffer
// reads per second this device does when each address depends on the previous read,
// at random places in a table of 4 KiB (the host's MEMORY_CHAIN_TABLE_LEN: one row's
// CDF of a 1k map, the span a CDF bisection of env_sampling.glsl walks; until
// 2026-12-24 it was the whole 2 MiB buffer, which over-charged the bisections 2.6x).
//
// The host fills the table with 1.0, so results[i].x = READS proves every read was
// made; the read value enters the next address, so the reads cannot be reordered.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };
layout(set = 0, binding = 1, std430) readonly buffer Table { float table[]; };

layout(push_constant) uniform Push {
    uint mask; // table length - 1 (a power of two)
    uint count;
} pc;

const uint READS = 64u;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    uint idx = (i * 2654435761u) & pc.mask;
    float sum = 0.0;
    for (uint k = 0u; k < READS; k++) {
        float v = table[idx];
        sum += v;
        idx = (idx * 1664525u + 1013904223u + floatBitsToUint(v)) & pc.mask;
    }
    results[i] = vec4(sum, 0.0, 0.0, 0.0);
}
