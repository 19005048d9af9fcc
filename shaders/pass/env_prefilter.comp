#version 450
#extension GL_GOOGLE_include_directive : require
// One level of the GGX-prefiltered radiance chain of src/env/prefilter.rs: texel
// direction N is the split-sum lobe centre, with the usual N = V = R assumption
// (Karis 2013, "Real Shading in Unreal Engine 4"):
//   L(N) = sum_i L(l_i) (N.l_i) / sum_i (N.l_i),  h_i ~ D_GGX(h) (N.h), l_i = reflect(-N, h_i).
// Each sample reads the source map by filtered importance sampling (Colbert & Krivanek,
// GPU Gems 3 ch. 20; Filament's cmgen / Karis): at lod = 1/2 log2(Omega_s / Omega_p) + 1
// with Omega_s = 1 / (N pdf), pdf = D / 4 (N = V makes N.h = V.h), Omega_p the
// level-0 texel's solid angle, so a few hundred samples give no fireflies.
// alpha = 0 (level 0) is a plain resampling of the source at its matching mip level.
// A constant map stays constant: the result is a weighted mean of equal reads.

#include "../include/layout.glsl"
#include "../include/env.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 0) uniform texture2D src_tex;
layout(set = 0, binding = 1) uniform sampler src_smp;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D dst_level;

layout(push_constant) uniform Push { GpuPrefilterParams p; } pc;

vec3 src_radiance(vec3 dir, float lod) {
    return textureLod(sampler2D(src_tex, src_smp), env_direction_to_uv(dir), lod).rgb;
}

// Duff et al. 2017 orthonormal basis around n.
void basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= pc.p.dst_width || id.y >= pc.p.dst_height) {
        return;
    }
    vec2 uv = (vec2(id) + 0.5) / vec2(float(pc.p.dst_width), float(pc.p.dst_height));
    vec3 n = env_uv_to_direction(uv);
    float max_lod = float(pc.p.src_levels - 1u);
    float alpha = pc.p.alpha;
    if (alpha <= 0.0) {
        float lod = clamp(log2(float(pc.p.src_height) / float(pc.p.dst_height)), 0.0, max_lod);
        imageStore(dst_level, ivec2(id), vec4(src_radiance(n, lod), 1.0));
        return;
    }
    vec3 t;
    vec3 b;
    basis(n, t, b);
    float a2 = alpha * alpha;
    uint count = pc.p.samples;
    // Solid angle of a level-0 source texel at the equator, scaled by sin(theta) below.
    float omega_eq = (ENV_TWO_PI / float(pc.p.src_width)) * (ENV_PI / float(pc.p.src_height));
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (uint i = 0u; i < count; i++) {
        // Hammersley point (i + 1/2) / N, radical inverse of i.
        float u1 = (float(i) + 0.5) / float(count);
        float u2 = float(bitfieldReverse(i)) * 2.3283064365386963e-10;
        // GGX: cos^2(theta_h) = (1 - u) / (1 + (a^2 - 1) u).
        float c2 = (1.0 - u1) / (1.0 + (a2 - 1.0) * u1);
        float ch = sqrt(c2);
        float sh = sqrt(max(0.0, 1.0 - c2));
        float phi = ENV_TWO_PI * u2;
        vec3 h = normalize(sh * cos(phi) * t + sh * sin(phi) * b + ch * n);
        float vh = dot(n, h);
        vec3 l = 2.0 * vh * h - n;
        float nl = dot(n, l);
        if (nl <= 0.0) {
            continue;
        }
        float dd = c2 * (a2 - 1.0) + 1.0;
        float d = a2 / (ENV_PI * dd * dd);
        float pdf = 0.25 * d;
        float omega_s = 1.0 / (float(count) * pdf);
        float sin_t = sqrt(max(0.0, 1.0 - l.y * l.y));
        float omega_p = omega_eq * max(sin_t, 0.5 / float(pc.p.src_height));
        float lod = clamp(0.5 * log2(omega_s / omega_p) + 1.0, 0.0, max_lod);
        sum += src_radiance(l, lod) * nl;
        wsum += nl;
    }
    vec3 value = wsum > 0.0 ? sum / wsum : src_radiance(n, 0.0);
    imageStore(dst_level, ivec2(id), vec4(value, 1.0));
}
