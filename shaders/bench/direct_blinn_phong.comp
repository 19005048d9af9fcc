#version 450
#extension GL_GOOGLE_include_directive : require
// The benchmark's hand-written baseline (src/bench/plan.rs): direct lighting of a
// Blinn-Phong-only scene, written for that one BRDF. No specialization constants,
// no BRDF switch, no tiles: what a person would write who knew the scene. It keeps
// the shading passes' G-buffer rules (load_shading_point) so the two images agree.

#include "../include/shading.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 7, std430) readonly buffer Lights { GpuLight lights[]; };

layout(push_constant) uniform Push { GpuView view; } pc;

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(pc.view.width) || px.y >= int(pc.view.height)) {
        return;
    }
    ShadingPoint s = load_shading_point(px, pc.view.eye, pc.view.material_count);
    if (s.state != SHADE_OK) {
        imageStore(out_radiance, px, unshaded_value(s));
        return;
    }
    GpuMaterial m = materials[s.material];
    vec3 radiance = vec3(0.0);
    for (uint i = 0u; i < pc.view.light_count; i++) {
        GpuLight light = lights[i];
        vec3 wi_world;
        vec3 e;
        if (light.kind == 0u) {
            vec3 d = light.position.xyz - s.pos;
            float r2 = dot(d, d);
            if (r2 < 1.0e-12) {
                continue;
            }
            wi_world = d * inversesqrt(r2);
            e = light.color.rgb / r2;
        } else {
            wi_world = light.position.xyz;
            e = light.color.rgb;
        }
        vec3 wi = to_local(s.frame, wi_world);
        if (wi.z > 0.0 && s.wo.z > 0.0) {
            radiance += blinn_phong_eval(m, wi, s.wo) * e * wi.z;
        }
    }
    imageStore(out_radiance, px, vec4(radiance, 1.0));
}
