#version 450
#extension GL_GOOGLE_include_directive : require
// Per-tile binning, step 1 of 2 (src/pass/tiles.rs): one invocation per 8x8 screen
// tile looks at the material id of each of its pixels and ORs their BRDF kinds into
// the tile's mask (bit k: kind k is present). Material ids outside the table get the
// error colour here, as the uber pass writes it; background pixels were cleared to 0
// before this pass, so they need no store.
//
// One invocation per tile rather than per pixel: naga's GLSL front end has no
// atomics, and a shared-memory reduction needs barriers, which lavapipe runs by
// switching coroutines; measured, that made binning cost more than shading.

#define BURNISH_TILES_WRITABLE
#include "../include/shading.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(push_constant) uniform Push { GpuView view; } pc;

// With at most 32 materials a pixel contributes its material's bit (no buffer read
// per pixel; the kinds are looked up once per tile); otherwise its kind's bit.
bool by_material() {
    return pc.view.material_count <= 32u;
}

uint classify_pixel(ivec2 px) {
    if (px.x >= int(pc.view.width) || px.y >= int(pc.view.height)) {
        return 0u;
    }
    uint id = imageLoad(g_material, px).x;
    if (id < pc.view.material_count) {
        return by_material() ? 1u << id : 1u << materials[id].kind;
    }
    if (id != BACKGROUND_ID) {
        imageStore(out_radiance, px, unshaded_value_of(SHADE_BAD_MATERIAL));
    }
    return 0u;
}

// One row of a tile, written out: lavapipe runs straight-line code faster than a
// loop, whose every iteration updates execution masks and an iteration counter.
uint classify_row(ivec2 o) {
    return classify_pixel(o) | classify_pixel(o + ivec2(1, 0)) | classify_pixel(o + ivec2(2, 0))
        | classify_pixel(o + ivec2(3, 0)) | classify_pixel(o + ivec2(4, 0))
        | classify_pixel(o + ivec2(5, 0)) | classify_pixel(o + ivec2(6, 0))
        | classify_pixel(o + ivec2(7, 0));
}

void main() {
    uint tiles_x = (pc.view.width + TILE_SIZE - 1u) / TILE_SIZE;
    uint tiles_y = (pc.view.height + TILE_SIZE - 1u) / TILE_SIZE;
    uint tile = gl_GlobalInvocationID.x;
    if (tile >= tiles_x * tiles_y) {
        return;
    }
    ivec2 o = ivec2(int(tile % tiles_x), int(tile / tiles_x)) * int(TILE_SIZE);
    uint mask = classify_row(o) | classify_row(o + ivec2(0, 1)) | classify_row(o + ivec2(0, 2))
        | classify_row(o + ivec2(0, 3)) | classify_row(o + ivec2(0, 4))
        | classify_row(o + ivec2(0, 5)) | classify_row(o + ivec2(0, 6))
        | classify_row(o + ivec2(0, 7));
    if (by_material()) {
        uint kinds = 0u;
        for (uint id = 0u; id < 32u; id++) {
            if ((mask & (1u << id)) != 0u) {
                kinds = kinds | (1u << materials[id].kind);
            }
        }
        mask = kinds;
    }
    tile_words[TILE_HEADER_WORDS + tile] = mask;
}
