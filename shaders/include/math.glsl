#ifndef BURNISH_INCLUDE_MATH_GLSL
#define BURNISH_INCLUDE_MATH_GLSL
// Shared constants and f32 precision helpers of the BRDFs (f64 twin: src/brdf/math.rs).
//
// The guards keep every result finite for finite inputs; src/brdf/math.rs applies the
// same ones so both sides compute the same function. None engages for unit directions
// with cos(theta) >= 1e-5 and alpha in [1e-4, 1].

const float PI = 3.14159265358979;
const float INV_PI = 0.318309886183791;

// Smallest value a guarded denominator may take (see src/brdf/math.rs: DEN_MIN).
const float DEN_MIN = 1e-30;
// Smallest |wi + wo|^2 for which the half vector is used; below, h is undefined
// (wi ~ -wo at the horizon) and the specular term is 0.
const float HH_MIN = 1e-30;
// Roughness clamp (see src/brdf/math.rs: ALPHA_MIN, ALPHA_MAX).
const float ALPHA_MIN = 1e-6;
const float ALPHA_MAX = 10.0;
// exp(-200) is 0 in f32; clamping the argument keeps e * log(x) for e up to 1e6 (or
// huge Ward exponents) away from -inf, whose exp some implementations get wrong.
const float EXP_ARG_MIN = -200.0;

float clamp_alpha(float a) {
    return clamp(a, ALPHA_MIN, ALPHA_MAX);
}

// log(1 + x) accurate to a few ulp for x in (-1, inf). Near 0, log(1.0 + x) loses
// everything to the rounding of 1 + x, and GPU log() has only 2^-21 absolute accuracy
// on [0.5, 2] - relative 5e-5 at |x| = 1e-2, which e * log1p amplifies. For
// |x| < 0.25 use log1p(x) = 2 atanh(s) = 2 (s + s^3/3 + ... + s^9/9), s = x/(2 + x):
// |s| <= 0.143, truncation < 1e-9 relative, and only one rounding-sensitive division.
float log1p_acc(float x) {
    if (abs(x) < 0.25) {
        float s = x / (2.0 + x);
        float s2 = s * s;
        return 2.0 * s * (1.0 + s2 * (0.333333333 + s2 * (0.2 + s2 * (0.142857143 + s2 * 0.111111111))));
    }
    return log(1.0 + x);
}

// max(0, 1 - y)^e for a deficit y >= 0 and e >= 0, with 0^0 = 1.
// The relative error of x^e is e times that of x, so lobes are evaluated from the
// deficit y = 1 - x computed accurately by the caller (never from x itself):
// exp(e * log1p(-y)) keeps y's relative accuracy whatever e is.
float pow1m(float y, float e) {
    // e = 0: constant lobe 1 (GLSL pow(0, 0) is undefined; 0 * log(0) would be NaN).
    if (e == 0.0) {
        return 1.0;
    }
    // Base <= 0: the lobe is 0 for e > 0 (also avoids log(0) = -inf).
    if (y >= 1.0) {
        return 0.0;
    }
    return exp(max(e * log1p_acc(-y), EXP_ARG_MIN));
}

// max(0, x)^e given x and its deficit y = 1 - x, both computed accurately by the caller
// (relative to themselves), with 0^0 = 1. Near the peak (y < 0.25) the deficit carries
// the precision, as in pow1m; far from it x does: 1 - y has absolute error ~1e-7, which
// is a large relative error when x itself is small (Ashikhmin-Shirley at grazing, where
// the lobe x^e with small e is multiplied by 1/cos), while log(x) is accurate to 3 ulp.
float pow_xy(float x, float y, float e) {
    // e = 0: constant lobe 1 (GLSL pow(0, 0) is undefined).
    if (e == 0.0) {
        return 1.0;
    }
    // Base <= 0: the lobe is 0 for e > 0 (also avoids log(0) = -inf).
    if (x <= 0.0) {
        return 0.0;
    }
    float l = y < 0.25 ? log1p_acc(-y) : log(x);
    return exp(max(e * l, EXP_ARG_MIN));
}

float pow5(float x) {
    float x2 = x * x;
    return x2 * x2 * x;
}

// Schlick's Fresnel f0 + (1 - f0)(1 - c)^5; 1 - c clamped at 0 (c may exceed 1 by
// rounding for nearly-unit inputs).
vec3 schlick(vec3 f0, float c) {
    return f0 + (vec3(1.0) - f0) * pow5(max(1.0 - c, 0.0));
}

// 1 - n.h for h = ht/l, l = |ht|, ht = wi + wo unnormalized: (ht.x^2 + ht.y^2)/(l (l + ht.z)).
// Exact identity; the direct 1 - ht.z/l cancels near h = n, where the lobe lives.
// Requires l > 0 (callers check |ht|^2 >= HH_MIN) and ht.z > 0.
float half_deficit(vec3 ht, float l) {
    return (ht.x * ht.x + ht.y * ht.y) / (l * (l + ht.z));
}

// Ward's exp(-((ht.t/ax)^2 + (ht.b/ay)^2)/(ht.n)^2) from the unnormalized half vector
// (homogeneous of degree 0): a sum of positive terms, each a single division of an
// exactly-summed component, so no normalization error reaches ht.t/ax at alpha = 1e-3.
// Guard: (ht.n)^2 clamped at DEN_MIN (both cosines tiny: it underflows, 0/0 if h || n).
float ward_exp(vec3 ht, float ax, float ay) {
    float tx = ht.x / ax;
    float ty = ht.y / ay;
    float q = (tx * tx + ty * ty) / max(ht.z * ht.z, DEN_MIN);
    return exp(max(-q, EXP_ARG_MIN));
}

#endif // BURNISH_INCLUDE_MATH_GLSL
