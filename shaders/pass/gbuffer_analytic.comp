#version 450
#extension GL_GOOGLE_include_directive : require
// Analytic G-buffer generator: casts one ray per pixel centre against a list of
// spheres, squares and discs and writes exact positions, normals and tangents,
// so shading can be tested without rasterization error.

#include "../include/layout.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba32f) uniform writeonly image2D g_position;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D g_normal;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D g_tangent;
layout(set = 0, binding = 3, r32ui) uniform writeonly uimage2D g_material;
layout(set = 0, binding = 4, std430) readonly buffer Primitives { GpuPrimitive primitives[]; };

layout(push_constant) uniform Push { GpuCamera cam; } pc;

const uint PRIM_SPHERE = 0u;
const uint PRIM_SQUARE = 1u;
const uint PRIM_DISC = 2u;
const float NO_HIT = 3.0e38;

// Ray parameter of the hit with primitive `p`, or NO_HIT.
float intersect(GpuPrimitive p, vec3 o, vec3 d) {
    if (p.kind == PRIM_SPHERE) {
        vec3 oc = o - p.center.xyz;
        float b = dot(oc, d);
        float c = dot(oc, oc) - p.center.w * p.center.w;
        float disc = b * b - c;
        if (disc < 0.0) {
            return NO_HIT;
        }
        float s = sqrt(disc);
        // Nearest root in front of the origin; cameras sit outside every sphere.
        float t = -b - s;
        if (t <= 0.0) {
            t = -b + s;
        }
        return t > 0.0 ? t : NO_HIT;
    }
    // Squares and discs are one-sided: seen only from the side their normal faces.
    float dn = dot(d, p.normal.xyz);
    if (dn >= 0.0) {
        return NO_HIT;
    }
    float t = dot(p.center.xyz - o, p.normal.xyz) / dn;
    if (t <= 0.0) {
        return NO_HIT;
    }
    vec3 q = o + t * d - p.center.xyz;
    if (p.kind == PRIM_SQUARE) {
        vec3 bt = cross(p.normal.xyz, p.tangent.xyz);
        bool inside = abs(dot(q, p.tangent.xyz)) <= p.center.w && abs(dot(q, bt)) <= p.center.w;
        return inside ? t : NO_HIT;
    }
    return dot(q, q) <= p.center.w * p.center.w ? t : NO_HIT;
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(pc.cam.width) || px.y >= int(pc.cam.height)) {
        return;
    }
    // Pixel centre in [-1, 1]^2, row 0 at the top.
    float sx = (2.0 * (float(px.x) + 0.5)) / float(pc.cam.width) - 1.0;
    float sy = 1.0 - (2.0 * (float(px.y) + 0.5)) / float(pc.cam.height);
    vec3 o;
    vec3 d;
    if (pc.cam.kind == 0u) {
        o = pc.cam.origin.xyz + sx * pc.cam.right.xyz + sy * pc.cam.up.xyz;
        d = pc.cam.forward.xyz;
    } else {
        o = pc.cam.origin.xyz;
        d = normalize(pc.cam.forward.xyz + sx * pc.cam.right.xyz + sy * pc.cam.up.xyz);
    }

    float best = NO_HIT;
    uint hit = 0u;
    for (uint i = 0u; i < pc.cam.primitive_count; i++) {
        float t = intersect(primitives[i], o, d);
        if (t < best) {
            best = t;
            hit = i;
        }
    }

    if (best == NO_HIT) {
        imageStore(g_position, px, vec4(0.0));
        imageStore(g_normal, px, vec4(0.0));
        imageStore(g_tangent, px, vec4(0.0));
        imageStore(g_material, px, uvec4(BACKGROUND_ID, 0u, 0u, 0u));
        return;
    }

    GpuPrimitive p = primitives[hit];
    vec3 pos = o + best * d;
    vec3 n;
    vec3 t;
    if (p.kind == PRIM_SPHERE) {
        vec3 q = pos - p.center.xyz;
        n = normalize(q);
        // Latitude circles around +Y: d/dphi of (sin(theta) sin(phi), cos(theta),
        // sin(theta) cos(phi)) is proportional to (z, 0, -x). It vanishes at the
        // poles; a pixel centre exactly there gets +X (any unit vector in the
        // tangent plane would do).
        vec3 dphi = vec3(q.z, 0.0, -q.x);
        float len2 = dot(dphi, dphi);
        t = len2 > 1.0e-12 * p.center.w * p.center.w ? dphi * inversesqrt(len2) : vec3(1.0, 0.0, 0.0);
    } else if (p.kind == PRIM_SQUARE) {
        n = p.normal.xyz;
        t = p.tangent.xyz;
    } else {
        // Brushed disc: tangents run in circles around the centre, cross(n, q).
        n = p.normal.xyz;
        vec3 c = cross(n, pos - p.center.xyz);
        float len2 = dot(c, c);
        t = len2 > 1.0e-12 * p.center.w * p.center.w ? c * inversesqrt(len2) : p.tangent.xyz;
    }
    imageStore(g_position, px, vec4(pos, 1.0));
    imageStore(g_normal, px, vec4(n, 0.0));
    imageStore(g_tangent, px, vec4(t, 1.0));
    imageStore(g_material, px, uvec4(p.material, 0u, 0u, 0u));
}
