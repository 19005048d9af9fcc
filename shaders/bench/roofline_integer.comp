#version 450
// Integer ceiling (src/bench/roofline.rs, Lookups::integer): how many 32-bit integer
// operations per second this device does, in the mix the passes make (the PCG hash of
// the alias sampler and the per-pixel rotations, the Hammersley radical inverse's
// shifts and masks, index arithmetic): two independent uvec4 chains, each iteration
// one PCG-RXS-M-XS step per component (multiplies, adds, variable and constant shifts,
// xors), ITERATIONS iterations. The shifts and xors between the multiplies keep the
// compiler from folding a chain's steps together.
//
// The host recomputes both chains exactly (u32 wrapping arithmetic) and compares, so
// a skipped or folded step would show.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };

layout(push_constant) uniform Push {
    uint seed;
    uint count;
} pc;

const uint ITERATIONS = 64u;

uvec4 pcg(uvec4 v) {
    uvec4 state = v * 747796405u + 2891336453u;
    uvec4 word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    uvec4 x = uvec4(i, i + 1u, i + 2u, i + 3u) ^ pc.seed;
    uvec4 y = uvec4(i) * uvec4(3u, 5u, 7u, 11u) + pc.seed;
    for (uint k = 0u; k < ITERATIONS; k++) {
        x = pcg(x);
        y = pcg(y ^ k);
    }
    // 24 bits of each component (exact in f32), so the check is bit for bit.
    results[i] = vec4((x ^ y) >> 8u);
}
