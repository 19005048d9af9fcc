#ifndef BURNISH_INCLUDE_SHADING_GLSL
#define BURNISH_INCLUDE_SHADING_GLSL

// What every shading pass shares: the G-buffer (bindings 0-3), the output radiance
// image (4), the material table (5), the tile lists of the per-tile binning (6), the
// G-buffer's optional per-pixel material images (12, 13), the choice of the pixel an
// invocation shades, and the per-pixel setup that turns a G-buffer texel into a
// shading point, applying the invalid-pixel rules of src/gbuffer/mod.rs in one place.

#include "gbuffer.glsl"
#include "frame.glsl"
#include "brdf.glsl"

layout(set = 0, binding = 4, rgba32f) uniform image2D out_radiance;
layout(set = 0, binding = 5, std430) readonly buffer Materials { GpuMaterial materials[]; };

// The tile buffer (layout: src/pass/tiles.rs): per bin an indirect-dispatch header,
// then one BRDF-kind mask per tile, then per bin its list of tiles (x | y << 16).
// Only the classification passes write it.
#ifdef BURNISH_TILES_WRITABLE
layout(set = 0, binding = 6, std430) buffer Tiles { uint tile_words[]; };
#else
layout(set = 0, binding = 6, std430) readonly buffer Tiles { uint tile_words[]; };
#endif

uint tile_count(uint width, uint height) {
    return ((width + TILE_SIZE - 1u) / TILE_SIZE) * ((height + TILE_SIZE - 1u) / TILE_SIZE);
}

// Word index of entry 0 of a bin's tile list.
uint tile_list_start(uint bin, uint tiles) {
    return TILE_HEADER_WORDS + tiles + bin * tiles;
}

// Shown where the G-buffer names a material the table does not have: loud on
// purpose, and finite, so the mistake is visible rather than a GPU fault.
const vec3 MATERIAL_ERROR_COLOR = vec3(1.0, 0.0, 1.0);
const float FLT_MAX = 3.4028235e38;

const uint SHADE_OK = 0u;
const uint SHADE_BACKGROUND = 1u;
// Non-finite position, normal or tangent, or a zero-length normal or tangent: radiance 0.
const uint SHADE_INVALID = 2u;
// A material id outside the table: MATERIAL_ERROR_COLOR.
const uint SHADE_BAD_MATERIAL = 3u;

struct ShadingPoint {
    uint state;
    vec3 pos;
    Frame frame;
    // Direction to the viewer, local frame.
    vec3 wo;
    uint material;
};

bool finite3(vec3 v) {
    // Ordered comparisons are false for NaN, and |inf| > FLT_MAX.
    return all(lessThanEqual(abs(v), vec3(FLT_MAX)));
}

// Specialization constant (naga override): 0 builds the shading frame from the normal
// alone and never reads the tangent, for a variant whose materials are all isotropic
// (src/brdf, Material::is_isotropic); an invalid tangent then does not invalidate the
// pixel, since nothing depends on it. 1 (the default) uses the G-buffer's tangent.
layout(constant_id = TANGENT_FRAME_CONSTANT_ID) const uint TANGENT_FRAME = 1u;

// Specialization constant (naga override): 1 runs a variant specialized to one BRDF
// over its kind's tile list, 0 over the whole image (src/shader/mod.rs, TILED_CONSTANT_ID).
layout(constant_id = TILED_CONSTANT_ID) const uint TILED = 0u;

// Specialization constant (naga override; its id is generated from src/shader/mod.rs
// PER_PIXEL_CONSTANT_ID): 1 reads the G-buffer's per-pixel material images where a
// pixel is marked for them (pixel_material, occluded); 0 (the default) uses the
// material table alone and never reads them.
layout(constant_id = PER_PIXEL_MATERIAL_CONSTANT_ID) const uint PER_PIXEL_MATERIAL = 0u;

// The optional per-pixel images (src/gbuffer/mod.rs, PixelMaterial; 1x1 placeholders
// when the frame has none): linear base colour rgb and occlusion; metallic,
// roughness, anisotropy strength and a = 1 where the pixel's material is glTF
// metallic-roughness (0: its table entry applies).
layout(set = 0, binding = PIXEL_BASE_BINDING, rgba16f) uniform readonly image2D g_pixel_base;
layout(set = 0, binding = PIXEL_MRA_BINDING, rgba16f) uniform readonly image2D g_pixel_mra;

// Whether pixel px takes its parameters from the per-pixel images.
bool pixel_material_varies(ivec2 px) {
    if (PER_PIXEL_MATERIAL == 0u) {
        return false;
    }
    return imageLoad(g_pixel_mra, px).a > 0.5;
}

// Table entry m with, where pixel px is marked, its per-pixel parameters (pixel_material).
GpuMaterial with_pixel_parameters(GpuMaterial m, ivec2 px) {
    // The test is on the specialization constant alone, so the variant without the
    // images is counted (src/shader/ops.rs) and compiled without this branch.
    if (PER_PIXEL_MATERIAL != 0u) {
        vec4 mra = imageLoad(g_pixel_mra, px);
        if (mra.a > 0.5) {
            vec3 base = imageLoad(g_pixel_base, px).rgb;
            float alpha = max(mra.y * mra.y, 1.0e-3);
            m.diffuse.rgb = base * (1.0 - mra.x);
            m.specular.rgb = mix(vec3(0.04), base, mra.x);
            m.alpha_x = mix(alpha, 1.0, mra.z * mra.z);
            m.alpha_y = alpha;
        }
    }
    return m;
}

// The material of shading point s at pixel px: its table entry, with, where the pixel
// is marked, the per-pixel parameters mapped as the loader maps a material's factors
// (src/scene/gltf.rs metallic_roughness): glTF 2.0 appendix B, f0 = mix(0.04, base,
// metallic), kd = base (1 - metallic); KHR_materials_anisotropy, alpha = roughness^2
// (at least 1e-3), alpha_x = mix(alpha, 1, strength^2), alpha_y = alpha.
GpuMaterial pixel_material(ShadingPoint s, ivec2 px) {
    return with_pixel_parameters(materials[s.material], px);
}

// Table reads llvmpipe can broadcast. llvmpipe (Mesa 22.3, emit_load_mem) loads a
// buffer value once per SIMD group and broadcasts it only where its index is uniform by
// construction (a constant, a push constant) and no lane can be inactive, i.e. outside
// all control flow; anywhere else (a pixel's material id, a loop's index) it loads
// each component lane by lane, a branch per lane (docs/roofline.md). So a pass reads
// material 0 (the table holds at least MIN_TABLE_ENTRIES, src/gpu.rs) at the top of
// main() with preload_material0 and takes a pixel's material from
// pixel_material_preloaded: a one-material frame never reads the table lane by lane.
GpuMaterial preload_material0() {
    return materials[0];
}

// pixel_material of material id (< material_count) at pixel px, m0 = materials[0] as
// read by preload_material0.
GpuMaterial pixel_material_preloaded(uint id, ivec2 px, GpuMaterial m0) {
    // An if, not ?: (glslang types a buffer struct and a local one differently there).
    GpuMaterial m;
    if (id == 0u) {
        m = m0;
    } else {
        m = materials[id];
    }
    return with_pixel_parameters(m, px);
}

// Environment (indirect) radiance l at pixel px times the pixel's occlusion (glTF 2.0
// occlusionTexture: it applies to indirect light only, so the direct pass does not
// call this). l unchanged without per-pixel parameters.
vec3 occluded(vec3 l, ivec2 px) {
    if (PER_PIXEL_MATERIAL != 0u) {
        if (imageLoad(g_pixel_mra, px).a > 0.5) {
            l *= imageLoad(g_pixel_base, px).a;
        }
    }
    return l;
}

// The pixel this invocation shades, or ivec2(-1) if it has none.
//
// Untiled (TILED == 0), the pass covers the image, one invocation per pixel, and
// shades or writes every pixel but those of a BRDF kind other than BRDF_ONLY (the
// uber variant has none; a variant specialized to one BRDF runs untiled only for a
// material table of that one kind). Tiled, a variant specialized to one BRDF runs one
// 8x8 workgroup per tile of its kind's list (indirect dispatch, src/pass/tiles.rs,
// TILE_GROUPS_X workgroups per row) and shades only the pixels whose material has
// that kind: the classification pass has already written background and
// unknown-material pixels, and a mixed tile is in the list of every kind it holds, so
// each pixel is written by exactly one dispatch. The material id is looked at alone first, so a pixel of another kind costs one load.
// With want_id, id is the pixel's material id, loaded once for a caller that needs it
// (shading_point_of); else it is loaded only to classify (one-BRDF variants). Where
// the invocation has no pixel, id is BACKGROUND_ID or the id that ruled the pixel out.
ivec2 shading_pixel_and_id(uint width, uint height, uint material_count, bool want_id, out uint id) {
    ivec2 px;
    id = BACKGROUND_ID;
    if (TILED == 0u) {
        px = ivec2(gl_GlobalInvocationID.xy);
    } else {
        // Row-major over the dispatch's TILE_GROUPS_X-wide rows; the last row's
        // workgroups past the list's end have no tile.
        uint index = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
        if (index >= tile_words[4u * BRDF_ONLY + 3u]) {
            return ivec2(-1);
        }
        uint entry = tile_words[tile_list_start(BRDF_ONLY, tile_count(width, height)) + index];
        px = ivec2(int(entry & 0xFFFFu), int(entry >> 16u)) * int(TILE_SIZE) + ivec2(gl_LocalInvocationID.xy);
    }
    if (px.x >= int(width) || px.y >= int(height)) {
        return ivec2(-1);
    }
    if (BRDF_ONLY != BRDF_ALL || want_id) {
        id = imageLoad(g_material, px).x;
    }
    if (BRDF_ONLY != BRDF_ALL) {
        bool unshaded = id == BACKGROUND_ID || id >= material_count;
        if (unshaded ? TILED != 0u : materials[id].kind != BRDF_ONLY) {
            return ivec2(-1);
        }
    }
    return px;
}

// shading_pixel_and_id without the id (a pass that loads it again in load_shading_point).
ivec2 shading_pixel(uint width, uint height, uint material_count) {
    uint id;
    return shading_pixel_and_id(width, height, material_count, false, id);
}

// eye: GpuView.eye (w = 1: camera position; w = 0: unit direction to the viewer);
// material: the pixel's material id (as shading_pixel_and_id loaded it).
ShadingPoint shading_point_of(ivec2 px, uint material, vec4 eye, uint material_count) {
    ShadingPoint s;
    s.material = material;
    s.pos = vec3(0.0);
    s.wo = vec3(0.0, 0.0, 1.0);
    s.frame = make_frame(vec3(0.0, 0.0, 1.0), vec4(1.0, 0.0, 0.0, 1.0));
    if (s.material == BACKGROUND_ID) {
        s.state = SHADE_BACKGROUND;
        return s;
    }
    if (s.material >= material_count) {
        s.state = SHADE_BAD_MATERIAL;
        return s;
    }
    s.pos = imageLoad(g_position, px).xyz;
    if (TANGENT_FRAME != 0u) {
        s.frame = make_frame(imageLoad(g_normal, px).xyz, imageLoad(g_tangent, px));
    } else {
        s.frame = make_frame_from_normal(imageLoad(g_normal, px).xyz);
    }
    if (!s.frame.valid || !finite3(s.pos)) {
        s.state = SHADE_INVALID;
        return s;
    }
    vec3 wo_world = eye.w > 0.5 ? normalize(eye.xyz - s.pos) : eye.xyz;
    s.wo = to_local(s.frame, wo_world);
    s.state = SHADE_OK;
    return s;
}

// shading_point_of the pixel's material id, loaded here.
ShadingPoint load_shading_point(ivec2 px, vec4 eye, uint material_count) {
    return shading_point_of(px, imageLoad(g_material, px).x, eye, material_count);
}

// The value written for a pixel in a state other than SHADE_OK (alpha 0 marks background).
vec4 unshaded_value_of(uint state) {
    if (state == SHADE_BACKGROUND) {
        return vec4(0.0);
    }
    return vec4(state == SHADE_BAD_MATERIAL ? MATERIAL_ERROR_COLOR : vec3(0.0), 1.0);
}

vec4 unshaded_value(ShadingPoint s) {
    return unshaded_value_of(s.state);
}

#endif // BURNISH_INCLUDE_SHADING_GLSL
