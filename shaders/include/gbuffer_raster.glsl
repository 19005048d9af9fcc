#ifndef BURNISH_INCLUDE_GBUFFER_RASTER_GLSL
#define BURNISH_INCLUDE_GBUFFER_RASTER_GLSL

// Raster G-buffer pass, fragment stage (pass/gbuffer_raster.frag, and without the
// per-pixel attachments pass/gbuffer_raster_geometry.frag, which defines
// RASTER_GEOMETRY_ONLY): writes the G-buffer of src/gbuffer/mod.rs
// (position, normal, tangent with handedness, material id) for the nearest surface;
// the render pass clears to the background (zero vectors, BACKGROUND_ID). The normal
// texture and the anisotropy texture's direction are applied here, in the tangent
// frame of the vertex tangent (its w the bitangent sign, so mirrored UVs come out right).
// Two more attachments take the per-pixel BRDF parameters of glTF metallic-roughness
// materials (the optional G-buffer images pixel_base and pixel_mra, src/gbuffer/mod.rs),
// from the per-draw table's factors and the base colour, metallic-roughness,
// occlusion and anisotropy (B) textures.

#include "layout.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec4 v_uv;
layout(location = 4) flat in uint v_draw;

layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 normal_uv0;
    vec4 normal_uv1;
    vec4 aniso_uv0;
    vec3 aniso_uv1;
    uint packed;
} pc;

// Bindings and flag bits: RASTER_* in src/gpu.rs (layout.glsl).
layout(set = 0, binding = RASTER_NORMAL_TEXTURE_BINDING) uniform texture2D t_normal;
layout(set = 0, binding = RASTER_ANISOTROPY_TEXTURE_BINDING) uniform texture2D t_aniso;
layout(set = 0, binding = RASTER_SAMPLER_BINDING) uniform sampler s_texture;
layout(set = 0, binding = RASTER_BASE_COLOR_TEXTURE_BINDING) uniform texture2D t_base;
layout(set = 0, binding = RASTER_METALLIC_ROUGHNESS_TEXTURE_BINDING) uniform texture2D t_mr;
layout(set = 0, binding = RASTER_OCCLUSION_TEXTURE_BINDING) uniform texture2D t_occlusion;
layout(set = 0, binding = RASTER_DRAW_TABLE_BINDING) uniform texture2D t_draws;

layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_tangent;
layout(location = 3) out uint o_material;
#ifndef RASTER_GEOMETRY_ONLY
layout(location = 4) out vec4 o_pixel_base;
layout(location = 5) out vec4 o_pixel_mra;
#endif

// Texel i of this draw's row of the per-draw table (DrawRow in src/gbuffer/raster.rs).
vec4 draw_row(int i) {
    return texelFetch(sampler2D(t_draws, s_texture), ivec2(i, int(v_draw)), 0);
}

// KHR_texture_transform (offset, rotation, scale as one 2x3 matrix) of UV set 0 or 1.
vec2 texture_uv(vec3 r0, vec3 r1, uint second_set) {
    vec3 uv = vec3(second_set != 0u ? v_uv.zw : v_uv.xy, 1.0);
    return vec2(dot(r0, uv), dot(r1, uv));
}

void main() {
    vec3 n = normalize(v_normal);
    vec3 t = v_tangent.xyz;
    // glTF: w is the bitangent sign, bitangent = w * cross(n, t).
    float w = v_tangent.w < 0.0 ? -1.0 : 1.0;
    if (!gl_FrontFacing) {
        if ((pc.packed & RASTER_DOUBLE_SIDED) == 0u) {
            discard;
        }
        // glTF double-sided: the back face is lit with its normal reversed; t flips with
        // it so the bitangent w * cross(n, t) keeps its direction on the surface.
        n = -n;
        t = -t;
    }
    t = t - n * dot(n, t);
    if (dot(t, t) < 1.0e-12) {
        // No usable tangent (parallel to n or absent): any one in the tangent plane,
        // as the G-buffer's own fallback does; only anisotropic materials notice.
        t = cross(abs(n.y) < 0.999 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), n);
    }
    t = normalize(t);
    vec3 b = w * cross(n, t);
    if ((pc.packed & RASTER_NORMAL_MAP) != 0u) {
        // glTF 2.0 §3.9.3 normalTexture: n = normalize(TBN * ((2 tex - 1) * (scale, scale, 1))),
        // in the frame (t, b, n) above; back faces use the flipped frame.
        vec2 uv = texture_uv(pc.normal_uv0.xyz, pc.normal_uv1.xyz, pc.packed & RASTER_NORMAL_UV1);
        vec3 tn = texture(sampler2D(t_normal, s_texture), uv).xyz * 2.0 - 1.0;
        tn.xy *= pc.aniso_uv0.w;
        vec3 mapped = tn.x * t + tn.y * b + tn.z * n;
        if (dot(mapped, mapped) > 1.0e-12) {
            n = normalize(mapped);
            // The tangent frame follows the mapped normal (Gram-Schmidt), w unchanged.
            vec3 tp = t - n * dot(n, t);
            if (dot(tp, tp) > 1.0e-12) {
                t = normalize(tp);
            } else {
                t = normalize(cross(b, n) * w);
            }
            b = w * cross(n, t);
        }
    }
    // KHR_materials_anisotropy: the direction is (1, 0), or the anisotropy texture's
    // RG * 2 - 1, rotated by anisotropyRotation, in the tangent-bitangent plane.
    vec2 dir = vec2(1.0, 0.0);
    // The texture's B scales anisotropyStrength (1 without a texture).
    float strength_texel = 1.0;
    if ((pc.packed & RASTER_ANISOTROPY_MAP) != 0u) {
        vec2 uv = texture_uv(pc.aniso_uv0.xyz, pc.aniso_uv1, pc.packed & RASTER_ANISOTROPY_UV1);
        vec3 at = texture(sampler2D(t_aniso, s_texture), uv).xyz;
        strength_texel = at.z;
        vec2 d = at.xy * 2.0 - 1.0;
        // A zero direction has no orientation: keep the tangent's.
        dir = dot(d, d) > 1.0e-8 ? normalize(d) : dir;
    }
    float c = pc.normal_uv0.w;
    float s = pc.normal_uv1.w;
    vec2 rd = vec2(c * dir.x - s * dir.y, s * dir.x + c * dir.y);
    vec3 ta = rd.x * t + rd.y * b;
    o_position = vec4(v_position, 1.0);
    o_normal = vec4(n, 0.0);
    o_tangent = vec4(ta, w);
    o_material = pc.packed & ((1u << RASTER_MATERIAL_BITS) - 1u);
#ifndef RASTER_GEOMETRY_ONLY

    // glTF 2.0 §3.9.2 metallic-roughness: base colour = factor × texture (linear),
    // roughness = factor × G, metallic = factor × B; §3.9.4 occlusion = 1 + strength ×
    // (R − 1); KHR_materials_anisotropy: strength = anisotropyStrength × B.
    vec4 factors = draw_row(0);
    vec4 mra = draw_row(1);
    uint flags = uint(mra.w);
    vec3 base = factors.rgb;
    if ((flags & RASTER_ROW_BASE_MAP) != 0u) {
        vec2 uv = texture_uv(draw_row(2).xyz, draw_row(3).xyz, flags & RASTER_ROW_BASE_UV1);
        base *= texture(sampler2D(t_base, s_texture), uv).rgb;
    }
    float metallic = mra.x;
    float roughness = mra.y;
    if ((flags & RASTER_ROW_MR_MAP) != 0u) {
        vec2 uv = texture_uv(draw_row(4).xyz, draw_row(5).xyz, flags & RASTER_ROW_MR_UV1);
        vec3 mr = texture(sampler2D(t_mr, s_texture), uv).rgb;
        roughness *= mr.g;
        metallic *= mr.b;
    }
    float occlusion = 1.0;
    if ((flags & RASTER_ROW_OCCLUSION_MAP) != 0u) {
        vec2 uv = texture_uv(draw_row(6).xyz, draw_row(7).xyz, flags & RASTER_ROW_OCCLUSION_UV1);
        occlusion = 1.0 + factors.w * (texture(sampler2D(t_occlusion, s_texture), uv).r - 1.0);
    }
    bool per_pixel = (flags & RASTER_ROW_METALLIC_ROUGHNESS) != 0u;
    o_pixel_base = vec4(base, occlusion);
    o_pixel_mra = vec4(metallic, roughness, mra.z * strength_texel, per_pixel ? 1.0 : 0.0);

#endif
}

#endif // BURNISH_INCLUDE_GBUFFER_RASTER_GLSL
