#version 450
#extension GL_GOOGLE_include_directive : require
// Raster G-buffer pass, fragment stage without the per-pixel material attachments
// (../include/gbuffer_raster.glsl): for meshes no draw of which needs them
// (src/gbuffer/raster.rs, Mesh::needs_pixel_material); no base colour,
// metallic-roughness or occlusion texture is read.

#define RASTER_GEOMETRY_ONLY
#include "../include/gbuffer_raster.glsl"
