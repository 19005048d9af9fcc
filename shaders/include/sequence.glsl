#ifndef BURNISH_INCLUDE_SEQUENCE_GLSL
#define BURNISH_INCLUDE_SEQUENCE_GLSL
// 2-D point sequences for importance sampling, bit for bit the same as
// src/sampling/sequence.rs (see there for the definitions and citations):
// Hammersley (i/N by exact 24-bit long division, base-2 radical inverse by bit
// reversal), folded Hammersley (radical inverse of i ^ 0xAAAAAAAA), PCG-hashed random
// numbers (Jarzynski & Olano 2020), and an optional per-seed Cranley-Patterson rotation
// added modulo 1 in 24-bit fixed point. Every coordinate is max(b, 1) * 2^-24 for a
// 24-bit b: exact in f32, inside [2^-24, 1 - 2^-24].

const uint SEQ_HAMMERSLEY = 0u;
const uint SEQ_FOLDED_HAMMERSLEY = 1u;
const uint SEQ_RANDOM = 2u;

uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

#include "layout.glsl"
// BASELINE_KERNELS = 1: here the 24-step long division for every point.
#include "baseline.glsl"

// floor(i * 2^24 / n) for i < n (i is reduced mod n), 1 <= n <= 2^31: binary long division.
// The kernel before issue 16 (BASELINE_KERNELS = 1).
uint frac24_baseline(uint i, uint n) {
    uint r = i % n;
    uint q = 0u;
    for (int k = 0; k < 24; k++) {
        r = r << 1u;
        q = q << 1u;
        if (r >= n) {
            r = r - n;
            q = q | 1u;
        }
    }
    return q;
}

// The low 24 bits of floor(i * 2^24 / n), i.e. frac24(i, n) for any i, by `steps` = 56
// steps of long division of the 56-bit i * 2^24 (no modulo), or 0 steps: a loop runs
// while any lane of the SIMD group needs it, so a group wholly on the fast path below
// does not pay the 56 steps.
uint frac24_long(uint i, uint n, int steps) {
    uint r = 0u;
    uint q = 0u;
    for (int k = 0; k < steps; k++) {
        uint bit = (i >> uint(max(31 - k, 0))) & (k < 32 ? 1u : 0u);
        // r < n <= 2^31: no overflow.
        r = (r << 1u) | bit;
        q = q << 1u;
        if (r >= n) {
            r = r - n;
            q = q | 1u;
        }
    }
    return q & 0xFFFFFFu;
}

// floor(i * 2^24 / n) for i < n (i is reduced mod n), 1 <= n <= 2^31, without a loop or an
// integer division for i < n <= 65535 (src/sampling/sequence.rs frac24, its twin, has
// the proof): s = floor(2^24 / n), r = 2^24 - s n, then floor(i 2^24 / n) = i s +
// floor(i r / n) with i r < n^2 < 2^32; each floor from an f32 estimate (off by at most
// one) corrected by the sign of the exact remainder. Otherwise the long division.
uint frac24(uint i, uint n) {
    if (BASELINE_KERNELS != 0u) {
        return frac24_baseline(i, n);
    }
    bool fast = n <= 65535u && i < n;
    float inv_n = 1.0 / float(n);
    uint s = uint(16777216.0 * inv_n);
    int ds = int(16777216u - s * n);
    s = ds < 0 ? s - 1u : (ds >= int(n) ? s + 1u : s);
    uint a = i * (16777216u - s * n);
    uint q = uint(float(a) * inv_n);
    int dq = int(a - q * n);
    q = dq < 0 ? q - 1u : (dq >= int(n) ? q + 1u : q);
    uint slow = frac24_long(i, n, fast ? 0 : 56);
    return fast ? i * s + q : slow;
}

float seq_to_unit(uint b) {
    return float(max(b & 0xFFFFFFu, 1u)) * (1.0 / 16777216.0);
}

uvec2 sequence_bits(uint kind, uint count, bool rotate, uint index, uint seed) {
    uvec2 b;
    if (kind == SEQ_RANDOM) {
        uint h0 = pcg_hash(index + pcg_hash(seed));
        uint h1 = pcg_hash(h0 ^ 0x9E3779B9u);
        b = uvec2(h0 >> 8u, h1 >> 8u);
    } else {
        uint x = kind == SEQ_FOLDED_HAMMERSLEY ? (index ^ 0xAAAAAAAAu) : index;
        b = uvec2(frac24(index, max(count, 1u)), bitfieldReverse(x) >> 8u);
    }
    if (rotate) {
        uint o0 = pcg_hash(seed ^ 0x5BD1E995u);
        uint o1 = pcg_hash(o0);
        b = uvec2((b.x + (o0 >> 8u)) & 0xFFFFFFu, (b.y + (o1 >> 8u)) & 0xFFFFFFu);
    }
    return b;
}

vec2 sequence_point(uint kind, uint count, bool rotate, uint index, uint seed) {
    uvec2 b = sequence_bits(kind, count, rotate, index, seed);
    return vec2(seq_to_unit(b.x), seq_to_unit(b.y));
}

#endif // BURNISH_INCLUDE_SEQUENCE_GLSL
