#version 450
#extension GL_GOOGLE_include_directive : require
// Multiple importance sampling: N BRDF samples and N environment samples, combined by
// the balance or power heuristic (see env_mis.glsl).

// ENV_SAMPLER (env_sampling.glsl): mis bisects the CDFs, mis_alias specializes it
// to the alias tables.
#include "../include/env_mis.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

void main() {
    ivec2 px = shading_pixel(pc.p.width, pc.p.height, pc.p.material_count);
    if (px.x < 0) {
        return;
    }
    ShadingPoint s = load_shading_point(px, pc.p.eye, pc.p.material_count);
    if (s.state != SHADE_OK) {
        imageStore(out_radiance, px, unshaded_value(s));
        return;
    }
    GpuMaterial m = pixel_material(s, px);
    vec3 l = sum_mis_samples(s, m, px, 0u, pc.p.samples, pc.p.samples) / float(pc.p.samples);
    imageStore(out_radiance, px, vec4(occluded(l, px), 1.0));
}
