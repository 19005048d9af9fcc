#version 450
#extension GL_GOOGLE_include_directive : require
// The shared FIS sample set of every material this dispatch's variant shades
// (../include/fis_set.glsl): invocation (i, material) writes entry i of that
// material's N, once per frame, before env_fis.comp reads them. Bindings and push
// constants are env_fis.comp's.

#define FIS_SET_WRITER
#include "../include/fis_set.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint id = gl_GlobalInvocationID.y;
    if (i >= pc.p.samples || id >= pc.p.material_count || !fis_set_fits()) {
        return;
    }
    GpuMaterial m = materials[id];
    uint kind = BRDF_ONLY == BRDF_ALL ? m.kind : BRDF_ONLY;
    // Another variant's material, or one whose points the pixels generate.
    if (m.kind != kind || !fis_set_view_independent(kind)) {
        return;
    }
    // The point sum_brdf_samples draws for sample i of a shared set.
    vec2 u = sequence_point(SEQ_HAMMERSLEY, pc.p.samples, true, i, pcg_hash(pc.p.seed));
    fis_set[id * pc.p.samples + i] = fis_set_entry(m, kind, u);
}
