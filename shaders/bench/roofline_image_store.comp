#version 450
// Storage-image store ceiling (src/bench/roofline.rs, Lookups::image_store): how many
// `imageStore`s to an RGBA32F storage image per second this device does, in the
// pattern the shading passes write their output: each invocation of an 8x8 workgroup
// writes its own texel of an 8x8 block. WRITES stores per invocation cover a
// 1024x1024 image (16 MiB) once.
//
// Texel (128 a + x, 128 b + y) gets (a + 8 b, x, y, 1): the host reads the image back
// and checks every texel, so every store is known to have been made.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D img;

layout(push_constant) uniform Push {
    uint count;
} pc;

const uint WRITES = 64u;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    uint tile = i >> 6u;
    ivec2 px = ivec2((tile & 15u) * 8u + (i & 7u), (tile >> 4u) * 8u + ((i >> 3u) & 7u));
    vec4 v = vec4(0.0, vec2(px), 1.0);
    for (uint k = 0u; k < WRITES; k++) {
        imageStore(img, px + ivec2(int(k & 7u) * 128, int(k >> 3u) * 128), v);
        v.x += 1.0;
    }
    results[i] = vec4(float(WRITES), 0.0, 0.0, 0.0);
}
