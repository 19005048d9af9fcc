#version 450
#extension GL_GOOGLE_include_directive : require
// The split strategy (docs/split.md, src/env/split.rs): the map's bright regions are
// lights (binding 11, their own sampling table at binding 9), the rest a residual
// (binding 7, its own mip chain). Per pixel, N = n_b + n_l samples
// (src/env/split.rs sample_counts): n_b BRDF samples read the residual by filtered
// importance sampling (Colbert & Krivanek, GPU Gems 3 ch. 20) and the lights at
// level 0; n_l light samples read the lights. The two techniques on the lights are
// combined by MIS with sample counts (Veach 1997 eq. 9.13: w_a = h(n_a p_a, n_b p_b)).
// Without lights (split_lights = 0) the pass is the fis estimator on the map.

#include "../include/env_mis.glsl"

layout(set = 0, binding = 11) uniform texture2D light_tex;

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// The light map's radiance from `dir`: bilinear at level 0, like the map's, so
// residual + light lookups add up to the original's.
vec3 light_radiance(vec3 dir) {
    return textureLod(sampler2D(light_tex, env_smp), env_direction_to_uv(dir), 0.0).rgb;
}

vec3 split_estimate(ShadingPoint s, GpuMaterial m, ivec2 px) {
    uint n_l = pc.p.light_samples;
    uint n_b = pc.p.samples - n_l;
    uint seed_brdf = pixel_seed(px);
    // A second rotation, so the two techniques do not read the same point.
    uint seed_light = pcg_hash(seed_brdf ^ 0x68BC21EBu);
    float aspect = fis_lobe_aspect(m);
    vec3 sum_b = vec3(0.0);
    for (uint i = 0u; i < n_b; i++) {
        BrdfSample b = brdf_sample(m, s.wo, sequence_point(SEQ_HAMMERSLEY, n_b, true, i, seed_brdf));
        if (!b.ok) {
            continue;
        }
        vec3 residual = fis_radiance(s.frame, s.wo, b.wi, b.pdf, n_b, aspect);
        vec3 dir = to_world(s.frame, b.wi);
        vec3 light = light_radiance(dir);
        float w = mis_weight(float(n_b) * b.pdf, float(n_l) * env_pdf(dir));
        sum_b += b.weight * (residual + w * light);
    }
    vec3 sum_l = vec3(0.0);
    for (uint i = 0u; i < n_l; i++) {
        EnvSample e = env_sample(sequence_point(SEQ_HAMMERSLEY, n_l, true, i, seed_light));
        vec3 wi = to_local(s.frame, e.direction);
        if (wi.z > 0.0 && e.pdf > 0.0) {
            vec3 f = brdf_eval(m, wi, s.wo);
            float w = mis_weight(float(n_l) * e.pdf, float(n_b) * brdf_pdf(m, s.wo, wi));
            sum_l += f * (wi.z * w / e.pdf) * light_radiance(e.direction);
        }
    }
    vec3 l = sum_b / float(n_b);
    return n_l > 0u ? l + sum_l / float(n_l) : l;
}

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
    vec3 l;
    if (pc.p.split_lights == 0u) {
        l = sum_brdf_samples(s, m, px, 0u, pc.p.samples, pc.p.samples, true) / float(pc.p.samples);
    } else {
        l = split_estimate(s, m, px);
    }
    imageStore(out_radiance, px, vec4(occluded(l, px), 1.0));
}
