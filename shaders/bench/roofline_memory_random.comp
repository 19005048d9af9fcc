#version 450
// Independent-read memory ceiling (src/bench/roofline.rs, Lookups::memory_random):
// storage-buffer reads per second at random places in a 2 MiB table (the size of a
// 1k map's sampling CDFs) when no address depends on an earlier read: the pattern of
// the alias-table draws, the pdf reads and the per-pixel material reads, whose
// addresses come from the sample's random numbers or the pixel. The dependent twin,
// roofline_memory.comp, is the bisection's pattern.
//
// The addresses are a hash of (invocation, k), so the loads of one invocation can be
// in flight together. The host fills the table with 1.0, so results[i].x = READS
// proves every read was made.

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
    uint idx = i * 2654435761u;
    float sum = 0.0;
    for (uint k = 0u; k < READS; k++) {
        // One LCG step per read: the next address depends on the previous address
        // (integer work, charged at the integer rate), never on a value read.
        idx = idx * 1664525u + 1013904223u;
        sum += table[(idx >> 8u) & pc.mask];
    }
    results[i] = vec4(sum, 0.0, 0.0, 0.0);
}
