#ifndef BURNISH_INCLUDE_FRAME_GLSL
#define BURNISH_INCLUDE_FRAME_GLSL
// The shading frame from a G-buffer normal and tangent (f64 twin: src/brdf/frame.rs,
// same rules):
// - invalid (valid = false) when any component of n or t (including t.w) is not finite
//   (tested on the exponent bits, which fast-math compilers cannot fold away, unlike
//   isnan), or when n or t.xyz is (nearly) zero: max |component| < FRAME_TINY. Testing
//   the largest component instead of |v|^2 is denormal-safe (|v|^2 of a 1e-20 vector
//   underflows) and overflow-safe: vectors are divided by it before normalizing;
// - n = normalize(n); t' = t - n (n.t) (Gram-Schmidt);
// - if |t'|^2 <= 1e-8 |t|^2 (t parallel to n within 1e-4 rad) the tangent is the
//   branchless one of Duff et al. 2017, "Building an orthonormal basis, revisited"
//   (JCGT 6(1)), from n alone: s = sign(n.z) (+1 for n.z = +-0), a = -1/(s + n.z),
//   b = n.x n.y a, t = (1 + s n.x^2 a, s b, -s n.x); otherwise t = normalize(t');
// - handedness sign = t.w < 0 ? -1 : +1 (t.w = 0 and -0 count as +1); b = sign cross(n, t).
// Invalid frames carry the identity basis so that callers reading them stay finite.

struct Frame {
    vec3 t;
    vec3 b;
    vec3 n;
    bool valid;
};

// Below this largest |component| a vector counts as zero. 1e-30 is a normal f32
// (>= 1.2e-38), so dividing by it is safe even where denormals are flushed.
const float FRAME_TINY = 1e-30;

// True when no component is inf or NaN (exponent bits not all ones).
bool frame_finite4(vec4 v) {
    uvec4 e = floatBitsToUint(v) & uvec4(0x7f800000u);
    return all(notEqual(e, uvec4(0x7f800000u)));
}

float frame_max_abs(vec3 v) {
    vec3 a = abs(v);
    return max(a.x, max(a.y, a.z));
}

Frame make_frame(vec3 n_in, vec4 t_in) {
    Frame invalid = Frame(vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 0.0, 1.0), false);
    if (!frame_finite4(vec4(n_in, 0.0)) || !frame_finite4(t_in)) {
        return invalid;
    }
    float mn = frame_max_abs(n_in);
    float mt = frame_max_abs(t_in.xyz);
    if (mn < FRAME_TINY || mt < FRAME_TINY) {
        return invalid;
    }
    vec3 n = normalize(n_in / mn);
    vec3 t = t_in.xyz / mt;
    vec3 tp = t - n * dot(n, t);
    float tp2 = dot(tp, tp);
    vec3 tt;
    if (tp2 <= 1e-8 * dot(t, t)) {
        // Duff et al. 2017, Listing 3.
        float s = n.z >= 0.0 ? 1.0 : -1.0;
        float a = -1.0 / (s + n.z);
        float b = n.x * n.y * a;
        tt = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    } else {
        tt = tp * inversesqrt(tp2);
    }
    float sgn = t_in.w < 0.0 ? -1.0 : 1.0;
    return Frame(tt, sgn * cross(n, tt), n, true);
}

// The frame from a normal alone, for materials that need no tangent: n as in
// make_frame, t and b from Duff et al. 2017 (the fallback above), handedness +1.
// Invalid when n is not finite or (nearly) zero.
Frame make_frame_from_normal(vec3 n_in) {
    Frame invalid = Frame(vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 0.0, 1.0), false);
    float mn = frame_max_abs(n_in);
    if (!frame_finite4(vec4(n_in, 0.0)) || mn < FRAME_TINY) {
        return invalid;
    }
    vec3 n = normalize(n_in / mn);
    // Duff et al. 2017, Listing 3.
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    return Frame(t, cross(n, t), n, true);
}

// World -> local: (v.t, v.b, v.n).
vec3 to_local(Frame f, vec3 v) {
    return vec3(dot(v, f.t), dot(v, f.b), dot(v, f.n));
}

// Local -> world: v.x t + v.y b + v.z n.
vec3 to_world(Frame f, vec3 v) {
    return v.x * f.t + v.y * f.b + v.z * f.n;
}

#endif // BURNISH_INCLUDE_FRAME_GLSL
