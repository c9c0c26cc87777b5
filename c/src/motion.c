/* Motion as time series; the trajectories and their draws are specified in
 * ecompass/motion.h (and docs/simulation.md). Everything in float32 degrees
 * through the core's exactly reduced sin/cos, so the host and the
 * Cortex-M4F produce the same trajectory. */
#include "ecompass/motion.h"

#include <math.h>

#include "ecompass/compass.h"
#include "ecompass/rng.h"
#include "frame_inline.h"
#include "mathf_inline.h"
#include "rng_inline.h"

#define N_WAVES 18  /* handheld: 6 waves of 3 components */

typedef struct {
    uint32_t phase_q, step_q; /* 2^-32 cycles: at k = 0, per sample */
} wave;

typedef struct {
    ec_motion_kind kind;
    uint32_t n;
    float odr_hz, hold_s;
    float roll0, pitch0, yaw0;
    wave w[N_WAVES];
    ec_rng rng;     /* vehicle: the turn signs, drawn as segments start */
    int32_t segment, quarter, sign;
    int enu;        /* six-pose: the reference is east, north, up (else NED) */
} motion_state;

/* The six poses' (roll, pitch), deg, in a NED reference: x, y, z down then
 * up, as the note's procedure (4.2-4.3): y north for the x poses, x north
 * for the others, so that a pose and its opposite differ by a 180 deg turn
 * about north. */
static const float SIX_POSES[6][2] = {
    {-90.0f, -90.0f}, {90.0f, 90.0f}, {90.0f, 0.0f}, {-90.0f, 0.0f}, {0.0f, 0.0f}, {180.0f, 0.0f}};

static void draw_wave(motion_state *s, int i, float lo, float hi)
{
    const float f = lo + (hi - lo) * ec_i_rng_uniform(&s->rng);
    float x = f / s->odr_hz;
    x -= floorf(x);  /* [0, 1): its product with 2^32 fits a uint32 */
    s->w[i].phase_q = ec_i_rng_next(&s->rng) & 0xFFFFFF00u;
    s->w[i].step_q = (uint32_t)(x * 4294967296.0f);
}

/* The angle of wave i at sample k, deg in [0, 360). */
static float wave_deg(const motion_state *s, int i, uint32_t k)
{
    const uint32_t q = s->w[i].phase_q + k * s->w[i].step_q; /* mod 2^32 */
    return (float)(q >> 8) * (360.0f / 16777216.0f);
}

/* W(a; .) over waves i0 .. i0 + 2. */
static float wave_sum(const motion_state *s, int i0, float amp, uint32_t k)
{
    float sum = 0.0f, sn, cs;
    int j;
    for (j = 0; j < 3; ++j) {
        ec_i_sincos_deg(wave_deg(s, i0 + j, k), &sn, &cs);
        sum += sn;
    }
    return amp * (1.0f / 3.0f) * sum;
}

static void mat_mul(const ec_mat3 *a, const ec_mat3 *b, ec_mat3 *out)
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            out->m[i][j] = a->m[i][0] * b->m[0][j] + a->m[i][1] * b->m[1][j] +
                           a->m[i][2] * b->m[2][j];
}

/* a b^T */
static void mat_mul_t(const ec_mat3 *a, const ec_mat3 *b, ec_mat3 *out)
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            out->m[i][j] = a->m[i][0] * b->m[j][0] + a->m[i][1] * b->m[j][1] +
                           a->m[i][2] * b->m[j][2];
}

/* E(r, p, y) = Rx(r) Ry(p) Rz(y), passive, deg. */
static void euler(float r, float p, float y, ec_mat3 *out)
{
    float sr, cr, sp, cp, sy, cy;
    ec_i_sincos_deg(r, &sr, &cr);
    ec_i_sincos_deg(p, &sp, &cp);
    ec_i_sincos_deg(y, &sy, &cy);
    out->m[0][0] = cp * cy;                 out->m[0][1] = cp * sy;                 out->m[0][2] = -sp;
    out->m[1][0] = sr * sp * cy - cr * sy;  out->m[1][1] = sr * sp * sy + cr * cy;  out->m[1][2] = sr * cp;
    out->m[2][0] = cr * sp * cy + sr * sy;  out->m[2][1] = cr * sp * sy - sr * cy;  out->m[2][2] = cr * cp;
}

/* exp([a theta]x) for a unit axis, from sin and cos of theta (Rodrigues). */
static void axis_angle(const float a[3], float sn, float cs, ec_mat3 *out)
{
    const float k[3][3] = {{0.0f, -a[2], a[1]}, {a[2], 0.0f, -a[0]}, {-a[1], a[0], 0.0f}};
    const float c1 = 1.0f - cs;
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            const float kk = k[i][0] * k[0][j] + k[i][1] * k[1][j] + k[i][2] * k[2][j];
            out->m[i][j] = (i == j ? 1.0f : 0.0f) + sn * k[i][j] + c1 * kk;
        }
}

/* The rotation vector of m as a unit axis and an angle in [0, 180] deg;
 * beyond 90 deg the axis comes from the symmetric part (stable up to 180). */
static float rotvec(const ec_mat3 *m, float axis[3])
{
    const float v[3] = {m->m[2][1] - m->m[1][2], m->m[0][2] - m->m[2][0],
                        m->m[1][0] - m->m[0][1]};
    const float s2 = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);  /* 2 sin */
    const float c2 = m->m[0][0] + m->m[1][1] + m->m[2][2] - 1.0f;    /* 2 cos */
    const float deg = ec_i_atan2_deg(s2, c2);
    int i;
    if (c2 >= 0.0f) {
        for (i = 0; i < 3; ++i) axis[i] = s2 > 0.0f ? v[i] / s2 : 0.0f;
    } else {
        /* S = (m + m^T) / 2 = cos I + (1 - cos) a a^T: the column with the
         * largest diagonal of a a^T, signed like v (v = 2 sin a) */
        const float cs = 0.5f * c2, d = 1.0f - cs;
        float aa[3], dot = 0.0f, norm;
        int j = 0;
        for (i = 0; i < 3; ++i) aa[i] = (m->m[i][i] - cs) / d;
        if (aa[1] > aa[j]) j = 1;
        if (aa[2] > aa[j]) j = 2;
        for (i = 0; i < 3; ++i)
            axis[i] = (i == j) ? aa[j] : 0.5f * (m->m[i][j] + m->m[j][i]) / d;
        norm = sqrtf(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
        for (i = 0; i < 3; ++i) {
            axis[i] /= norm;
            dot += axis[i] * v[i];
        }
        /* at 180 deg (v is rounding noise) either sign is the same turn:
         * take the one whose largest component, axis[j], is positive */
        if (s2 > 1.0e-4f ? dot < 0.0f : axis[j] < 0.0f)
            for (i = 0; i < 3; ++i) axis[i] = -axis[i];
    }
    return deg;
}

/* Pose j's R in the trajectory's reference: the NED one, or R C for east,
 * north, up (C maps ENU to NED coordinates: N = y, E = x, D = -z). */
static void six_pose_at(const motion_state *s, int j, ec_mat3 *out)
{
    ec_mat3 e;
    int i;
    euler(SIX_POSES[j][0], SIX_POSES[j][1], 0.0f, &e);
    if (!s->enu) {
        *out = e;
        return;
    }
    for (i = 0; i < 3; ++i)
        out->m[i][0] = e.m[i][1], out->m[i][1] = e.m[i][0], out->m[i][2] = -e.m[i][2];
}

static void six_pose(const motion_state *s, float t, ec_mat3 *out)
{
    const float period = s->hold_s + 1.0f;
    int j = (int)(t / period);
    float frac;
    ec_mat3 a, b, rel, turn;
    float axis[3], deg, sn, cs;
    if (j > 5) j = 5;
    six_pose_at(s, j, &a);
    frac = t - (float)j * period - s->hold_s;
    if (j == 5 || !(frac > 0.0f)) {
        *out = a;
        return;
    }
    if (frac > 1.0f) frac = 1.0f;
    six_pose_at(s, j + 1, &b);
    mat_mul_t(&b, &a, &rel);
    deg = rotvec(&rel, axis);
    ec_i_sincos_deg(frac * deg, &sn, &cs);
    axis_angle(axis, sn, cs, &turn);
    mat_mul(&turn, &a, out);
}

static void dance(const motion_state *s, uint32_t k, ec_mat3 *out)
{
    const float v = (float)k / (float)(s->n - 1u);
    const float z = 0.99f - 1.98f * v;
    const float sz = sqrtf(1.0f - z * z);
    float sa, ca, ss, cs;
    ec_mat3 tilt, spin;
    float axis[3];
    ec_i_sincos_deg(wave_deg(s, 1, k), &sa, &ca);  /* az0 + 2880 v, exact phase */
    axis[0] = -sa, axis[1] = ca, axis[2] = 0.0f;  /* e_z x d / |e_z x d| */
    axis_angle(axis, sz, z, &tilt);
    ec_i_sincos_deg(wave_deg(s, 0, k), &ss, &cs);
    spin.m[0][0] = cs, spin.m[0][1] = ss, spin.m[0][2] = 0.0f;
    spin.m[1][0] = -ss, spin.m[1][1] = cs, spin.m[1][2] = 0.0f;
    spin.m[2][0] = 0.0f, spin.m[2][1] = 0.0f, spin.m[2][2] = 1.0f;
    mat_mul(&tilt, &spin, out);
}

/* R_k; for the vehicle, k must not decrease between calls. */
static void rotation_at(motion_state *s, uint32_t k, ec_mat3 *out)
{
    const float t = (float)k / s->odr_hz;
    switch (s->kind) {
    case EC_MOTION_STATIC:
        euler(s->roll0, s->pitch0, s->yaw0, out);
        return;
    case EC_MOTION_SIX_POSE:
        six_pose(s, t, out);
        return;
    case EC_MOTION_DANCE:
        dance(s, k, out);
        return;
    case EC_MOTION_HANDHELD:
        euler(wave_sum(s, 0, 58.0f, k) + wave_sum(s, 3, 0.2f, k),
              wave_sum(s, 6, 58.0f, k) + wave_sum(s, 9, 0.2f, k),
              s->yaw0 + wave_sum(s, 12, 170.0f, k) + wave_sum(s, 15, 0.2f, k), out);
        return;
    default: { /* EC_MOTION_VEHICLE */
        const int32_t seg = (int32_t)(t * 0.1f);
        float yaw;
        while (s->segment < seg) {  /* segments start in order, each once */
            if (s->segment & 1) s->quarter = (s->quarter + s->sign) & 3;
            ++s->segment;
            if (s->segment & 1) s->sign = ec_i_rng_uniform(&s->rng) < 0.5f ? -1 : 1;
        }
        yaw = s->yaw0 + 90.0f * (float)s->quarter;
        if (seg & 1) yaw += 90.0f * (float)s->sign * (t - 10.0f * (float)seg) * 0.1f;
        euler(wave_sum(s, 0, 4.0f, k), wave_sum(s, 3, 4.0f, k), yaw, out);
        return;
    }
    }
}

static void init(motion_state *s, ec_motion_kind kind, uint32_t n, float odr_hz, float hold_s,
                 uint64_t seed)
{
    uint64_t sm = seed;
    int i;
    s->kind = kind, s->n = n, s->odr_hz = odr_hz, s->hold_s = hold_s;
    s->roll0 = s->pitch0 = s->yaw0 = 0.0f;
    s->segment = 0, s->quarter = 0, s->sign = 1;
    for (i = 0; i < 3; ++i) ec_rng_seed_splitmix(&s->rng, &sm); /* o5, o6 are the sensor's */
    ec_rng_seed_splitmix(&s->rng, &sm);                          /* o7, o8 */
    switch (kind) {
    case EC_MOTION_STATIC:
        s->roll0 = -180.0f + 360.0f * ec_i_rng_uniform(&s->rng);
        s->pitch0 = -90.0f + 180.0f * ec_i_rng_uniform(&s->rng);
        s->yaw0 = -180.0f + 360.0f * ec_i_rng_uniform(&s->rng);
        break;
    case EC_MOTION_DANCE: { /* az: 8 turns over the n - 1 steps from az0 */
        float x = 8.0f / (float)(n - 1u);
        x -= floorf(x);
        s->w[1].phase_q = ec_i_rng_next(&s->rng) & 0xFFFFFF00u;
        s->w[1].step_q = (uint32_t)(x * 4294967296.0f);
        draw_wave(s, 0, 0.1f, 0.1f);
        break;
    }
    case EC_MOTION_HANDHELD:
        for (i = 0; i < 12; i += 6) {  /* roll, then pitch: slow waves, tremor */
            draw_wave(s, i, 0.02f, 0.15f), draw_wave(s, i + 1, 0.02f, 0.15f);
            draw_wave(s, i + 2, 0.02f, 0.15f);
            draw_wave(s, i + 3, 8.0f, 12.0f), draw_wave(s, i + 4, 8.0f, 12.0f);
            draw_wave(s, i + 5, 8.0f, 12.0f);
        }
        s->yaw0 = -180.0f + 360.0f * ec_i_rng_uniform(&s->rng);
        for (i = 12; i < 15; ++i) draw_wave(s, i, 0.005f, 0.03f);
        for (i = 15; i < 18; ++i) draw_wave(s, i, 8.0f, 12.0f);
        break;
    case EC_MOTION_VEHICLE:
        s->yaw0 = -180.0f + 360.0f * ec_i_rng_uniform(&s->rng);
        for (i = 0; i < 6; ++i) draw_wave(s, i, 0.05f, 0.3f);
        break;
    default: /* EC_MOTION_SIX_POSE: no draws */
        break;
    }
}

/* The frame's angles of R: the eCompass on R G_r and R B_r (delta 50 deg). */
static ec_status angles(ec_frame frame, const ec_mat3 *r, float *roll, float *pitch, float *yaw)
{
    const float c50 = 0.642787609686539f, s50 = 0.766044443118978f;
    const float gz = frame == EC_FRAME_WIN8 ? -1.0f : 1.0f;
    const float br[3] = {frame == EC_FRAME_NED ? c50 : 0.0f, frame == EC_FRAME_NED ? 0.0f : c50,
                         frame == EC_FRAME_NED ? s50 : -s50};
    ec_vec3 g, b;
    ec_attitude att;
    g.x = r->m[0][2] * gz, g.y = r->m[1][2] * gz, g.z = r->m[2][2] * gz;
    b.x = r->m[0][0] * br[0] + r->m[0][1] * br[1] + r->m[0][2] * br[2];
    b.y = r->m[1][0] * br[0] + r->m[1][1] * br[1] + r->m[1][2] * br[2];
    b.z = r->m[2][0] * br[0] + r->m[2][1] * br[1] + r->m[2][2] * br[2];
    if (ec_compass_solve(frame, g, b, NULL, &att) != EC_COMPASS_OK) return EC_ERR_NUMERIC;
    *roll = att.roll_deg, *pitch = att.pitch_deg, *yaw = att.yaw_deg;
    return EC_OK;
}

ec_status ec_motion_trajectory(ec_motion_kind kind, ec_frame frame, uint32_t n, float odr_hz,
                               float hold_s, uint64_t seed, const ec_motion_out *out)
{
    motion_state s;
    ec_mat3 cur, next, step;
    float axis[3], deg;
    uint32_t k;
    int i;
    if (!out || !out->roll_deg || !out->pitch_deg || !out->yaw_deg || !out->rate_dps)
        return EC_ERR_NULL;
    if (!ec_i_frame_valid(frame)) return EC_ERR_FRAME;
    if ((unsigned)kind > (unsigned)EC_MOTION_VEHICLE) return EC_ERR_MOTION_KIND;
    if (n < 2u || !(odr_hz > 0.0f && odr_hz <= EC_MOTION_MAX_RATE_HZ) ||
        !(hold_s > 0.0f && hold_s <= EC_MOTION_MAX_HOLD_S))
        return EC_ERR_CONFIG;
    init(&s, kind, n, odr_hz, hold_s, seed);
    s.enu = frame != EC_FRAME_NED;
    rotation_at(&s, 0u, &cur);
    for (k = 0; k < n; ++k) {
        ec_status st = angles(frame, &cur, &out->roll_deg[k], &out->pitch_deg[k],
                              &out->yaw_deg[k]);
        if (st) return st;
        if (out->rotation)
            for (i = 0; i < 9; ++i) out->rotation[9u * k + (uint32_t)i] = cur.m[i / 3][i % 3];
        if (k + 1u < n) {
            rotation_at(&s, k + 1u, &next);
            mat_mul_t(&next, &cur, &step);  /* exp(-[w dt]x) */
            deg = rotvec(&step, axis);
            for (i = 0; i < 3; ++i) out->rate_dps[3u * k + (uint32_t)i] = -axis[i] * deg * odr_hz;
            cur = next;
        } else {
            for (i = 0; i < 3; ++i)
                out->rate_dps[3u * k + (uint32_t)i] = out->rate_dps[3u * (k - 1u) + (uint32_t)i];
        }
    }
    return EC_OK;
}

const char *ec_motion_kind_str(ec_motion_kind kind)
{
    switch (kind) {
    case EC_MOTION_STATIC: return "static";
    case EC_MOTION_SIX_POSE: return "six-pose";
    case EC_MOTION_DANCE: return "calibration-dance";
    case EC_MOTION_HANDHELD: return "handheld";
    case EC_MOTION_VEHICLE: return "vehicle";
    }
    return "unknown";
}
