/*
 * Float32 elementary functions used inside the hot loops.
 *
 * Why our own: (1) they are written branch-free so that GCC vectorises the
 * batch loops; (2) they take degrees, which allows an EXACT range reduction
 * (x - 90 k is exact in float32 for |x| < 1.6e7 deg, because 90 k is an
 * integer and the difference is a multiple of ulp(x) smaller than 2^24 ulp);
 * (3) newlib's libm float functions may use double internally, which would
 * pull soft-double code (__aeabi_d*) into a Cortex-M4F build. Only sqrtf is
 * taken from libm: it is one instruction on both targets with -fno-math-errno.
 *
 * Series used (Abramowitz & Stegun 4.3.65/4.3.66 for sin/cos, 4.4.42 for
 * atan, 4.1.27 for ln via atanh). Truncation errors on the reduced
 * intervals are below 3e-9, far under float32's 6e-8 unit roundoff.
 *
 * Internal header: the names carry the ec_i_ prefix and may change.
 * Do not compile with -ffast-math: the rounding trick in ec_i_rint and the
 * error analysis assume IEEE single precision without reassociation.
 */
#ifndef ECOMPASS_MATHF_INLINE_H
#define ECOMPASS_MATHF_INLINE_H

#include <math.h>
#include <stdint.h>
#include <string.h>

/* Force inlining where the call site's constants specialise a hot loop
 * (frame-specific loops vectorise; generic ones do not). Not under -Os, where
 * one generic copy is the right trade for a microcontroller. */
#if defined(__GNUC__) && !defined(__OPTIMIZE_SIZE__)
#define EC_I_HOT_INLINE __attribute__((always_inline)) inline
#else
#define EC_I_HOT_INLINE inline
#endif

/* Always inlined, also under -Os: small per-sample helpers whose call
 * overhead and run-time frame tests would cost more than their code. */
#if defined(__GNUC__)
#define EC_I_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define EC_I_ALWAYS_INLINE inline
#endif

#define EC_I_DEG2RAD_F 0.0174532925199432957692f
#define EC_I_RAD2DEG_F 57.2957795130823208768f

/* Round to nearest, ties to even, for |v| < 2^22: adding 1.5 * 2^23 pushes
 * the fraction bits out of the float32 mantissa in the current (nearest)
 * rounding mode. Vectorises, unlike rintf on baseline SSE2. */
static inline float ec_i_rint(float v)
{
    const float magic = 12582912.0f; /* 1.5 * 2^23 */
    return (v + magic) - magic;
}

/* The bits of a float (memcpy: no aliasing rules broken; one move). */
static inline uint32_t ec_i_float_bits(float v)
{
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

/* sin and cos of an angle in degrees, |x_deg| <= 1e5; NaN for NaN. */
static inline void ec_i_sincos_deg(float x_deg, float *s_out, float *c_out)
{
    /* x = 90 k + r, |r| <= 45 deg (a few ulp more if x/90 rounds across a
     * half-integer; the series still converges there). k is ec_i_rint
     * written out: the low mantissa bits of the shifted sum are k mod 4 (the
     * magic's mantissa, 2^22, is a multiple of 4), so the quadrant needs no
     * float-to-int conversion (undefined behaviour for a NaN); a NaN x_deg
     * still reaches r and comes out NaN. */
    const float shifted = x_deg * (1.0f / 90.0f) + 12582912.0f;
    const float kf = shifted - 12582912.0f;
    const int32_t q = (int32_t)(ec_i_float_bits(shifted) & 3u);
    const float r = x_deg - 90.0f * kf;
    const float t = r * EC_I_DEG2RAD_F;
    const float t2 = t * t;
    /* Taylor series of sin and cos to t^9 and t^10 on |t| <= pi/4. */
    const float s = t + t * t2 * ((-1.0f / 6.0f) + t2 * ((1.0f / 120.0f)
                    + t2 * ((-1.0f / 5040.0f) + t2 * (1.0f / 362880.0f))));
    const float c = 1.0f + t2 * (-0.5f + t2 * ((1.0f / 24.0f)
                    + t2 * ((-1.0f / 720.0f) + t2 * ((1.0f / 40320.0f)
                    + t2 * (-1.0f / 3628800.0f)))));
    /* Quadrant q: sin(r + 90q) = (s, c, -s, -c)[q], cos = (c, -s, -c, s)[q]. */
    const int32_t swap = q & 1;
    const float sin_sign = 1.0f - (float)(q & 2);
    const float cos_sign = 1.0f - (float)((q + 1) & 2);
    *s_out = sin_sign * (swap ? c : s);
    *c_out = cos_sign * (swap ? s : c);
}

/* atan2 in degrees, result in [-180, 180]; atan2(0, 0) = 0. */
static inline float ec_i_atan2_deg(float y, float x)
{
    const float ax = fabsf(x);
    const float ay = fabsf(y);
    const int32_t steep = ay > ax;
    const float num = steep ? ax : ay;
    const float den = steep ? ay : ax;
    const float z = den > 0.0f ? num / den : 0.0f; /* in [0, 1] */
    /* Second reduction: atan z = 30 deg + atan((z sqrt3 - 1)/(z + sqrt3))
     * when z > tan 15 deg, leaving |t| <= tan 15 deg = 0.268. (Written on
     * num and den it needs one division, but the extra products and
     * selects cost more instructions on both targets than the division.) */
    const int32_t big = z > 0.26794919243f;
    const float sqrt3 = 1.73205080757f;
    const float t = big ? (z * sqrt3 - 1.0f) / (z + sqrt3) : z;
    const float base_deg = big ? 30.0f : 0.0f;
    const float t2 = t * t;
    const float p = t + t * t2 * ((-1.0f / 3.0f) + t2 * ((1.0f / 5.0f)
                    + t2 * ((-1.0f / 7.0f) + t2 * ((1.0f / 9.0f)
                    + t2 * (-1.0f / 11.0f)))));
    float a = base_deg + p * EC_I_RAD2DEG_F; /* atan(num/den) in [0, 45] */
    a = steep ? 90.0f - a : a;
    a = x < 0.0f ? 180.0f - a : a;
    return y < 0.0f ? -a : a;
}

/* ec_i_wrap360 for an atan2 result, |x_deg| <= 180 (or NaN): the same
 * value without the reduction (there k = 0 and x - 360 k = x). */
static EC_I_ALWAYS_INLINE float ec_i_wrap360_small(float x_deg)
{
    const float r = x_deg < 0.0f ? x_deg + 360.0f : x_deg;
    return r >= 360.0f ? 0.0f : r; /* r + 360 may round up to 360 */
}

/* 2 atan(t) in degrees for |t| <= 1 (the half-angle atan2 below): the odd
 * minimax polynomial of degree 15 on [-1, 1] (a linear program on 6000
 * Chebyshev-spaced points, coefficients rounded to float32), truncation error
 * 4.3e-6 deg; evaluated in float32, within 1.6e-5 deg of 2 atan(t) (about
 * two ulps of 90; test_mathf). Degree 17 gains nothing over the rounding
 * (1.2e-5 deg) and costs two instructions per call. */
static EC_I_ALWAYS_INLINE float ec_i_atan_half_deg(float t)
{
    const float t2 = t * t;
    return t * (1.14591484e+02f + t2 * (-3.819321e+01f + t2 * (2.2857115e+01f
           + t2 * (-1.5938247e+01f + t2 * (1.1049397e+01f + t2 * (-6.407338e+00f
           + t2 * (2.5054414e+00f + t2 * -4.6464512e-01f)))))));
}

/* atan2 in degrees by the half angle, for callers that have (or cheaply
 * get) r = sqrtf(x * x + y * y) computed in float32, possibly with more
 * non-negative addends under the root. Then r >= |y| exactly (sqrt(fl(y *
 * y)) = |y| in binary IEEE arithmetic and rounding is monotonic), so the
 * half angle's tangent y / (r + |x|) lies in [-1, 1] and
 *   atan2(y, x) = 2 atan(y / (r + x))                          for x >= 0,
 *               = (y < 0 ? -180 : 180) - 2 atan(y / (r - x))   for x < 0:
 * one division and no octant swap. r + |x| must be > 0 (not both zero) and
 * the squares that matter must not underflow (max(|x|, |y|) >= 1e-19).
 * The three forms below differ in the range they return; within 1.8e-5 deg
 * of atan2, 2.9e-5 deg for [0, 360) (test_mathf). */

/* The half-angle atan2 in [0, 360) (a yaw): for x < 0 the two
 * half planes' sign(y) 180 - a are the same angle mod 360, 180 - a, already
 * in [90, 270]; only x >= 0 and a < 0 need the turn added (a + 360 may round
 * up to 360, which is 0). */
static EC_I_ALWAYS_INLINE float ec_i_atan2_360_hyp_deg(float y, float x, float r)
{
    const float a = ec_i_atan_half_deg(y / (r + fabsf(x)));
    return x < 0.0f ? 180.0f - a : ec_i_wrap360_small(a);
}

/* The half-angle atan2 in [-180, 180) (a roll or pitch read over the
 * full turn): only y >= 0, x < 0 can reach 180 (180 - a for a below half an
 * ulp of 180), which is -180. */
static EC_I_ALWAYS_INLINE float ec_i_atan2_180_hyp_deg(float y, float x, float r)
{
    const float a = ec_i_atan_half_deg(y / (r + fabsf(x)));
    float v;
    if (!(x < 0.0f)) return a;
    if (y < 0.0f) return -180.0f - a;
    v = 180.0f - a;
    return v >= 180.0f ? -180.0f : v;
}

/* The half-angle atan2 for x >= 0 (the right half plane), in [-90, 90]. */
static EC_I_ALWAYS_INLINE float ec_i_atan2_right_deg(float y, float x, float r)
{
    return ec_i_atan_half_deg(y / (r + x));
}

/* asin in degrees for |x| <= 1, through atan2 for accuracy near +-1. */
static inline float ec_i_asin_deg(float x)
{
    return ec_i_atan2_deg(x, sqrtf((1.0f - x) * (1.0f + x)));
}

/* Natural logarithm of a positive, finite, normal float. */
static inline float ec_i_logf(float x)
{
    uint32_t bits;
    float m;
    int32_t e;
    memcpy(&bits, &x, sizeof bits);
    e = (int32_t)((bits >> 23) & 0xffu) - 127;
    bits = (bits & 0x007fffffu) | 0x3f800000u; /* mantissa in [1, 2) */
    memcpy(&m, &bits, sizeof m);
    if (m > 1.41421356237f) { /* centre on 1: m in [0.707, 1.414] */
        m *= 0.5f;
        e += 1;
    }
    {
        /* ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 0.1716 */
        const float s = (m - 1.0f) / (m + 1.0f);
        const float s2 = s * s;
        const float lnm = 2.0f * s * (1.0f + s2 * ((1.0f / 3.0f)
                          + s2 * ((1.0f / 5.0f) + s2 * ((1.0f / 7.0f)
                          + s2 * (1.0f / 9.0f)))));
        /* ln 2 split so that e * ln2_hi is exact (Cody & Waite). */
        const float ln2_hi = 6.93145751953125e-01f;
        const float ln2_lo = 1.42860682030941723212e-06f;
        const float ef = (float)e;
        return ef * ln2_hi + (lnm + ef * ln2_lo);
    }
}

/* Cube root of a positive, finite, normal float: an exponent-thirds first
 * guess (the integer trick of Kahan's cbrt notes), then Newton steps
 * y -= (y^3 - x) / (3 y^2), each doubling the correct bits. */
static inline float ec_i_cbrt_pos(float x)
{
    uint32_t bits;
    float y;
    int i;
    memcpy(&bits, &x, sizeof bits);
    bits = bits / 3u + 709921077u;
    memcpy(&y, &bits, sizeof y);
    for (i = 0; i < 4; ++i) y -= (y * y * y - x) / (3.0f * y * y);
    return y;
}

/* Wrap an angle in degrees into [0, 360); exact for |x| <= 1e5, NaN for NaN. */
static inline float ec_i_wrap360(float x_deg)
{
    /* k rounded, not truncated through an int (undefined behaviour for NaN):
     * r = x - 360 k is exact either way and one rounding of the same real
     * x mod 360 follows, so the result is the same; NaN stays NaN. */
    const float k = ec_i_rint(x_deg * (1.0f / 360.0f));
    float r = x_deg - 360.0f * k; /* exact, in [-180, 180] up to rounding of k */
    r = r < 0.0f ? r + 360.0f : r;
    r = r >= 360.0f ? r - 360.0f : r;
    return r >= 360.0f ? 0.0f : r; /* r + 360 may round up to 360 */
}

/* m = the 3x3 identity, row-major. */
static inline void ec_i_eye3(float m[9])
{
    int k;
    for (k = 0; k < 9; ++k) m[k] = k % 4 == 0 ? 1.0f : 0.0f;
}

#endif /* ECOMPASS_MATHF_INLINE_H */
