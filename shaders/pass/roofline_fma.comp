#version 450
// Arithmetic roofline: how many FLOP/s this device attains on dependent FMA chains
// (`burnish bench roofline`, src/bench/roofline.rs). Each invocation runs CHAINS
// independent vec4 chains, so a core has CHAINS independent FMAs in flight to hide
// the FMA latency (ILP); every step of one chain depends on the previous step.
//
// FLOPs per invocation = CHAINS * 4 lanes * 2 (an FMA is a multiply and an add)
// * UNROLL * ITERATIONS; src/bench/roofline.rs mirrors these constants.
//
// The loop has a constant trip count of ITERATIONS, far below lavapipe's limit of
// 65,535 loop iterations per invocation (it silently ends longer loops); the body is
// unrolled by hand UNROLL times so the loop overhead is small.
//
// naga's GLSL front end accepts the `fma()` builtin and writes it as GLSL.std.450 Fma
// (one fused operation, which llvmpipe lowers to vfmadd on FMA-capable hosts). The
// unfused form `x * a + c` (OpFMul + OpFAdd, which LLVM may contract) measured the
// same within the noise on lavapipe (2 cores, 35-43 GFLOP/s for both).
//
// The multiplier and addend come from push constants so the compiler cannot fold the
// chains. With a = 1 and small integer c every step is exact in f32 (fused or not),
// so x_final = x_0 + UNROLL * ITERATIONS * c exactly: the host checks every output
// against that, which proves each step was executed.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// Not `writeonly`: naga rejects write-only storage buffers.
layout(set = 0, binding = 0, std430) buffer Results { vec4 results[]; };

layout(push_constant) uniform Push {
    vec4 a;
    vec4 c;
    uint count;
} pc;

const uint ITERATIONS = 256u;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    vec4 a = pc.a;
    vec4 c = pc.c;
    // Start values x_0 = (i mod 1024) + 1024 k for chain k: distinct per chain and
    // invocation, and small enough that every step stays an exact f32 integer.
    float base = float(i & 1023u);
    vec4 x0 = vec4(base);
    vec4 x1 = vec4(base + 1024.0);
    vec4 x2 = vec4(base + 2048.0);
    vec4 x3 = vec4(base + 3072.0);
    vec4 x4 = vec4(base + 4096.0);
    vec4 x5 = vec4(base + 5120.0);
    vec4 x6 = vec4(base + 6144.0);
    vec4 x7 = vec4(base + 7168.0);
    // CHAINS = 8, UNROLL = 4.
    for (uint it = 0u; it < ITERATIONS; it++) {
        x0 = fma(x0, a, c); x1 = fma(x1, a, c); x2 = fma(x2, a, c); x3 = fma(x3, a, c);
        x4 = fma(x4, a, c); x5 = fma(x5, a, c); x6 = fma(x6, a, c); x7 = fma(x7, a, c);
        x0 = fma(x0, a, c); x1 = fma(x1, a, c); x2 = fma(x2, a, c); x3 = fma(x3, a, c);
        x4 = fma(x4, a, c); x5 = fma(x5, a, c); x6 = fma(x6, a, c); x7 = fma(x7, a, c);
        x0 = fma(x0, a, c); x1 = fma(x1, a, c); x2 = fma(x2, a, c); x3 = fma(x3, a, c);
        x4 = fma(x4, a, c); x5 = fma(x5, a, c); x6 = fma(x6, a, c); x7 = fma(x7, a, c);
        x0 = fma(x0, a, c); x1 = fma(x1, a, c); x2 = fma(x2, a, c); x3 = fma(x3, a, c);
        x4 = fma(x4, a, c); x5 = fma(x5, a, c); x6 = fma(x6, a, c); x7 = fma(x7, a, c);
    }
    // One store per invocation keeps every chain live; the 7 adds are not counted.
    results[i] = ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7));
}
