#version 450
#extension GL_GOOGLE_include_directive : require
// Level 0 of burnish's environment map from a caller's equirectangular image (RGBA32F
// or RGBA16F, read through a sampled view, so either format takes one path). A texel
// with a NaN, infinite or negative channel becomes 0 as a whole, as EnvMap::from_texels
// replaces it when a file is loaded (src/env/mod.rs); alpha is 1, as the upload writes.

#include "../include/layout.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 0) uniform texture2D src_tex;
layout(set = 0, binding = 1) uniform sampler src_smp;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D dst_level;

layout(push_constant) uniform Push { GpuEnvBuild p; } pc;

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= pc.p.width || id.y >= pc.p.height) {
        return;
    }
    vec3 t = texelFetch(sampler2D(src_tex, src_smp), ivec2(id), 0).rgb;
    bool bad = any(isnan(t)) || any(isinf(t)) || any(lessThan(t, vec3(0.0)));
    imageStore(dst_level, ivec2(id), vec4(bad ? vec3(0.0) : t, 1.0));
}
