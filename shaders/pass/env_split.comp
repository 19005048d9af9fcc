#version 450
#extension GL_GOOGLE_include_directive : require
// The split strategy (docs/split.md, src/env/split.rs): the map's bright regions are
// lights (binding 11, their own sampling table at binding 9), the rest a residual
// (binding 7, its own mip chain). Per pixel, N = n_b + n_l samples
// (src/env/split.rs sample_counts): n_b BRDF samples read the residual by filtered
// importance sampling (Colbert & Krivanek, GPU Gems 3 ch. 20) and the lights at
// level 0; n_l light samples read the lights. The two techniques on the lights are
// combined by MIS with sample counts (Veach 1997 eq. 9.13: w_a = h(n_a p_a, n_b p_b)).
// split_lights selects the light technique: 2 per-pixel product sampling of the lights'
// blocks (shaders/include/split_lights.glsl), 1 the light map's own table (the
// `split_table` strategy: the same for every pixel). Without lights (split_lights = 0)
// the pass is the fis estimator on the map.

#include "../include/env_mis.glsl"

layout(set = 0, binding = 11) uniform texture2D light_tex;

#include "../include/split_lights.glsl"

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

// The estimator with per-pixel product sampling of the lights (split_lights = 2). Its
// MIS weights use, for both techniques, p~(x) = the lights' bilinear density at x times
// ((1 - eps) f cos(x) / Q + eps): the weights sum to one at every x, so the estimator is
// unbiased whatever p~ is (Veach 1997 sec. 9.2), and p~ follows the true density.
vec3 split_product_estimate(ShadingPoint s, GpuMaterial m, ivec2 px) {
    uint n_l = pc.p.light_samples;
    uint n_b = pc.p.samples - n_l;
    uint w = env_header.width;
    uint h = env_header.height;
    uint seed_brdf = pixel_seed(px);
    uint seed_light = pcg_hash(seed_brdf ^ 0x68BC21EBu);
    uint cb = split_cells_base();
    // The cells' count, also in the table, pushed so the op counter sees the loop's
    // trip count (RunValues in src/shader/ops.rs).
    uint count = min(pc.p.split_cells, SPLIT_MAX_CELLS);
    uint block = uint(env_table[cb + 1u]);
    float inv_total = env_table[cb + 2u];
    // The pixel's weights P_B f_B of the blocks, and their sum Q.
    float wt[SPLIT_MAX_CELLS];
    float q = 0.0;
    for (uint k = 0u; k < count; k++) {
        uint c = cb + 3u + 4u * k;
        float f = split_lobe_weight(s, m, split_block_centre(uint(env_table[c]), uint(env_table[c + 1u]), block));
        wt[k] = env_table[c + 2u] * f;
        q += wt[k];
    }
    float aspect = fis_lobe_aspect(m);
    vec3 sum_b = vec3(0.0);
    for (uint i = 0u; i < n_b; i++) {
        BrdfSample b = brdf_sample(m, s.wo, sequence_point(SEQ_HAMMERSLEY, n_b, true, i, seed_brdf));
        if (!b.ok) {
            continue;
        }
        vec3 dir = to_world(s.frame, b.wi);
        vec3 l = fis_radiance(s.frame, s.wo, b.wi, b.pdf, n_b, aspect);
        vec3 light = light_radiance(dir);
        float lum = dot(light, vec3(0.2126, 0.7152, 0.0722));
        if (lum > 0.0) {
            float g = q > 0.0 ? (1.0 - SPLIT_DEFENSIVE) * split_lobe_weight(s, m, dir) / q + SPLIT_DEFENSIVE : 1.0;
            float lp = split_density(g, lum, inv_total, env_direction_to_uv(dir).y);
            l += mis_weight(float(n_b) * b.pdf, float(n_l) * lp) * light;
        } else {
            l += light;
        }
        sum_b += b.weight * l;
    }
    vec3 sum_l = vec3(0.0);
    // The stratified variable (i + xi) / n_l walks the blocks' cumulative p_B once.
    float xi = seq_to_unit(pcg_hash(seed_light ^ 0x2C1B3C6Du) >> 8u);
    uint k = 0u;
    float acc = 0.0;
    float pk = 0.0;
    if (count > 0u) {
        pk = q > 0.0 ? (1.0 - SPLIT_DEFENSIVE) * wt[0] / q + SPLIT_DEFENSIVE * env_table[cb + 5u] : env_table[cb + 5u];
    }
    for (uint i = 0u; i < n_l; i++) {
        // Nothing to draw from without cells (tested apart from the bound, so the op
        // counter sees the loop's trip count: RunValues in src/shader/ops.rs).
        if (count == 0u) {
            break;
        }
        float u = (float(i) + xi) / float(n_l);
        while (k + 1u < count && acc + pk <= u) {
            acc += pk;
            k++;
            float pb = env_table[cb + 5u + 4u * k];
            pk = q > 0.0 ? (1.0 - SPLIT_DEFENSIVE) * wt[k] / q + SPLIT_DEFENSIVE * pb : pb;
        }
        uint c = cb + 3u + 4u * k;
        uint bx = uint(env_table[c]);
        uint by = uint(env_table[c + 1u]);
        float pb = env_table[c + 2u];
        uint off = cb + uint(env_table[c + 3u]);
        // The remainder, as a share of the block's mass P_B, walks its patches.
        float r = clamp((u - acc) / pk, 0.0, 1.0) * pb;
        uint pi = bx * block;
        uint pj = by * block;
        float pm = 0.0;
        bool found = false;
        // Constant trip counts (SPLIT_MAX_BLOCK): unrolled, so they do not count
        // against llvmpipe's 65,535 loop iterations per invocation (see env_search).
        for (uint j = 0u; j < SPLIT_MAX_BLOCK; j++) {
            for (uint i2 = 0u; i2 < SPLIT_MAX_BLOCK; i2++) {
                float mass = 0.0;
                if (!found && j < block && i2 < block) {
                    mass = env_table[off + j * block + i2];
                }
                if (mass > 0.0) {
                    pi = bx * block + i2;
                    pj = by * block + j;
                    pm = mass;
                    if (r < mass) {
                        found = true;
                    } else {
                        r -= mass;
                    }
                }
            }
        }
        float t = pm > 0.0 ? clamp(r / pm, 0.0, 1.0) : 0.5;
        float a = split_texel_luminance(pi, pj);
        float bb = split_texel_luminance(pi + 1u, pj);
        float cc = split_texel_luminance(pi, pj + 1u);
        float d = split_texel_luminance(pi + 1u, pj + 1u);
        float sv = split_sample_linear(t, a + bb, cc + d);
        float u2 = sequence_point(SEQ_HAMMERSLEY, n_l, true, i, seed_light).y;
        float su = split_sample_linear(u2, a * (1.0 - sv) + cc * sv, bb * (1.0 - sv) + d * sv);
        float bil = mix(mix(a, bb, su), mix(cc, d, su), sv);
        vec2 uv = vec2((float(pi) + 0.5 + su) / float(w), (float(pj) + 0.5 + sv) / float(h));
        vec3 dir = env_uv_to_direction(uv);
        float pdf = split_density(pk / pb, bil, inv_total, uv.y);
        vec3 wi = to_local(s.frame, dir);
        if (wi.z > 0.0 && pdf > 0.0) {
            vec3 f = brdf_eval(m, wi, s.wo);
            vec3 light = light_radiance(dir);
            float lum = dot(light, vec3(0.2126, 0.7152, 0.0722));
            float g = q > 0.0 ? (1.0 - SPLIT_DEFENSIVE) * (f.x + f.y + f.z) * (wi.z / 3.0) / q + SPLIT_DEFENSIVE : 1.0;
            float lp = split_density(g, lum, inv_total, uv.y);
            // lp = 0 only where the lookup is 0 (then so is the term; 0/0 avoided).
            float wgt = lp > 0.0 ? mis_weight(float(n_l) * lp, float(n_b) * brdf_pdf(m, s.wo, wi)) : 0.0;
            sum_l += f * (wi.z * wgt / pdf) * light;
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
    } else if (pc.p.split_lights == 2u) {
        l = split_product_estimate(s, m, px);
    } else {
        l = split_estimate(s, m, px);
    }
    imageStore(out_radiance, px, vec4(occluded(l, px), 1.0));
}
