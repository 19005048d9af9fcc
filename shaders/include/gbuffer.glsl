#ifndef BURNISH_INCLUDE_GBUFFER_GLSL
#define BURNISH_INCLUDE_GBUFFER_GLSL
// The G-buffer as the shading passes read it (bindings 0-3 of every shading pass).
// Layout and formats are documented in src/gbuffer/mod.rs; the passes do not care
// which pass or program filled it.
//
// All three vector attributes are rgba32f: the shading passes are tested against
// f64 references to 1e-3, and 16-bit normals/tangents (~1e-3 quantization) would
// spend that whole budget before any BRDF arithmetic.

#include "layout.glsl"

layout(set = 0, binding = 0, rgba32f) uniform readonly image2D g_position; // xyz world position, w unused
layout(set = 0, binding = 1, rgba32f) uniform readonly image2D g_normal;   // xyz shading normal, w unused
layout(set = 0, binding = 2, rgba32f) uniform readonly image2D g_tangent;  // xyz tangent, w handedness (+-1)
layout(set = 0, binding = 3, r32ui) uniform readonly uimage2D g_material;  // material id, BACKGROUND_ID = none

#endif // BURNISH_INCLUDE_GBUFFER_GLSL
