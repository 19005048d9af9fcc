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

// floor(i * 2^24 / n) for i < n (i is reduced mod n), 1 <= n <= 2^31: binary long division.
uint frac24(uint i, uint n) {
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
