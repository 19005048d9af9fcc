#version 450
// Transcendental ceiling (src/bench/roofline.rs, Lookups::Transcendental): how many
// transcendental calls per second this device does, in the mix the passes make (atan2
// and acos of the equirect mapping, sqrt and inversesqrt of the frames and
// normalizations, exp2 and log2 of pow and the FIS level, sin and cos of the
// samplers): 8 calls per iteration on independent values, ITERATIONS iterations.
//
// The host recomputes the sums in f64 and compares (a skipped call would show).

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };

layout(push_constant) uniform Push {
    float x0;   // first argument
    float step; // argument step per iteration
    uint count;
} pc;

const uint ITERATIONS = 64u;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    float x = pc.x0 + float(i & 255u) * (1.0 / 512.0);
    vec4 acc = vec4(0.0);
    for (uint k = 0u; k < ITERATIONS; k++) {
        acc.x += atan(x, 1.0 - x);
        acc.y += sqrt(x) + inversesqrt(x);
        acc.z += exp2(x) + log2(x);
        acc.w += sin(x) + cos(x) + acos(x);
        x += pc.step;
    }
    results[i] = acc;
}
