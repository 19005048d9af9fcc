#version 450
// Texture ceiling (src/bench/roofline.rs, Lookups::Texture): how many trilinear
// `textureLod` reads of an RGBA32F mip chain per second this device does, at the
// scattered coordinates and fractional levels the FIS pass reads (per-pixel rotated
// sample sets send neighbouring pixels to far-apart texels; N = 40 on a 1k map reads
// levels ~2-6). LOOKUPS independent reads per invocation, a constant trip count.
//
// The host binds a constant map, so every read returns the constant exactly (the
// weights of a lerp of equal values sum to it): results[i] = LOOKUPS * radiance
// proves every read was made.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };
layout(set = 0, binding = 1) uniform texture2D tex;
layout(set = 0, binding = 2) uniform sampler smp;

layout(push_constant) uniform Push {
    vec2 step;      // uv step between reads (irrational: a scattered sequence)
    float lod0;     // first level read
    float lod_step; // level step, over 4 levels
    uint count;
} pc;

const uint LOOKUPS = 64u;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    vec2 uv = fract(vec2(float(i) * 0.618034, float(i) * 0.7548777));
    vec4 sum = vec4(0.0);
    for (uint k = 0u; k < LOOKUPS; k++) {
        float lod = pc.lod0 + pc.lod_step * float(k & 3u);
        sum += textureLod(sampler2D(tex, smp), uv, lod);
        uv = fract(uv + pc.step);
    }
    results[i] = sum;
}
