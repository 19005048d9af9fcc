#version 450
#extension GL_GOOGLE_include_directive : require
// One batch of the converged reference: the MIS estimate's *sum* over sequence
// indices [first_sample, first_sample + samples) of a total_samples-point set. The
// host runs total_samples / samples batches and adds the batch sums in f64
// (src/pass/environment.rs), so the reference loses no precision to a long f32
// accumulation.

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
    GpuMaterial m = materials[s.material];
    vec3 sum = sum_mis_samples(s, m, px, pc.p.first_sample, pc.p.samples, pc.p.total_samples);
    imageStore(out_radiance, px, vec4(sum, 1.0));
}
