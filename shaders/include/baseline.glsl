#ifndef BURNISH_INCLUDE_BASELINE_GLSL
#define BURNISH_INCLUDE_BASELINE_GLSL

#include "layout.glsl"

// Which kernels (specialization constant, id from src/shader/mod.rs
// BASELINE_CONSTANT_ID): 1 runs the code paths before issue 16's speed-ups, kept to
// measure them against in one run (sequence.glsl's i/N, pass/direct.comp's light
// reads); 0 (the default) the current ones.
layout(constant_id = BASELINE_KERNELS_CONSTANT_ID) const uint BASELINE_KERNELS = 0u;

#endif // BURNISH_INCLUDE_BASELINE_GLSL
