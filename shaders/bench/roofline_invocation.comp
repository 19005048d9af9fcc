#version 450
// Invocation ceiling (src/bench/roofline.rs, Lookups::invocation): what one invocation
// of a pass-shaped dispatch costs beyond its work. Every shading pass runs one
// invocation per pixel in 8x8 workgroups over the image and does little per pixel
// next to the microbenchmarks, whose loops of 64 operations amortize the launch of
// an invocation; this one does a single imageStore of its own texel of a 1024x1024
// image, so its time per invocation minus one store at the store ceiling is the
// launch cost the cost model charges per dispatched pixel.
//
// Texel (x, y) gets (x, y, workgroup index, 1); the host reads the image back and
// checks every texel, so every invocation is known to have run.

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba32f) uniform writeonly image2D img;

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    float group = float(gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x);
    imageStore(img, px, vec4(vec2(px), group, 1.0));
}
