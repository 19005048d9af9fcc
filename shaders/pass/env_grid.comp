#version 450
#extension GL_GOOGLE_include_directive : require
// Grid sampling: N fixed, stratified directions over the hemisphere, weighted by
// the BRDF. Cheap and noise-free, but it misses the directions that matter for sharp
// lobes and small bright sources.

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
    imageStore(out_radiance, px, vec4(occluded(grid_estimate(s, m, pc.p.samples), px), 1.0));
}
