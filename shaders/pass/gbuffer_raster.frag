#version 450
#extension GL_GOOGLE_include_directive : require
// Raster G-buffer pass, fragment stage: the G-buffer and the per-pixel material
// attachments (../include/gbuffer_raster.glsl).

#include "../include/gbuffer_raster.glsl"
