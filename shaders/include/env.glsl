#ifndef BURNISH_INCLUDE_ENV_GLSL
#define BURNISH_INCLUDE_ENV_GLSL
// Equirectangular environment-map convention (Rust twin: src/env/mod.rs, which documents
// it): +Y up; u = atan2(d.x, -d.z) / (2 pi) wrapped to [0, 1), v = acos(d.y) / pi,
// row 0 at the top. -Z is u = 0, +X is u = 0.25, +Y is v = 0.

const float ENV_PI = 3.14159265358979;
const float ENV_TWO_PI = 6.28318530717959;

// Direction (non-zero, need not be unit) -> (u, v).
vec2 env_direction_to_uv(vec3 d) {
    d = normalize(d);
    // atan(0, 0) is undefined in GLSL; the poles get u = 0 as on the CPU.
    float u = (d.x == 0.0 && d.z == 0.0) ? 0.0 : atan(d.x, -d.z) / ENV_TWO_PI;
    u = u < 0.0 ? u + 1.0 : u;
    // u + 1 can round to 1 for tiny negative u: the same column as 0.
    u = u >= 1.0 ? 0.0 : u;
    // theta via atan rather than acos(d.y): acos loses precision near the poles (its
    // slope is infinite there) and lavapipe's acos is off by ~5e-5 rad elsewhere.
    return vec2(u, atan(length(d.xz), d.y) / ENV_PI);
}

// (u, v) -> unit direction.
vec3 env_uv_to_direction(vec2 uv) {
    float phi = ENV_TWO_PI * uv.x;
    float theta = ENV_PI * uv.y;
    float st = sin(theta);
    return vec3(st * sin(phi), cos(theta), -st * cos(phi));
}

// cos(t0) - cos(t1) as 2 sin((t0 + t1) / 2) sin((t1 - t0) / 2): the direct difference
// cancels catastrophically in f32 for the thin bands of a large map near the poles.
float env_cos_difference(float t0, float t1) {
    return 2.0 * sin(0.5 * (t0 + t1)) * sin(0.5 * (t1 - t0));
}

// Solid angle (sr) of a texel in row `row` of a width x height map:
// (2 pi / W)(cos t0 - cos t1) = (2 pi / W) 2 sin(t_mid) sin(pi / (2 H)). t_mid is taken
// from the nearer pole (sin(pi - x) = sin(x)): sin of an argument near pi loses its
// relative precision in f32 for the bottom rows.
float env_texel_solid_angle(uint row, uint width, uint height) {
    float h = float(height);
    float mid = min(float(row) + 0.5, h - float(row) - 0.5);
    return ENV_TWO_PI / float(width) * 2.0 * sin(ENV_PI * mid / h) * sin(0.5 * ENV_PI / h);
}

#endif // BURNISH_INCLUDE_ENV_GLSL
