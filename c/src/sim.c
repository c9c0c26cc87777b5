/*
 * Sensor simulation, note sections 2-3; the model and the draw order are
 * documented in ecompass/sim.h.
 *
 * Each batch call validates everything first, so that an error leaves the
 * outputs and the generator untouched. Then, block by block:
 *   pass 1 (sequential): orientations and noise from the generator streams,
 *          written straight into the caller's output arrays;
 *   pass 2 (branch-free, vectorisable): rotation, readings, counts.
 * The single-sample functions are the batch functions with n = 1, so batch
 * and scalar results agree bit for bit by construction (and tests check it).
 */
#include "ecompass/sim.h"

#include <math.h>

#include "counts_inline.h"
#include "frame_inline.h"
#include "mathf_inline.h"
#include "rng_inline.h"

/* Block length: the stack scratch is 48 * EC_SIM_BLOCK bytes (3 KB at the
 * default 64); define it smaller for a tight microcontroller stack. */
#ifndef EC_SIM_BLOCK
#if defined(__ARM_ARCH_PROFILE) && __ARM_ARCH_PROFILE == 'M'
/* No SIMD on Cortex-M: blocks only cost stack (3.5 KB worst case per sample
 * at 64, 432 B at 1) and instructions (1800 vs 1719 per sample, M4F). */
#define EC_SIM_BLOCK 1u
#else
#define EC_SIM_BLOCK 64u
#endif
#endif

/* Plausibility bounds that keep every product finite. */
#define EC_SIM_MAX_FIELD_UT 1.0e6f
#define EC_SIM_MAX_HARD_IRON_UT 1.0e6f
#define EC_SIM_MAX_SOFT_IRON 1.0e6f
#define EC_SIM_MAX_NOISE 1.0e6f
#define EC_SIM_MAX_SCALE 1.0e9f

const ec_sim_config EC_SIM_CONFIG_DEFAULT = {
    .field_ut = 50.0f,
    .inclination_deg = 50.0f,
    .hard_iron_ut = {.x = 0.0f, .y = 0.0f, .z = 0.0f},
    .soft_iron = {.m = {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}},
    .counts_per_g = 4096.0f,
    .counts_per_ut = 10.0f,
    .accel_noise_g = 0.0f,
    .mag_noise_ut = 0.0f,
};

/* Per-call constants of pass 2. */
typedef struct {
    float field_h, field_z; /* B_r = field_h * (horizontal axis) + field_z * z */
    float gsign;            /* G_r = (0, 0, gsign) */
    float w[9], v[3];
    float cpg, cput;
    float sig_a, sig_m;
    int noisy;
} sim_consts;

/* Scratch of one block in structure-of-arrays form: unit-stride loops are
 * the ones GCC vectorises on baseline x86-64 (SSE2). Stack: 48 B/sample. */
typedef struct {
    float g[3][EC_SIM_BLOCK];  /* accelerometer, g */
    float b[3][EC_SIM_BLOCK];  /* magnetometer, uT */
    float gc[3][EC_SIM_BLOCK]; /* accelerometer counts, as float */
    float bc[3][EC_SIM_BLOCK]; /* magnetometer counts, as float */
} sim_scratch;

static int in_bounds(float x, float bound) { return x >= -bound && x <= bound; }

ec_status ec_sim_rng_seed(ec_sim_rng *rng, uint64_t seed)
{
    uint64_t sm = seed;
    if (!rng) return EC_ERR_NULL;
    ec_rng_seed_splitmix(&rng->orient, &sm);
    ec_rng_seed_splitmix(&rng->noise, &sm);
    return EC_OK;
}

ec_status ec_sim_check_config(ec_frame frame, const ec_sim_config *c)
{
    const float(*w)[3];
    float det, n0, n1, n2;
    int i, j;
    if (!c) return EC_ERR_NULL;
    if (!ec_i_frame_valid(frame)) return EC_ERR_FRAME;
    if (!(c->field_ut > 0.0f && c->field_ut <= EC_SIM_MAX_FIELD_UT))
        return EC_ERR_FIELD;
    if (!(c->inclination_deg >= -90.0f && c->inclination_deg <= 90.0f))
        return EC_ERR_INCLINATION;
    if (!in_bounds(c->hard_iron_ut.x, EC_SIM_MAX_HARD_IRON_UT) ||
        !in_bounds(c->hard_iron_ut.y, EC_SIM_MAX_HARD_IRON_UT) ||
        !in_bounds(c->hard_iron_ut.z, EC_SIM_MAX_HARD_IRON_UT))
        return EC_ERR_HARD_IRON;
    w = c->soft_iron.m;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            if (!in_bounds(w[i][j], EC_SIM_MAX_SOFT_IRON)) return EC_ERR_SOFT_IRON;
    /* Singular W: |det| small against the Hadamard bound (product of the
     * row norms), a scale-free test of near-dependence of the rows. */
    det = w[0][0] * (w[1][1] * w[2][2] - w[1][2] * w[2][1]) -
          w[0][1] * (w[1][0] * w[2][2] - w[1][2] * w[2][0]) +
          w[0][2] * (w[1][0] * w[2][1] - w[1][1] * w[2][0]);
    n0 = sqrtf(w[0][0] * w[0][0] + w[0][1] * w[0][1] + w[0][2] * w[0][2]);
    n1 = sqrtf(w[1][0] * w[1][0] + w[1][1] * w[1][1] + w[1][2] * w[1][2]);
    n2 = sqrtf(w[2][0] * w[2][0] + w[2][1] * w[2][1] + w[2][2] * w[2][2]);
    if (!(fabsf(det) >= 1.0e-6f * n0 * n1 * n2) || !(n0 * n1 * n2 > 0.0f))
        return EC_ERR_SOFT_IRON;
    if (!(c->counts_per_g > 0.0f && c->counts_per_g <= EC_SIM_MAX_SCALE) ||
        !(c->counts_per_ut > 0.0f && c->counts_per_ut <= EC_SIM_MAX_SCALE))
        return EC_ERR_SCALE;
    if (!(c->accel_noise_g >= 0.0f && c->accel_noise_g <= EC_SIM_MAX_NOISE) ||
        !(c->mag_noise_ut >= 0.0f && c->mag_noise_ut <= EC_SIM_MAX_NOISE))
        return EC_ERR_NOISE;
    return EC_OK;
}

static int out_valid(const ec_sim_out *o)
{
    return o && o->roll_deg && o->pitch_deg && o->yaw_deg && o->heading_deg &&
           o->accel_g && o->mag_ut && o->accel_counts && o->mag_counts &&
           o->saturated;
}

static void prepare(ec_frame frame, const ec_sim_config *c, sim_consts *k)
{
    float sd, cd;
    int i;
    ec_i_sincos_deg(c->inclination_deg, &sd, &cd);
    k->field_h = c->field_ut * cd;
    /* eq. 5: +B sin(delta) on NED's down axis; eq. 7, 9: -B sin(delta) on ENU's up axis */
    k->field_z = frame == EC_FRAME_NED ? c->field_ut * sd : -c->field_ut * sd;
    k->gsign = ec_i_gravity_sign(frame);
    for (i = 0; i < 9; ++i) k->w[i] = c->soft_iron.m[i / 3][i % 3];
    k->v[0] = c->hard_iron_ut.x;
    k->v[1] = c->hard_iron_ut.y;
    k->v[2] = c->hard_iron_ut.z;
    k->cpg = c->counts_per_g;
    k->cput = c->counts_per_ut;
    k->sig_a = c->accel_noise_g;
    k->sig_m = c->mag_noise_ut;
    k->noisy = c->accel_noise_g > 0.0f || c->mag_noise_ut > 0.0f;
}

/* Pass 1, noise part: the six raw uniforms of sample i (three Box-Muller
 * pairs, rng.h) into the scratch slots of normals n0..n5 = g0 g1 g2 b0 b1 b2. */
static void draw_noise_uniforms(ec_rng *rng, sim_scratch *sc, size_t i)
{
    float *slot[6];
    int j;
    slot[0] = &sc->g[0][i];
    slot[1] = &sc->g[1][i];
    slot[2] = &sc->g[2][i];
    slot[3] = &sc->b[0][i];
    slot[4] = &sc->b[1][i];
    slot[5] = &sc->b[2][i];
    for (j = 0; j < 6; j += 2) {
        const uint32_t a = ec_i_rng_next(rng);
        const uint32_t b = ec_i_rng_next(rng);
        /* u1 in (0, 1] keeps the log finite; exact in float32 */
        *slot[j] = (float)((a >> 8) + 1u) * (1.0f / 16777216.0f);
        *slot[j + 1] = (float)(b >> 8) * (1.0f / 16777216.0f);
    }
}

/* Pass 1b (vectorised): Box-Muller on one pair of slots, in place:
 * (u1, u2) -> sigma0 r cos(2 pi u2), sigma1 r sin(2 pi u2). */
static void box_muller(float *restrict s0, float *restrict s1, float sigma0,
                       float sigma1, size_t m)
{
    size_t i;
    for (i = 0; i < m; ++i) {
        const float r = sqrtf(-2.0f * ec_i_logf(s0[i]));
        float sn, cs;
        ec_i_sincos_deg(360.0f * s1[i], &sn, &cs);
        s0[i] = sigma0 * (r * cs);
        s1[i] = sigma1 * (r * sn);
    }
}

static void noise_block(const sim_consts *k, sim_scratch *sc, size_t m)
{
    box_muller(sc->g[0], sc->g[1], k->sig_a, k->sig_a, m);
    box_muller(sc->g[2], sc->b[0], k->sig_a, k->sig_m, m);
    box_muller(sc->b[1], sc->b[2], k->sig_m, k->sig_m, m);
}

/* lo + span * u kept strictly below hi (float rounding can reach hi). */
static float span_draw(float lo, float span, float below_hi, float u)
{
    const float a = lo + span * u;
    return a > below_hi ? below_hi : a;
}

/* Largest float32 below 90, 180 and 360 deg. */
#define EC_BELOW_90 (90.0f - 0x1p-17f)
#define EC_BELOW_180 (180.0f - 0x1p-16f)
#define EC_BELOW_360 (360.0f - 0x1p-15f)

/* Pass 1b of the uniform mode (vectorised): pass 1 stored x = 2u - 1; the
 * Haar middle angle in [-90, 90) has density proportional to cos, so it is
 * asin(x), kept below 90 (asin can round up to it). */
static void haar_half_block(float *restrict a, size_t m)
{
    size_t i;
    for (i = 0; i < m; ++i) {
        const float d = ec_i_asin_deg(a[i]);
        a[i] = d > EC_BELOW_90 ? EC_BELOW_90 : d;
    }
}

/* Same for a middle angle in [-180, 180), density proportional to |cos|:
 * pass 1 stored v = 4u; k = (v >= 2) picks the half, p = asin(v - 2k - 1),
 * angle = k ? 180 - p : p, wrapped into [-180, 180). */
static void haar_full_block(float *restrict a, size_t m)
{
    size_t i;
    for (i = 0; i < m; ++i) {
        const float v = a[i];
        const int32_t k = v >= 2.0f;
        const float p = ec_i_asin_deg(v - (k ? 3.0f : 1.0f));
        const float d = k ? 180.0f - p : p;
        a[i] = d >= 180.0f ? d - 360.0f : d;
    }
}

/* Pass 1: three uniforms in the order u_roll, u_pitch, u_yaw. In the uniform
 * mode the middle angle is left as 2u - 1 (or 4u) for the Haar block pass. */
static void draw_orientation(ec_frame frame, ec_orient_mode mode, ec_rng *rng,
                             float *roll, float *pitch, float *yaw)
{
    const float ur = ec_i_rng_uniform(rng);
    const float up = ec_i_rng_uniform(rng);
    const float uy = ec_i_rng_uniform(rng);
    const int haar = mode == EC_ORIENT_UNIFORM;
    *yaw = span_draw(0.0f, 360.0f, EC_BELOW_360, uy);
    if (frame == EC_FRAME_NED) { /* roll full circle, pitch restricted */
        *roll = span_draw(-180.0f, 360.0f, EC_BELOW_180, ur);
        *pitch = haar ? 2.0f * up - 1.0f : span_draw(-90.0f, 180.0f, EC_BELOW_90, up);
    } else { /* Android, Windows 8: roll restricted, pitch full circle */
        if (haar && frame == EC_FRAME_ANDROID) {
            *roll = 2.0f * ur - 1.0f; /* Android's middle rotation: roll, about y */
            *pitch = span_draw(-180.0f, 360.0f, EC_BELOW_180, up);
        } else if (haar) {
            *roll = span_draw(-90.0f, 180.0f, EC_BELOW_90, ur);
            *pitch = 4.0f * up; /* Windows 8's middle rotation: pitch, about x */
        } else {
            *roll = span_draw(-90.0f, 180.0f, EC_BELOW_90, ur);
            *pitch = span_draw(-180.0f, 360.0f, EC_BELOW_180, up);
        }
    }
}

/* Pass 2a: readings and counts of m samples, SoA. frame and noisy are
 * constants after inlining, so each case is a straight-line loop. */
static EC_I_HOT_INLINE void physics_kernel(
    ec_frame frame, int noisy, const sim_consts *k, size_t m,
    const float *restrict roll, const float *restrict pitch,
    const float *restrict yaw, sim_scratch *restrict sc,
    uint8_t *restrict sat_out)
{
    const int ned = frame == EC_FRAME_NED;
    const float gs = k->gsign, fh = k->field_h, fz = k->field_z;
    const float w0 = k->w[0], w1 = k->w[1], w2 = k->w[2], w3 = k->w[3];
    const float w4 = k->w[4], w5 = k->w[5], w6 = k->w[6], w7 = k->w[7];
    const float w8 = k->w[8], v0 = k->v[0], v1 = k->v[1], v2 = k->v[2];
    const float cpg = k->cpg, cput = k->cput;
    size_t i;
    for (i = 0; i < m; ++i) {
        float sr, cr, sp, cp, sy, cy, r[9];
        float g0, g1, g2, b0, b1, b2, m0, m1, m2, sat = 0.0f;
        ec_i_sincos_deg(roll[i], &sr, &cr);
        ec_i_sincos_deg(pitch[i], &sp, &cp);
        ec_i_sincos_deg(yaw[i], &sy, &cy);
        ec_i_rotation_sc(frame, sr, cr, sp, cp, sy, cy, r);
        /* eq. 10-15: G_p = R G_r = gsign * (third column of R) */
        g0 = gs * r[2];
        g1 = gs * r[5];
        g2 = gs * r[8];
        /* eq. 16-24: B_c = R B_r; north is column 0 (NED) or 1 (ENU) */
        b0 = fh * (ned ? r[0] : r[1]) + fz * r[2];
        b1 = fh * (ned ? r[3] : r[4]) + fz * r[5];
        b2 = fh * (ned ? r[6] : r[7]) + fz * r[8];
        /* eq. 25: B_p = W B_c + V */
        m0 = w0 * b0 + w1 * b1 + w2 * b2 + v0;
        m1 = w3 * b0 + w4 * b1 + w5 * b2 + v1;
        m2 = w6 * b0 + w7 * b1 + w8 * b2 + v2;
        if (noisy) { /* pass 1 left sigma * N(0,1) in the scratch */
            g0 += sc->g[0][i];
            g1 += sc->g[1][i];
            g2 += sc->g[2][i];
            m0 += sc->b[0][i];
            m1 += sc->b[1][i];
            m2 += sc->b[2][i];
        }
        sc->g[0][i] = g0;
        sc->g[1][i] = g1;
        sc->g[2][i] = g2;
        sc->b[0][i] = m0;
        sc->b[1][i] = m1;
        sc->b[2][i] = m2;
        sc->gc[0][i] = ec_i_round_clamp16(g0 * cpg, &sat);
        sc->gc[1][i] = ec_i_round_clamp16(g1 * cpg, &sat);
        sc->gc[2][i] = ec_i_round_clamp16(g2 * cpg, &sat);
        sc->bc[0][i] = ec_i_round_clamp16(m0 * cput, &sat);
        sc->bc[1][i] = ec_i_round_clamp16(m1 * cput, &sat);
        sc->bc[2][i] = ec_i_round_clamp16(m2 * cput, &sat);
        sat_out[i] = (uint8_t)(sat > 0.0f);
    }
}

/* Pass 2b: interleave the block into the caller's (n, 3) arrays. */
static void scatter(const sim_scratch *sc, const ec_sim_out *o, size_t i0,
                    size_t m)
{
    size_t i;
    int j;
    for (i = 0; i < m; ++i)
        for (j = 0; j < 3; ++j) {
            o->accel_g[3 * (i0 + i) + (size_t)j] = sc->g[j][i];
            o->mag_ut[3 * (i0 + i) + (size_t)j] = sc->b[j][i];
            o->accel_counts[3 * (i0 + i) + (size_t)j] = (int16_t)(int32_t)sc->gc[j][i];
            o->mag_counts[3 * (i0 + i) + (size_t)j] = (int16_t)(int32_t)sc->bc[j][i];
        }
}

static EC_I_HOT_INLINE void physics_block(ec_frame frame, int noisy,
                                         const sim_consts *k,
                                         const ec_sim_out *o, size_t i0,
                                         size_t m, sim_scratch *sc)
{
    physics_kernel(frame, noisy, k, m, o->roll_deg + i0, o->pitch_deg + i0,
                   o->yaw_deg + i0, sc, o->saturated + i0);
    scatter(sc, o, i0, m);
}

static void physics(ec_frame frame, const sim_consts *k, const ec_sim_out *o,
                    size_t i0, size_t m, sim_scratch *sc)
{
    /* One switch; each case is a specialised copy of the same loop. */
    switch (frame) {
    case EC_FRAME_NED:
        if (k->noisy) physics_block(EC_FRAME_NED, 1, k, o, i0, m, sc);
        else physics_block(EC_FRAME_NED, 0, k, o, i0, m, sc);
        break;
    case EC_FRAME_ANDROID:
        if (k->noisy) physics_block(EC_FRAME_ANDROID, 1, k, o, i0, m, sc);
        else physics_block(EC_FRAME_ANDROID, 0, k, o, i0, m, sc);
        break;
    case EC_FRAME_WIN8:
        if (k->noisy) physics_block(EC_FRAME_WIN8, 1, k, o, i0, m, sc);
        else physics_block(EC_FRAME_WIN8, 0, k, o, i0, m, sc);
        break;
    }
}

ec_status ec_sim_batch_angles(ec_frame frame, const ec_sim_config *config,
                              const float *roll_deg, const float *pitch_deg,
                              const float *yaw_deg, size_t n,
                              ec_sim_rng *rng, const ec_sim_out *out)
{
    sim_consts k;
    sim_scratch sc;
    size_t i, i0;
    ec_status st = ec_sim_check_config(frame, config);
    if (st != EC_OK) return st;
    if (n == 0) return EC_OK;
    if (!roll_deg || !pitch_deg || !yaw_deg || !out_valid(out)) return EC_ERR_NULL;
    prepare(frame, config, &k);
    if (k.noisy && !rng) return EC_ERR_NULL;
    for (i = 0; i < n; ++i)
        if (!ec_i_angle_valid(roll_deg[i]) || !ec_i_angle_valid(pitch_deg[i]) ||
            !ec_i_angle_valid(yaw_deg[i]))
            return EC_ERR_ANGLE;
    for (i0 = 0; i0 < n; i0 += EC_SIM_BLOCK) {
        const size_t m = n - i0 < EC_SIM_BLOCK ? n - i0 : EC_SIM_BLOCK;
        for (i = i0; i < i0 + m; ++i) {
            const float yaw = yaw_deg[i];
            out->roll_deg[i] = roll_deg[i];
            out->pitch_deg[i] = pitch_deg[i];
            out->yaw_deg[i] = yaw;
            out->heading_deg[i] = ec_i_heading_deg(frame, yaw);
            if (k.noisy)
                draw_noise_uniforms(&rng->noise, &sc, i - i0);
        }
        if (k.noisy) noise_block(&k, &sc, m);
        physics(frame, &k, out, i0, m, &sc);
    }
    return EC_OK;
}

ec_status ec_sim_batch_random(ec_frame frame, const ec_sim_config *config,
                              ec_orient_mode mode, size_t n, ec_sim_rng *rng,
                              const ec_sim_out *out)
{
    sim_consts k;
    sim_scratch sc;
    size_t i, i0;
    ec_status st = ec_sim_check_config(frame, config);
    if (st != EC_OK) return st;
    if (mode != EC_ORIENT_EULER && mode != EC_ORIENT_UNIFORM) return EC_ERR_MODE;
    if (!rng) return EC_ERR_NULL;
    if (n == 0) return EC_OK;
    if (!out_valid(out)) return EC_ERR_NULL;
    prepare(frame, config, &k);
    for (i0 = 0; i0 < n; i0 += EC_SIM_BLOCK) {
        const size_t m = n - i0 < EC_SIM_BLOCK ? n - i0 : EC_SIM_BLOCK;
        for (i = i0; i < i0 + m; ++i) {
            draw_orientation(frame, mode, &rng->orient, &out->roll_deg[i],
                             &out->pitch_deg[i], &out->yaw_deg[i]);
            out->heading_deg[i] = ec_i_heading_deg(frame, out->yaw_deg[i]);
            if (k.noisy)
                draw_noise_uniforms(&rng->noise, &sc, i - i0);
        }
        if (mode == EC_ORIENT_UNIFORM) {
            if (frame == EC_FRAME_NED) haar_half_block(out->pitch_deg + i0, m);
            else if (frame == EC_FRAME_ANDROID) haar_half_block(out->roll_deg + i0, m);
            else haar_full_block(out->pitch_deg + i0, m);
        }
        if (k.noisy) noise_block(&k, &sc, m);
        physics(frame, &k, out, i0, m, &sc);
    }
    return EC_OK;
}

static void reading_out(ec_sim_reading *r, ec_sim_out *o)
{
    o->roll_deg = &r->roll_deg;
    o->pitch_deg = &r->pitch_deg;
    o->yaw_deg = &r->yaw_deg;
    o->heading_deg = &r->heading_deg;
    o->accel_g = r->accel_g;
    o->mag_ut = r->mag_ut;
    o->accel_counts = r->accel_counts;
    o->mag_counts = r->mag_counts;
    o->saturated = &r->saturated;
}

ec_status ec_sim_sample(ec_frame frame, const ec_sim_config *config,
                        float roll_deg, float pitch_deg, float yaw_deg,
                        ec_sim_rng *rng, ec_sim_reading *reading)
{
    ec_sim_out o;
    if (!reading) return EC_ERR_NULL;
    reading_out(reading, &o);
    return ec_sim_batch_angles(frame, config, &roll_deg, &pitch_deg, &yaw_deg,
                               1, rng, &o);
}

ec_status ec_sim_random_sample(ec_frame frame, const ec_sim_config *config,
                               ec_orient_mode mode, ec_sim_rng *rng,
                               ec_sim_reading *reading)
{
    ec_sim_out o;
    if (!reading) return EC_ERR_NULL;
    reading_out(reading, &o);
    return ec_sim_batch_random(frame, config, mode, 1, rng, &o);
}
