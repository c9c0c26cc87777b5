/*
 * Tilt-compensated eCompass; the method, ranges and singular sets are
 * documented in ecompass/compass.h.
 *
 * On a host the batch solve works in blocks of EC_COMPASS_BLOCK samples: the (n, 3)
 * inputs are gathered into structure-of-arrays scratch, one branch-free loop
 * per frame computes everything (GCC vectorises it), and the rotation and
 * quaternion are scattered back. The single-sample solve and the heading are
 * straight-line code from the same per-sample functions (compass_one,
 * heading_one), so the solve and the batch agree bit for bit. On scalar
 * builds (Cortex-M, -Os) a bad sample leaves early with NaN outputs instead
 * of a NaN added to each of them.
 *
 * The angles are read with the half-angle arc-tangent (mathf_inline.h: one
 * division, a degree-15 polynomial, no octant swap), whose hypotenuse the
 * solve has at hand or gets with one square root; within 2e-5 deg of atan2
 * (3e-5 deg in [0, 360)), the float32 rounding of such angles.
 */
#include "ecompass/compass.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "frame_inline.h"
#include "mathf_inline.h"

/* No SIMD to feed on a microcontroller (or when optimising for size): the
 * batch is then the scalar solve per sample, without block scratch. */
#if defined(__OPTIMIZE_SIZE__) || (defined(__ARM_ARCH_PROFILE) && __ARM_ARCH_PROFILE == 'M')
#define EC_I_SCALAR_BATCH 1
#else
#define EC_I_SCALAR_BATCH 0
/* Stack scratch: 19 floats per sample, 2.4 KB at the default 32. */
#ifndef EC_COMPASS_BLOCK
#define EC_COMPASS_BLOCK 32u
#endif
typedef struct {
    float a[3][EC_COMPASS_BLOCK]; /* accelerometer */
    float m[3][EC_COMPASS_BLOCK]; /* raw magnetometer */
    float r[9][EC_COMPASS_BLOCK]; /* R, row-major */
    float q[4][EC_COMPASS_BLOCK]; /* quaternion w x y z */
} compass_scratch;
#endif

const char *ec_compass_status_str(ec_compass_status status)
{
    switch (status) {
    case EC_COMPASS_OK: return "ok";
    case EC_COMPASS_FREE_FALL: return "free_fall";
    case EC_COMPASS_NO_FIELD: return "no_field";
    case EC_COMPASS_FIELD_PARALLEL: return "field_parallel";
    case EC_COMPASS_NONFINITE: return "nonfinite";
    }
    return "unknown";
}


static inline int32_t finite3(float x, float y, float z)
{
    return (fabsf(x) <= FLT_MAX) & (fabsf(y) <= FLT_MAX) & (fabsf(z) <= FLT_MAX);
}

/* Bc = W^-1 (Bp - V); without a calibration Bc = Bp (then has_cal is a
 * constant 0: no multiplications by an identity). A NaN or infinity in the
 * calibration reaches every component of Bc (each W^-1 entry multiplies each
 * component of Bp - V; inf * 0 is NaN), so such a sample is
 * EC_COMPASS_NONFINITE by the squared-norm test, unchecked here. */
static EC_I_ALWAYS_INLINE void compass_field(const ec_calibration *cal, int has_cal, float mx,
                                          float my, float mz, float b[3])
{
    if (has_cal) {
        const float(*w)[3] = cal->inv_soft_iron.m;
        const float px = mx - cal->hard_iron_ut.x, py = my - cal->hard_iron_ut.y;
        const float pz = mz - cal->hard_iron_ut.z;
        b[0] = w[0][0] * px + w[0][1] * py + w[0][2] * pz;
        b[1] = w[1][0] * px + w[1][1] * py + w[1][2] * pz;
        b[2] = w[2][0] * px + w[2][1] * py + w[2][2] * pz;
    } else {
        b[0] = mx, b[1] = my, b[2] = mz;
    }
}

/* Sequential two-way selects (a 5-way chain would be one PHI node with too
 * many arguments for GCC's if-conversion). Priority: non-finite, free fall,
 * no field, parallel. Finite squared norms imply every later product is
 * finite; they overflow for |a| or |Bc| >= sqrt(FLT_MAX) = 1.8e19 (a huge
 * reading, or a W^-1 whose application overflows), and are NaN for NaN input. */
static EC_I_ALWAYS_INLINE int32_t compass_status(float a2, float b2, float h2)
{
    int32_t st = h2 < EC_COMPASS_MIN_HORIZONTAL * EC_COMPASS_MIN_HORIZONTAL * b2
                     ? EC_COMPASS_FIELD_PARALLEL : EC_COMPASS_OK;
    st = b2 < EC_COMPASS_MIN_FIELD_UT * EC_COMPASS_MIN_FIELD_UT ? EC_COMPASS_NO_FIELD : st;
    st = a2 < EC_COMPASS_MIN_ACCEL_G * EC_COMPASS_MIN_ACCEL_G ? EC_COMPASS_FREE_FALL : st;
    return ((a2 <= FLT_MAX) & (b2 <= FLT_MAX)) ? st : EC_COMPASS_NONFINITE;
}

/* compass_status(a2, b2, h2) == EC_COMPASS_OK, with two integer range tests
 * for the squared norms: a float's bits, read as an unsigned integer, are
 * monotonic over the non-negative floats, and NaN (of either sign) and
 * infinity lie above FLT_MAX's, so lo <= v <= FLT_MAX is one unsigned
 * compare of bits(v) - bits(lo). */
static EC_I_ALWAYS_INLINE int compass_ok(float a2, float b2, float h2)
{
    const uint32_t lo_a = ec_i_float_bits(EC_COMPASS_MIN_ACCEL_G * EC_COMPASS_MIN_ACCEL_G);
    const uint32_t lo_b = ec_i_float_bits(EC_COMPASS_MIN_FIELD_UT * EC_COMPASS_MIN_FIELD_UT);
    const uint32_t top = ec_i_float_bits(FLT_MAX);
    /* the bits read first: '&' of the compares keeps them branch-free, and
     * clang flags '&' beside a call as a possible '&&' */
    const uint32_t a2_bits = ec_i_float_bits(a2), b2_bits = ec_i_float_bits(b2);
    return (a2_bits - lo_a <= top - lo_a) & (b2_bits - lo_b <= top - lo_b) &
           !(h2 < EC_COMPASS_MIN_HORIZONTAL * EC_COMPASS_MIN_HORIZONTAL * b2);
}

/* The front half shared by the full solve and the heading: the unit earth z
 * axis in device coordinates (down in NED, up in ENU) and w = s (z x Bc), the
 * horizontal field along east, |w| = |Bc| cos(delta). East comes from a cross
 * product, not by subtracting the vertical part of the field: near gimbal
 * lock that subtraction cancels and loses the small entries of R that yaw is
 * read from. z x B = cos(delta) E in NED (D x N = E); in ENU
 * z x B = -cos(delta) E (U x N = -E), hence s. */
typedef struct {
    float z[3], b[3], w[3];
    float a2, b2, h2;
} compass_front;

static EC_I_ALWAYS_INLINE void compass_front_half(ec_frame frame, const ec_calibration *cal,
                                               int has_cal, float ax, float ay, float az,
                                               float mx, float my, float mz, compass_front *f)
{
    const float s = frame == EC_FRAME_NED ? 1.0f : -1.0f;
    float ia;
    compass_field(cal, has_cal, mx, my, mz, f->b);
    f->a2 = ax * ax + ay * ay + az * az;
    f->b2 = f->b[0] * f->b[0] + f->b[1] * f->b[1] + f->b[2] * f->b[2];
    ia = ec_i_gravity_sign(frame) / sqrtf(f->a2);
    f->z[0] = ax * ia, f->z[1] = ay * ia, f->z[2] = az * ia;
    f->w[0] = s * (f->z[1] * f->b[2] - f->z[2] * f->b[1]);
    f->w[1] = s * (f->z[2] * f->b[0] - f->z[0] * f->b[2]);
    f->w[2] = s * (f->z[0] * f->b[1] - f->z[1] * f->b[0]);
    f->h2 = f->w[0] * f->w[0] + f->w[1] * f->w[1] + f->w[2] * f->w[2];
}

#if EC_I_SCALAR_BATCH
/* Every output of a bad sample NaN (out of line: the good path never pays). */
static void compass_nan(ec_attitude *o)
{
    int j;
    o->roll_deg = o->pitch_deg = o->yaw_deg = o->heading_deg = NAN;
    o->inclination_deg = o->field_ut = NAN;
    for (j = 0; j < 9; ++j) o->rotation.m[j / 3][j % 3] = NAN;
    for (j = 0; j < 4; ++j) o->quaternion_wxyz[j] = NAN;
}
#endif

#if !EC_I_SCALAR_BATCH
/* (bits(x) & keep) | nan_bits: x, or the canonical NaN (keep 0, nan_bits
 * those of NAN); bitwise, so it vectorises. */
static EC_I_ALWAYS_INLINE float compass_mask(float x, uint32_t keep, uint32_t nan_bits)
{
    const uint32_t b = (ec_i_float_bits(x) & keep) | nan_bits;
    memcpy(&x, &b, sizeof x);
    return x;
}
#endif

/* One sample, every output, into *o (NaN unless EC_COMPASS_OK). The batch
 * kernel and ec_compass_solve both call it, so they agree bit for bit. */
static EC_I_ALWAYS_INLINE int32_t compass_one(ec_frame frame, const ec_calibration *cal, int has_cal,
                                           float ax, float ay, float az, float mx, float my,
                                           float mz, ec_attitude *o)
{
    const int ned = frame == EC_FRAME_NED;
    const float s = ned ? 1.0f : -1.0f;
    compass_front f;
    float hn, ih, ex, ey, ez, nx, ny, nz, r[9], q[4], roll, pitch, yaw, bzc, incl;
    int32_t lock, st;
    compass_front_half(frame, cal, has_cal, ax, ay, az, mx, my, mz, &f);
#if EC_I_SCALAR_BATCH
    if (!compass_ok(f.a2, f.b2, f.h2)) {
        compass_nan(o);
        return compass_status(f.a2, f.b2, f.h2);
    }
    st = EC_COMPASS_OK;
#else
    st = compass_status(f.a2, f.b2, f.h2);
#endif
    hn = sqrtf(f.h2);
    ih = 1.0f / hn;
    ex = f.w[0] * ih, ey = f.w[1] * ih, ez = f.w[2] * ih;
    /* north: E x D = N in NED, U x E = N in ENU */
    nx = s * (ey * f.z[2] - ez * f.z[1]);
    ny = s * (ez * f.z[0] - ex * f.z[2]);
    nz = s * (ex * f.z[1] - ey * f.z[0]);
    /* columns of R are the earth axes in device coordinates */
    r[0] = ned ? nx : ex; r[1] = ned ? ex : nx; r[2] = f.z[0];
    r[3] = ned ? ny : ey; r[4] = ned ? ey : ny; r[5] = f.z[1];
    r[6] = ned ? nz : ez; r[7] = ned ? ez : nz; r[8] = f.z[2];
    ec_i_tilt_from_z(frame, f.z[0], f.z[1], f.z[2], &roll, &pitch, &lock);
    yaw = ec_i_yaw_from_r(frame, r, lock);
    /* inclination: the field's downward component against its horizontal
     * one, hn = |z x Bc| >= 0 (the right half plane) */
    bzc = f.b[0] * f.z[0] + f.b[1] * f.z[1] + f.b[2] * f.z[2];
    bzc = ned ? bzc : -bzc;
    incl = ec_i_atan2_right_deg(bzc, hn, sqrtf(bzc * bzc + f.h2));
#if EC_I_SCALAR_BATCH
    ec_i_quat_from_r_branchy(r, q);
    o->roll_deg = roll;
    o->pitch_deg = pitch;
    o->yaw_deg = yaw;
    o->heading_deg = ec_i_heading_from_yaw360(frame, yaw);
    o->inclination_deg = incl;
    o->field_ut = sqrtf(f.b2);
    o->rotation.m[0][0] = r[0], o->rotation.m[0][1] = r[1], o->rotation.m[0][2] = r[2];
    o->rotation.m[1][0] = r[3], o->rotation.m[1][1] = r[4], o->rotation.m[1][2] = r[5];
    o->rotation.m[2][0] = r[6], o->rotation.m[2][1] = r[7], o->rotation.m[2][2] = r[8];
    o->quaternion_wxyz[0] = q[0], o->quaternion_wxyz[1] = q[1];
    o->quaternion_wxyz[2] = q[2], o->quaternion_wxyz[3] = q[3];
#else
    ec_i_quat_from_r(r, q);
    {
        /* The canonical NaN into every output of a bad sample by bit masks:
         * a select at each store would become a branchy conditional store,
         * and adding a NaN would keep whichever NaN payload the operands'
         * order (free to the compiler) lets through. */
        const uint32_t keep = st == EC_COMPASS_OK ? 0xffffffffu : 0u;
        const uint32_t nan_bits = st == EC_COMPASS_OK ? 0u : ec_i_float_bits(NAN);
        int32_t j;
        o->roll_deg = compass_mask(roll, keep, nan_bits);
        o->pitch_deg = compass_mask(pitch, keep, nan_bits);
        o->yaw_deg = compass_mask(yaw, keep, nan_bits);
        o->heading_deg = compass_mask(ec_i_heading_from_yaw360(frame, yaw), keep, nan_bits);
        o->inclination_deg = compass_mask(incl, keep, nan_bits);
        o->field_ut = compass_mask(sqrtf(f.b2), keep, nan_bits);
        for (j = 0; j < 9; ++j) o->rotation.m[j / 3][j % 3] = compass_mask(r[j], keep, nan_bits);
        for (j = 0; j < 4; ++j) o->quaternion_wxyz[j] = compass_mask(q[j], keep, nan_bits);
    }
#endif
    return st;
}

/* The heading alone: yaw from the unnormalised east (w) and north (w x z,
 * scaled like w because z is a unit vector), read by the same rule as the
 * full solve (atan2 ignores the common scale |w|). */
static EC_I_ALWAYS_INLINE int32_t heading_one(ec_frame frame, const ec_calibration *cal, int has_cal,
                                           float ax, float ay, float az, float mx, float my,
                                           float mz, float *heading)
{
    const int ned = frame == EC_FRAME_NED;
    const float s = ned ? 1.0f : -1.0f;
    compass_front f;
    float nx, ny, yaw;
    int32_t lock;
    compass_front_half(frame, cal, has_cal, ax, ay, az, mx, my, mz, &f);
    if (!compass_ok(f.a2, f.b2, f.h2)) {
        *heading = NAN;
        return compass_status(f.a2, f.b2, f.h2);
    }
    nx = s * (f.w[1] * f.z[2] - f.w[2] * f.z[1]);
    ny = s * (f.w[2] * f.z[0] - f.w[0] * f.z[2]);
    lock = ec_i_cos_middle(frame, f.z[0], f.z[1], f.z[2]) < EC_I_GIMBAL_EPS;
    /* R00 R01 R10 R11: (n, e) in NED, (e, n) in ENU */
    yaw = ned ? ec_i_yaw_from_r5(frame, nx, f.w[0], ny, f.w[1], f.z[2], lock)
              : ec_i_yaw_from_r5(frame, f.w[0], nx, f.w[1], ny, f.z[2], lock);
    *heading = ec_i_heading_from_yaw360(frame, yaw);
    return EC_COMPASS_OK;
}

/* One copy per frame (the frame's tests fold away), inlined into the scalar
 * entry point (a call less per sample; under -Os the batch calls the entry). */
#define EC_I_PER_FRAME(NAME, ONE, OUT_T)                                                   \
    static EC_I_ALWAYS_INLINE int32_t NAME(ec_frame frame, const ec_calibration *cal,       \
                                           int has_cal, float ax, float ay, float az,       \
                                           float mx, float my, float mz, OUT_T *o)          \
    {                                                                                      \
        if (frame == EC_FRAME_NED)                                                         \
            return ONE(EC_FRAME_NED, cal, has_cal, ax, ay, az, mx, my, mz, o);             \
        if (frame == EC_FRAME_ANDROID)                                                     \
            return ONE(EC_FRAME_ANDROID, cal, has_cal, ax, ay, az, mx, my, mz, o);         \
        return ONE(EC_FRAME_WIN8, cal, has_cal, ax, ay, az, mx, my, mz, o);                \
    }
EC_I_PER_FRAME(solve_frame, compass_one, ec_attitude)
EC_I_PER_FRAME(heading_frame, heading_one, float)

#if !EC_I_SCALAR_BATCH
/* One block of m samples from the scratch inputs; 1-D outputs go straight
 * to the caller, R and q into the scratch. */
static EC_I_HOT_INLINE void compass_kernel(
    ec_frame frame, const ec_calibration *cal, int has_cal, size_t m, compass_scratch *restrict sc,
    float *restrict roll_o, float *restrict pitch_o, float *restrict yaw_o,
    float *restrict heading_o, float *restrict incl_o, float *restrict field_o,
    uint8_t *restrict status_o)
{
    size_t i;
    for (i = 0; i < m; ++i) {
        ec_attitude o;
        int32_t j;
        const int32_t st = compass_one(frame, cal, has_cal, sc->a[0][i], sc->a[1][i],
                                       sc->a[2][i], sc->m[0][i], sc->m[1][i], sc->m[2][i], &o);
        roll_o[i] = o.roll_deg;
        pitch_o[i] = o.pitch_deg;
        yaw_o[i] = o.yaw_deg;
        heading_o[i] = o.heading_deg;
        incl_o[i] = o.inclination_deg;
        field_o[i] = o.field_ut;
        status_o[i] = (uint8_t)st;
        for (j = 0; j < 9; ++j) sc->r[j][i] = o.rotation.m[j / 3][j % 3];
        for (j = 0; j < 4; ++j) sc->q[j][i] = o.quaternion_wxyz[j];
    }
}

/* One specialised loop per frame and per presence of a calibration. */
#define EC_I_KERNEL(F, HC)                                                                    \
    compass_kernel(F, cal, HC, m, sc, o->roll_deg + i0, o->pitch_deg + i0, o->yaw_deg + i0, \
                   o->heading_deg + i0, o->inclination_deg + i0, o->field_ut + i0,          \
                   o->status + i0)

static void compass_block(ec_frame frame, const ec_calibration *cal, int has_cal, size_t i0,
                          size_t m, compass_scratch *sc, const ec_compass_out *o)
{
    switch (frame) {
    case EC_FRAME_NED:
        if (has_cal) EC_I_KERNEL(EC_FRAME_NED, 1); else EC_I_KERNEL(EC_FRAME_NED, 0);
        break;
    case EC_FRAME_ANDROID:
        if (has_cal) EC_I_KERNEL(EC_FRAME_ANDROID, 1); else EC_I_KERNEL(EC_FRAME_ANDROID, 0);
        break;
    case EC_FRAME_WIN8:
        if (has_cal) EC_I_KERNEL(EC_FRAME_WIN8, 1); else EC_I_KERNEL(EC_FRAME_WIN8, 0);
        break;
    }
}

#endif

/* The batch reports a calibration with NaN or infinity as a call error. */
static int cal_finite(const ec_calibration *c)
{
    int i;
    if (!c) return 1;
    if (!finite3(c->hard_iron_ut.x, c->hard_iron_ut.y, c->hard_iron_ut.z)) return 0;
    for (i = 0; i < 3; ++i)
        if (!finite3(c->inv_soft_iron.m[i][0], c->inv_soft_iron.m[i][1], c->inv_soft_iron.m[i][2]))
            return 0;
    return 1;
}

ec_status ec_compass_batch(ec_frame frame, const float *accel_g, const float *mag_ut,
                           size_t n, const ec_calibration *cal,
                           const ec_compass_out *out, size_t *n_ok)
{
    size_t i, ok = 0;
    if (n_ok) *n_ok = 0;
    if (!ec_i_frame_valid(frame)) return EC_ERR_FRAME;
    if (!out || !out->roll_deg || !out->pitch_deg || !out->yaw_deg || !out->heading_deg ||
        !out->inclination_deg || !out->field_ut || !out->status)
        return EC_ERR_NULL;
    if (n > 0 && (!accel_g || !mag_ut)) return EC_ERR_NULL;
    if (!cal_finite(cal)) return EC_ERR_NONFINITE;
#if EC_I_SCALAR_BATCH
    for (i = 0; i < n; ++i) {
        ec_attitude att;
        const float *a = accel_g + 3 * i, *mg = mag_ut + 3 * i;
        const ec_vec3 av = {a[0], a[1], a[2]}, mv = {mg[0], mg[1], mg[2]};
        const int32_t st = ec_compass_solve(frame, av, mv, cal, &att);
        out->roll_deg[i] = att.roll_deg;
        out->pitch_deg[i] = att.pitch_deg;
        out->yaw_deg[i] = att.yaw_deg;
        out->heading_deg[i] = att.heading_deg;
        out->inclination_deg[i] = att.inclination_deg;
        out->field_ut[i] = att.field_ut;
        out->status[i] = (uint8_t)st;
        ok += st == EC_COMPASS_OK;
        if (out->rotation) { /* element copies: a memcpy call costs more here */
            float *rot = out->rotation + 9 * i;
            const ec_mat3 *m = &att.rotation;
            rot[0] = m->m[0][0], rot[1] = m->m[0][1], rot[2] = m->m[0][2];
            rot[3] = m->m[1][0], rot[4] = m->m[1][1], rot[5] = m->m[1][2];
            rot[6] = m->m[2][0], rot[7] = m->m[2][1], rot[8] = m->m[2][2];
        }
        if (out->quaternion_wxyz) {
            float *q = out->quaternion_wxyz + 4 * i;
            q[0] = att.quaternion_wxyz[0], q[1] = att.quaternion_wxyz[1];
            q[2] = att.quaternion_wxyz[2], q[3] = att.quaternion_wxyz[3];
        }
    }
#else
    compass_scratch sc;
    size_t i0;
    int j;
    for (i0 = 0; i0 < n; i0 += EC_COMPASS_BLOCK) {
        const size_t m = n - i0 < EC_COMPASS_BLOCK ? n - i0 : EC_COMPASS_BLOCK;
        for (i = 0; i < m; ++i)
            for (j = 0; j < 3; ++j) {
                sc.a[j][i] = accel_g[3 * (i0 + i) + (size_t)j];
                sc.m[j][i] = mag_ut[3 * (i0 + i) + (size_t)j];
            }
        compass_block(frame, cal, cal != NULL, i0, m, &sc, out);
        for (i = 0; i < m; ++i) {
            ok += out->status[i0 + i] == EC_COMPASS_OK;
            if (out->rotation)
                for (j = 0; j < 9; ++j) out->rotation[9 * (i0 + i) + (size_t)j] = sc.r[j][i];
            if (out->quaternion_wxyz)
                for (j = 0; j < 4; ++j)
                    out->quaternion_wxyz[4 * (i0 + i) + (size_t)j] = sc.q[j][i];
        }
    }
#endif
    if (n_ok) *n_ok = ok;
    return EC_OK;
}

ec_compass_status ec_compass_solve(ec_frame frame, ec_vec3 accel_g, ec_vec3 mag_ut,
                                   const ec_calibration *cal, ec_attitude *out)
{
    /* a calibration with NaN or infinity makes the sample NONFINITE by itself */
    if (!out || !ec_i_frame_valid(frame)) return EC_COMPASS_NONFINITE;
    return (ec_compass_status)solve_frame(frame, cal, cal != NULL, accel_g.x, accel_g.y,
                                          accel_g.z, mag_ut.x, mag_ut.y, mag_ut.z, out);
}

ec_compass_status ec_compass_heading(ec_frame frame, ec_vec3 accel_g, ec_vec3 mag_ut,
                                     const ec_calibration *cal, float *heading_deg)
{
    float h = NAN;
    int32_t st = EC_COMPASS_NONFINITE;
    if (ec_i_frame_valid(frame))
        st = heading_frame(frame, cal, cal != NULL, accel_g.x, accel_g.y, accel_g.z, mag_ut.x,
                           mag_ut.y, mag_ut.z, &h);
    if (heading_deg) *heading_deg = h;
    return (ec_compass_status)st;
}

ec_compass_status ec_compass_tilt(ec_frame frame, ec_vec3 accel_g, float *roll_deg,
                                  float *pitch_deg)
{
    const float a2 = accel_g.x * accel_g.x + accel_g.y * accel_g.y + accel_g.z * accel_g.z;
    float roll = NAN, pitch = NAN, ia;
    int32_t lock;
    ec_compass_status st = EC_COMPASS_OK;
    /* a2 also overflows for a huge finite reading: then z would be 0 */
    if (!ec_i_frame_valid(frame) || !(a2 <= FLT_MAX))
        st = EC_COMPASS_NONFINITE;
    else if (a2 < EC_COMPASS_MIN_ACCEL_G * EC_COMPASS_MIN_ACCEL_G)
        st = EC_COMPASS_FREE_FALL;
    if (st == EC_COMPASS_OK) {
        ia = ec_i_gravity_sign(frame) / sqrtf(a2);
        ec_i_tilt_from_z(frame, accel_g.x * ia, accel_g.y * ia, accel_g.z * ia, &roll,
                        &pitch, &lock);
    }
    if (roll_deg) *roll_deg = roll;
    if (pitch_deg) *pitch_deg = pitch;
    return st;
}

ec_status ec_compass_tilt_batch(ec_frame frame, const float *accel_g, size_t n,
                                float *roll_deg, float *pitch_deg, uint8_t *status)
{
    size_t i;
    if (!ec_i_frame_valid(frame)) return EC_ERR_FRAME;
    if (n > 0 && (!accel_g || !roll_deg || !pitch_deg || !status)) return EC_ERR_NULL;
    for (i = 0; i < n; ++i) {
        ec_vec3 a;
        a.x = accel_g[3 * i];
        a.y = accel_g[3 * i + 1];
        a.z = accel_g[3 * i + 2];
        status[i] = (uint8_t)ec_compass_tilt(frame, a, &roll_deg[i], &pitch_deg[i]);
    }
    return EC_OK;
}
