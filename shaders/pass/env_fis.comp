#version 450
#extension GL_GOOGLE_include_directive : require
// Filtered importance sampling (Colbert & Krivanek, GPU Gems 3 ch. 20): the mc
// samples, each read over its share of the lobe (fis_radiance): an isotropic mip
// footprint, or an anisotropic one following the lobe, with rotated or shared sample
// sets (FIS_VARIANT in ../include/env_lighting.glsl); a shared set of a
// view-independent sampler is read from the set pass/fis_set.comp wrote.

#include "../include/fis_set.glsl"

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
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    // The first test is on the specialization constants alone, so the variants
    // without the set, and those specialized to a kind the set never holds, are
    // counted (src/shader/ops.rs) without its branch.
    vec3 sum;
    if ((FIS_VARIANT & FIS_SET) == 0u || (BRDF_ONLY != BRDF_ALL && !FIS_SET_VIEW_INDEPENDENT(BRDF_ONLY))) {
        sum = sum_brdf_samples(s, m, px, 0u, pc.p.samples, pc.p.samples, true);
    } else if (fis_set_used(kind) && !pixel_material_varies(px)) {
        // The set holds the table's parameters (pass/fis_set.comp): a pixel with its
        // own generates its points, as the samplers outside the set do.
        sum = sum_set_samples(s, m, kind);
    } else {
        sum = sum_brdf_samples(s, m, px, 0u, pc.p.samples, pc.p.samples, true);
    }
    imageStore(out_radiance, px, vec4(occluded(sum / float(pc.p.samples), px), 1.0));
}
