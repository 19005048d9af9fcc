#version 450
#extension GL_GOOGLE_include_directive : require
// Monte Carlo: N BRDF-importance-sampled directions (a Hammersley set with a
// per-pixel Cranley-Patterson rotation), each read at mip level 0.

#include "../include/env_lighting.glsl"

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
    imageStore(out_radiance, px, vec4(occluded(sum_brdf_samples(s, m, px, 0u, pc.p.samples, pc.p.samples, false) / float(pc.p.samples), px), 1.0));
}
