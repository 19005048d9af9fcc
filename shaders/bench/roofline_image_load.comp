#version 450
// Storage-image load ceiling (src/bench/roofline.rs, Lookups::image_load): how many
// `imageLoad`s of an RGBA32F storage image per second this device does, in the pattern
// the shading passes read their G-buffer: each invocation of an 8x8 workgroup reads
// its own texel of an 8x8 block, so a workgroup reads a block per iteration. READS
// independent loads per invocation over a 1024x1024 image (16 MiB, a G-buffer
// attribute at the suite's size): each texel is read once per dispatch.
//
// The host fills the image with one value, so results[i] = READS * value proves every
// load was made.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };
layout(set = 0, binding = 1, rgba32f) uniform readonly image2D img;

layout(push_constant) uniform Push {
    uint count;
} pc;

const uint READS = 64u;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    // Invocation i: lane i % 64 of 8x8 tile i / 64 of a 128x128 grid.
    uint tile = i >> 6u;
    ivec2 px = ivec2((tile & 15u) * 8u + (i & 7u), (tile >> 4u) * 8u + ((i >> 3u) & 7u));
    vec4 sum = vec4(0.0);
    for (uint k = 0u; k < READS; k++) {
        sum += imageLoad(img, px + ivec2(int(k & 7u) * 128, int(k >> 3u) * 128));
    }
    results[i] = sum;
}
