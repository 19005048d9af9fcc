#version 450
#extension GL_GOOGLE_include_directive : require
// One mip level of an equirectangular environment map from the previous one (Rust
// reference: MipLevel::downsample in src/env/mod.rs). Destination texel (i, j) is the
// solid-angle-weighted mean of the source region its footprint covers: for even sizes
// the 2x2 box under it, weighted by each source row's solid angle (a plain average
// would over-weight the rows near the poles, which cover less of the sphere); for odd
// sizes the footprint cuts source texels and each gets its covered fraction. The result
// is clamped to the range of the texels averaged, so a constant map stays exactly
// constant (f32 rounding of the weighted sum could otherwise drift it by an ulp or so).

#include "../include/layout.glsl"
#include "../include/env.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba32f) uniform readonly image2D src_level;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D dst_level;

layout(push_constant) uniform Push { GpuEnvDownsample p; } pc;

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= pc.p.dst_width || id.y >= pc.p.dst_height) {
        return;
    }
    uint sw = pc.p.src_width;
    uint sh = pc.p.src_height;
    uint dw = pc.p.dst_width;
    uint dh = pc.p.dst_height;
    // Footprints in integer units of 1/dw source texels (x) and 1/dh source rows (y):
    // destination texel i covers [i sw, (i + 1) sw), source texel x covers
    // [x dw, (x + 1) dw). Overlaps are then exact integers; float footprint edges would
    // make the small fractional weights of odd sizes inexact, an error amplified by the
    // contrast of the texels they weight (1e-5 relative for a 1e6:1 map).
    uint fx0 = id.x * sw;
    uint fx1 = fx0 + sw;
    uint fy0 = id.y * sh;
    uint fy1 = fy0 + sh;
    // One unit of the y overlap in radians of polar angle.
    float unit_theta = ENV_PI / (float(sh) * float(dh));
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    vec3 lo = vec3(3.4028235e38);
    vec3 hi = vec3(0.0);
    for (uint y = fy0 / dh; y * dh < fy1 && y < sh; y++) {
        uint a = max(fy0, y * dh);
        uint b = min(fy1, (y + 1u) * dh);
        // cos(theta_a) - cos(theta_b) from the exact integer band, as in env_cos_difference.
        // The mid angle is measured from the nearer pole (sin(pi - x) = sin(x)): sin of an
        // argument near pi has lost its relative precision in f32.
        uint ab = min(a + b, 2u * sh * dh - a - b);
        float wy = 2.0 * sin(0.5 * unit_theta * float(ab)) * sin(0.5 * unit_theta * float(b - a));
        for (uint x = fx0 / dw; x * dw < fx1 && x < sw; x++) {
            float wx = float(min(fx1, (x + 1u) * dw) - max(fx0, x * dw));
            float w = wx * wy;
            if (w <= 0.0) {
                continue;
            }
            vec3 t = imageLoad(src_level, ivec2(int(x), int(y))).rgb;
            sum += w * t;
            wsum += w;
            lo = min(lo, t);
            hi = max(hi, t);
        }
    }
    imageStore(dst_level, ivec2(id), vec4(clamp(sum / wsum, lo, hi), 1.0));
}
