#ifndef BURNISH_INCLUDE_ENV_MIS_GLSL
#define BURNISH_INCLUDE_ENV_MIS_GLSL

// Multiple importance sampling of BRDF and environment (Veach & Guibas 1995): for
// each sequence index one BRDF sample and one environment sample (luminance x
// solid-angle tables, binding 9), each weighted by the balance heuristic
// w_a = p_a / (p_a + p_b) or the power heuristic w_a = p_a^2 / (p_a^2 + p_b^2)
// (GpuEnvParams.heuristic). This is what handles an environment that is dark except
// for a small sun: the environment samples find the sun, the BRDF samples the lobe.

#define ENV_SAMPLING_BINDING 9
#include "env_lighting.glsl"
#include "env_sampling.glsl"

// The level-0 radiance at uv (env_radiance without recomputing uv from a direction).
vec3 env_radiance_uv(vec2 uv) {
    return textureLod(sampler2D(env_tex, env_smp), uv, 0.0).rgb;
}

// The weight of a sample drawn with density a when the other technique has density b.
// Callers guarantee a > 0, so the quotient is finite.
float mis_weight(float a, float b) {
    // Parameters are not assigned to: new locals keep the function pure for every
    // compiler (see the note in docs/environment.md).
    float pa = pc.p.heuristic == 1u ? a * a : a;
    float pb = pc.p.heuristic == 1u ? b * b : b;
    return pa / (pa + pb);
}

// The sum over indices [first, first + n) of a `total`-point Hammersley set of the
// two-sample MIS estimate (divide by the number of indices). Sums are kept in two
// levels (groups of 64) so that a long batch loses no more precision than a short one.
vec3 sum_mis_samples(ShadingPoint s, GpuMaterial m, ivec2 px, uint first, uint n, uint total) {
    uint seed_brdf = pixel_seed(px);
    // A second rotation, so the two techniques do not read the same point.
    uint seed_env = pcg_hash(seed_brdf ^ 0x68BC21EBu);
    vec3 sum = vec3(0.0);
    vec3 group = vec3(0.0);
    // The two techniques in separate loops: each loop's body stays small.
    for (uint i = first; i < first + n; i++) {
        BrdfSample b = brdf_sample(m, s.wo, sequence_point(SEQ_HAMMERSLEY, total, true, i, seed_brdf));
        if (b.ok) {
            // One uv for the lookup and the pdf (each computed it before).
            vec2 uv = env_direction_to_uv(to_world(s.frame, b.wi));
            group += b.weight * env_radiance_uv(uv) * mis_weight(b.pdf, env_pdf_uv(uv));
        }
        if (((i - first) & 63u) == 63u) {
            sum += group;
            group = vec3(0.0);
        }
    }
    sum += group;
    group = vec3(0.0);
    for (uint i = first; i < first + n; i++) {
        EnvSample e = env_sample(sequence_point(SEQ_HAMMERSLEY, total, true, i, seed_env));
        vec3 wi = to_local(s.frame, e.direction);
        if (wi.z > 0.0 && e.pdf > 0.0) {
            vec3 f = brdf_eval(m, wi, s.wo);
            float w = mis_weight(e.pdf, brdf_pdf(m, s.wo, wi));
            // The alias path knows the texel's uv: no atan2 for the lookup. The bisection
            // keeps the direction lookup (mis stays bit-identical to before issue 16).
            vec3 l;
            if (ENV_SAMPLER == ENV_SAMPLER_ALIAS) {
                l = env_radiance_uv(e.uv);
            } else {
                l = env_radiance(e.direction, 0.0);
            }
            group += f * (wi.z * w / e.pdf) * l;
        }
        if (((i - first) & 63u) == 63u) {
            sum += group;
            group = vec3(0.0);
        }
    }
    return sum + group;
}

#endif // BURNISH_INCLUDE_ENV_MIS_GLSL
