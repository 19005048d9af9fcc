#version 450
#extension GL_GOOGLE_include_directive : require
// Per-tile binning, step 2 of 2 (src/pass/tiles.rs): turns the per-tile kind masks
// into one list of tiles per BRDF kind, in tile order, and writes each list's length
// and the group counts of its indirect dispatch (TILE_GROUPS_X per row, so a long
// list stays within maxComputeWorkGroupCount). One workgroup of LANES invocations;
// each takes a contiguous chunk of tiles, and a shared-memory prefix sum gives it
// the place of its chunk's entries (naga's GLSL front end has no atomics, and a
// scan keeps the lists deterministic anyway). LANES is small because lavapipe runs
// barriers by switching between the workgroup's coroutines.
//
// lavapipe ends an invocation's loops after 65,535 iterations in total; an
// invocation runs TILE_BINS * (2 chunk + 8) of them, so src/pass/tiles.rs refuses
// frames with more than MAX_CHUNK * LANES tiles.

#include "../include/layout.glsl"

layout(local_size_x = 256, local_size_y = 1, local_size_z = 1) in;

const uint LANES = 256u;

layout(set = 0, binding = 0, std430) buffer Tiles { uint tile_words[]; };

layout(push_constant) uniform Push { GpuTileParams p; } pc;

shared uint scan[256];

void main() {
    uint lane = gl_LocalInvocationIndex;
    uint tiles = pc.p.tiles_x * pc.p.tiles_y;
    uint chunk = (tiles + LANES - 1u) / LANES;
    uint first = min(lane * chunk, tiles);
    uint last = min(first + chunk, tiles);
    for (uint bin = 0u; bin < TILE_BINS; bin++) {
        uint bit = 1u << bin;
        uint count = 0u;
        for (uint t = first; t < last; t++) {
            if ((tile_words[TILE_HEADER_WORDS + t] & bit) != 0u) {
                count += 1u;
            }
        }
        // Hillis-Steele inclusive scan over the lanes' counts (log2(LANES) = 8 steps).
        scan[lane] = count;
        barrier();
        for (uint offset = 1u; offset < LANES; offset *= 2u) {
            uint v = lane >= offset ? scan[lane - offset] : 0u;
            barrier();
            scan[lane] = scan[lane] + v;
            barrier();
        }
        uint slot = TILE_HEADER_WORDS + tiles + bin * tiles + (scan[lane] - count);
        for (uint t = first; t < last; t++) {
            if ((tile_words[TILE_HEADER_WORDS + t] & bit) != 0u) {
                tile_words[slot] = (t % pc.p.tiles_x) | ((t / pc.p.tiles_x) << 16u);
                slot += 1u;
            }
        }
        if (lane == LANES - 1u) {
            uint n = scan[lane];
            tile_words[4u * bin] = min(n, TILE_GROUPS_X);
            tile_words[4u * bin + 1u] = (n + TILE_GROUPS_X - 1u) / TILE_GROUPS_X;
            tile_words[4u * bin + 2u] = 1u;
            tile_words[4u * bin + 3u] = n;
        }
        // scan[] is reused by the next bin.
        barrier();
    }
}
