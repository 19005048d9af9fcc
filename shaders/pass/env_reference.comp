#version 450
#extension GL_GOOGLE_include_directive : require
// One batch of the converged reference: the MIS estimate's *sum* over a whole
// `samples`-point Hammersley set. Each batch is an independent replicate, its own
// Cranley-Patterson rotation seeded by the batch index (randomized quasi-Monte Carlo,
// L'Ecuyer & Lemieux 2002), so the spread of the batch means estimates the
// reference's own error. The host runs total_samples / samples batches and adds the
// batch sums in f64 (src/render.rs, render_reference_with_error), so the reference
// loses no precision to a long f32 accumulation.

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
    // The replicate's rotation: pixel_seed hashes the pixel, so offset it per batch
    // (frames are far smaller than 65,536 rows).
    uint replicate = pc.p.first_sample / max(pc.p.samples, 1u);
    ivec2 seed_px = ivec2(px.x, px.y + int(replicate) * 65536);
    vec3 sum = sum_mis_samples(s, m, seed_px, 0u, pc.p.samples, pc.p.samples);
    imageStore(out_radiance, px, vec4(occluded(sum, px), 1.0));
}
