/* Properties of the simulation, each against an expectation computed here
 * in double from first principles (elementary rotations), never from the core. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "reference.h"
#include "ecompass/sim.h"

#ifndef N_BIG /* the Cortex-M4F run sets a size its RAM holds */
#define N_BIG 200000
#endif

static const ec_frame FRAMES[3] = {EC_FRAME_NED, EC_FRAME_ANDROID, EC_FRAME_WIN8};

static void test_rotation_matches_table1(void)
{
    double worst = 0.0, worst_orth = 0.0, worst_det = 0.0;
    int fi, n, i, j, k;
    for (fi = 0; fi < 3; ++fi)
        for (n = 0; n < 2000; ++n) {
            const float roll = (float)(urand() * 720.0 - 360.0);
            const float pitch = (float)(urand() * 720.0 - 360.0);
            const float yaw = (float)(urand() * 720.0 - 360.0);
            ec_mat3 r;
            double e[3][3], det;
            CHECK(ec_frame_rotation(FRAMES[fi], roll, pitch, yaw, &r) == EC_OK);
            table1_rotation(FRAMES[fi], roll, pitch, yaw, e);
            for (i = 0; i < 3; ++i)
                for (j = 0; j < 3; ++j) {
                    double d = fabs((double)r.m[i][j] - e[i][j]), dot = 0.0;
                    if (d > worst) worst = d;
                    for (k = 0; k < 3; ++k) dot += (double)r.m[i][k] * r.m[j][k];
                    d = fabs(dot - (i == j ? 1.0 : 0.0));
                    if (d > worst_orth) worst_orth = d;
                }
            det = (double)r.m[0][0] * ((double)r.m[1][1] * r.m[2][2] - (double)r.m[1][2] * r.m[2][1]) -
                  (double)r.m[0][1] * ((double)r.m[1][0] * r.m[2][2] - (double)r.m[1][2] * r.m[2][0]) +
                  (double)r.m[0][2] * ((double)r.m[1][0] * r.m[2][1] - (double)r.m[1][1] * r.m[2][0]);
            if (fabs(det - 1.0) > worst_det) worst_det = fabs(det - 1.0);
        }
    CHECK(worst <= 1e-6);
    CHECK(worst_orth <= 1e-6);
    CHECK(worst_det <= 1e-6);
}

static void test_reading_invariants(void)
{
    /* |accel| = 1 g, |mag| = B with W = I and V = 0, accel.mag = s B sin(delta)
     * with s = +1 (NED: g_r.B_r = B sin d), -1 (Android: (0,0,1).(0,c,-s)),
     * +1 (Windows 8: (0,0,-1).(0,c,-s)). */
    const double sign[3] = {1.0, -1.0, 1.0};
    const float incl[4] = {50.0f, -60.0f, 0.0f, 89.0f};
    int fi, ii, n;
    for (fi = 0; fi < 3; ++fi)
        for (ii = 0; ii < 4; ++ii) {
            ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
            ec_sim_rng rng;
            cfg.inclination_deg = incl[ii];
            cfg.field_ut = 47.5f;
            ec_sim_rng_seed(&rng, (uint64_t)(fi * 10 + ii));
            for (n = 0; n < 500; ++n) {
                ec_sim_reading r;
                double na, nm, dot;
                CHECK(ec_sim_random_sample(FRAMES[fi], &cfg, (ec_orient_mode)(n & 1), &rng, &r) == EC_OK);
                na = sqrt((double)r.accel_g[0] * r.accel_g[0] + (double)r.accel_g[1] * r.accel_g[1] + (double)r.accel_g[2] * r.accel_g[2]);
                nm = sqrt((double)r.mag_ut[0] * r.mag_ut[0] + (double)r.mag_ut[1] * r.mag_ut[1] + (double)r.mag_ut[2] * r.mag_ut[2]);
                dot = (double)r.accel_g[0] * r.mag_ut[0] + (double)r.accel_g[1] * r.mag_ut[1] + (double)r.accel_g[2] * r.mag_ut[2];
                CHECK_NEAR(na, 1.0, 1e-6);
                CHECK_NEAR(nm, 47.5, 47.5 * 1e-6);
                CHECK_NEAR(dot, sign[fi] * 47.5 * sin(incl[ii] * PI / 180.0), 47.5 * 2e-6);
            }
        }
}

typedef struct {
    float roll[N_BIG], pitch[N_BIG], yaw[N_BIG], heading[N_BIG];
    float accel[3 * N_BIG], mag[3 * N_BIG];
    int16_t accel_c[3 * N_BIG], mag_c[3 * N_BIG];
    uint8_t sat[N_BIG];
} big_out;

static ec_sim_out view(big_out *b, size_t offset)
{
    ec_sim_out o;
    o.roll_deg = b->roll + offset;
    o.pitch_deg = b->pitch + offset;
    o.yaw_deg = b->yaw + offset;
    o.heading_deg = b->heading + offset;
    o.accel_g = b->accel + 3 * offset;
    o.mag_ut = b->mag + 3 * offset;
    o.accel_counts = b->accel_c + 3 * offset;
    o.mag_counts = b->mag_c + 3 * offset;
    o.saturated = b->sat + offset;
    return o;
}

static ec_sim_config noisy_config(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    cfg.hard_iron_ut.x = 120.0f;
    cfg.hard_iron_ut.y = -40.0f;
    cfg.hard_iron_ut.z = 300.0f;
    cfg.soft_iron.m[0][0] = 1.2f;
    cfg.soft_iron.m[0][1] = 0.05f;
    cfg.soft_iron.m[1][0] = 0.05f;
    cfg.soft_iron.m[2][2] = 0.8f;
    cfg.accel_noise_g = 0.01f;
    cfg.mag_noise_ut = 0.5f;
    return cfg;
}

static void test_batch_equals_scalar(big_out *a, big_out *b)
{
    const size_t n = 5000;
    int fi, mode;
    for (fi = 0; fi < 3; ++fi)
        for (mode = 0; mode < 2; ++mode) {
            const ec_sim_config cfg = noisy_config();
            ec_sim_rng r1, r2, r3;
            ec_sim_out o1 = view(a, 0), o3;
            size_t i;
            int same = 1;
            ec_sim_rng_seed(&r1, 99u);
            ec_sim_rng_seed(&r2, 99u);
            ec_sim_rng_seed(&r3, 99u);
            CHECK(ec_sim_batch_random(FRAMES[fi], &cfg, (ec_orient_mode)mode, n, &r1, &o1) == EC_OK);
            for (i = 0; i < n; ++i) {
                ec_sim_reading r;
                ec_sim_random_sample(FRAMES[fi], &cfg, (ec_orient_mode)mode, &r2, &r);
                same &= r.roll_deg == a->roll[i] && r.pitch_deg == a->pitch[i] &&
                        r.yaw_deg == a->yaw[i] && r.heading_deg == a->heading[i] &&
                        memcmp(r.accel_g, a->accel + 3 * i, sizeof r.accel_g) == 0 &&
                        memcmp(r.mag_ut, a->mag + 3 * i, sizeof r.mag_ut) == 0 &&
                        memcmp(r.accel_counts, a->accel_c + 3 * i, sizeof r.accel_counts) == 0 &&
                        memcmp(r.mag_counts, a->mag_c + 3 * i, sizeof r.mag_counts) == 0 &&
                        r.saturated == a->sat[i];
            }
            CHECK(same);
            /* Split into calls of 1, 300 and the rest: the same stream. */
            o3 = view(b, 0);
            CHECK(ec_sim_batch_random(FRAMES[fi], &cfg, (ec_orient_mode)mode, 1, &r3, &o3) == EC_OK);
            o3 = view(b, 1);
            CHECK(ec_sim_batch_random(FRAMES[fi], &cfg, (ec_orient_mode)mode, 300, &r3, &o3) == EC_OK);
            o3 = view(b, 301);
            CHECK(ec_sim_batch_random(FRAMES[fi], &cfg, (ec_orient_mode)mode, n - 301, &r3, &o3) == EC_OK);
            CHECK(memcmp(a->mag, b->mag, 3 * n * sizeof(float)) == 0);
            CHECK(memcmp(a->yaw, b->yaw, n * sizeof(float)) == 0);
            CHECK(memcmp(a->accel_c, b->accel_c, 3 * n * sizeof(int16_t)) == 0);
            /* Given angles reproduce the random run's readings when the noise
             * stream is in the same state. */
            ec_sim_rng_seed(&r1, 99u);
            o3 = view(b, 0);
            CHECK(ec_sim_batch_angles(FRAMES[fi], &cfg, a->roll, a->pitch, a->yaw, n, &r1, &o3) == EC_OK);
            CHECK(memcmp(a->mag, b->mag, 3 * n * sizeof(float)) == 0);
            CHECK(memcmp(a->accel, b->accel, 3 * n * sizeof(float)) == 0);
        }
}

static void test_ranges(big_out *a)
{
    /* Table 1 half-open ranges. NED: roll [-180,180), pitch [-90,90);
     * Android, Win8: roll [-90,90), pitch [-180,180); yaw [0,360). */
    const float roll_lo[3] = {-180.0f, -90.0f, -90.0f}, roll_hi[3] = {180.0f, 90.0f, 90.0f};
    const float pitch_lo[3] = {-90.0f, -180.0f, -180.0f}, pitch_hi[3] = {90.0f, 180.0f, 180.0f};
    int fi, mode;
    for (fi = 0; fi < 3; ++fi)
        for (mode = 0; mode < 2; ++mode) {
            ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
            ec_sim_rng rng;
            ec_sim_out o = view(a, 0);
            size_t i;
            int ok = 1;
            double mean_roll = 0.0;
            ec_sim_rng_seed(&rng, 7u);
            CHECK(ec_sim_batch_random(FRAMES[fi], &cfg, (ec_orient_mode)mode, N_BIG, &rng, &o) == EC_OK);
            for (i = 0; i < N_BIG; ++i) {
                ok &= a->roll[i] >= roll_lo[fi] && a->roll[i] < roll_hi[fi];
                ok &= a->pitch[i] >= pitch_lo[fi] && a->pitch[i] < pitch_hi[fi];
                ok &= a->yaw[i] >= 0.0f && a->yaw[i] < 360.0f;
                ok &= a->heading[i] >= 0.0f && a->heading[i] < 360.0f;
                ok &= a->sat[i] == 0;
                mean_roll += a->roll[i];
            }
            CHECK(ok);
            /* A gross check of centring; the distributions are tested in pytest. */
            CHECK(fabs(mean_roll / N_BIG) < 1.0);
        }
}

static void test_heading_rule(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_reading r;
    CHECK(ec_sim_sample(EC_FRAME_WIN8, &cfg, 0.0f, 0.0f, 0.0f, NULL, &r) == EC_OK);
    CHECK(r.heading_deg == 0.0f); /* 360 - 0 reported as 0 */
    CHECK(ec_sim_sample(EC_FRAME_WIN8, &cfg, 0.0f, 0.0f, 90.0f, NULL, &r) == EC_OK);
    CHECK(r.heading_deg == 270.0f);
    CHECK(ec_sim_sample(EC_FRAME_NED, &cfg, 0.0f, 0.0f, -30.0f, NULL, &r) == EC_OK);
    CHECK(r.heading_deg == 330.0f);
    CHECK(r.yaw_deg == -30.0f); /* given angles are echoed unchanged */
    CHECK(ec_sim_sample(EC_FRAME_ANDROID, &cfg, 0.0f, 0.0f, 725.0f, NULL, &r) == EC_OK);
    CHECK(r.heading_deg == 5.0f);
}

static void test_counts(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_reading r;
    /* Flat NED: accel = (0, 0, 1) g; mag = (B cos d, 0, B sin d). */
    cfg.counts_per_g = 2.5f; /* 2.5 counts: ties go to even, 2 */
    CHECK(ec_sim_sample(EC_FRAME_NED, &cfg, 0.0f, 0.0f, 0.0f, NULL, &r) == EC_OK);
    CHECK(r.accel_counts[2] == 2);
    cfg.counts_per_g = 3.5f; /* 3.5 -> 4 */
    CHECK(ec_sim_sample(EC_FRAME_NED, &cfg, 0.0f, 0.0f, 0.0f, NULL, &r) == EC_OK);
    CHECK(r.accel_counts[2] == 4);
    CHECK(r.saturated == 0);
    cfg = EC_SIM_CONFIG_DEFAULT;
    cfg.hard_iron_ut.x = 4000.0f;  /* 40000 counts: saturates high */
    cfg.hard_iron_ut.y = -4000.0f; /* saturates low, never wraps */
    cfg.hard_iron_ut.z = 3276.0f;  /* below the limit */
    CHECK(ec_sim_sample(EC_FRAME_NED, &cfg, 0.0f, 0.0f, 0.0f, NULL, &r) == EC_OK);
    CHECK(r.mag_counts[0] == 32767);
    CHECK(r.mag_counts[1] == -32768);
    CHECK(r.saturated == 1);
    CHECK(r.mag_ut[0] > 4000.0f); /* the float reading is not clamped */
    cfg = EC_SIM_CONFIG_DEFAULT;
    cfg.counts_per_g = 40000.0f; /* accelerometer saturates too */
    CHECK(ec_sim_sample(EC_FRAME_WIN8, &cfg, 0.0f, 0.0f, 0.0f, NULL, &r) == EC_OK);
    CHECK(r.accel_counts[2] == -32768);
    CHECK(r.saturated == 1);
}

static void test_noise(big_out *a, big_out *b)
{
    /* Same seed with and without noise: the orientations agree (separate
     * streams), so the difference is the noise itself. */
    ec_sim_config clean = EC_SIM_CONFIG_DEFAULT, noisy = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng r1, r2;
    ec_sim_out o1 = view(a, 0), o2 = view(b, 0);
    double sa = 0.0, sm = 0.0, ma = 0.0;
    size_t i;
    noisy.accel_noise_g = 0.02f;
    noisy.mag_noise_ut = 0.7f;
    ec_sim_rng_seed(&r1, 3u);
    ec_sim_rng_seed(&r2, 3u);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &clean, EC_ORIENT_UNIFORM, N_BIG, &r1, &o1) == EC_OK);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &noisy, EC_ORIENT_UNIFORM, N_BIG, &r2, &o2) == EC_OK);
    CHECK(memcmp(a->yaw, b->yaw, sizeof a->yaw) == 0);
    for (i = 0; i < 3 * N_BIG; ++i) {
        const double da = (double)b->accel[i] - a->accel[i];
        const double dm = (double)b->mag[i] - a->mag[i];
        sa += da * da;
        sm += dm * dm;
        ma += da;
    }
    /* 600000 draws: the standard error of the variance is 0.2 % */
    CHECK_NEAR(sqrt(sa / (3.0 * N_BIG)), 0.02, 0.02 * 0.01);
    CHECK_NEAR(sqrt(sm / (3.0 * N_BIG)), 0.7, 0.7 * 0.01);
    CHECK_NEAR(ma / (3.0 * N_BIG), 0.0, 5.0 * 0.02 / sqrt(3.0 * N_BIG));
}

static void test_bad_input(big_out *a)
{
    ec_sim_rng rng, rng0;
    ec_sim_out o = view(a, 0);
    ec_sim_config cfg;
    float angles[3] = {0.0f, 0.0f, 0.0f};
    const float nan = strtof("nan", NULL), inf = strtof("inf", NULL);
    ec_sim_rng_seed(&rng, 1u);
    rng0 = rng;
    memset(a->mag, 0x7f, 30 * sizeof(float));
#define EXPECT_REFUSED(field_expr, status)                                          \
    do {                                                                            \
        cfg = EC_SIM_CONFIG_DEFAULT;                                                \
        field_expr;                                                                 \
        CHECK(ec_sim_check_config(EC_FRAME_NED, &cfg) == (status));                 \
        CHECK(ec_sim_batch_random(EC_FRAME_NED, &cfg, EC_ORIENT_EULER, 10, &rng, &o) == (status)); \
    } while (0)
    EXPECT_REFUSED(cfg.field_ut = 0.0f, EC_ERR_FIELD);
    EXPECT_REFUSED(cfg.field_ut = nan, EC_ERR_FIELD);
    EXPECT_REFUSED(cfg.field_ut = inf, EC_ERR_FIELD);
    EXPECT_REFUSED(cfg.inclination_deg = 91.0f, EC_ERR_INCLINATION);
    EXPECT_REFUSED(cfg.inclination_deg = nan, EC_ERR_INCLINATION);
    EXPECT_REFUSED(cfg.hard_iron_ut.y = inf, EC_ERR_HARD_IRON);
    EXPECT_REFUSED(cfg.soft_iron.m[2][2] = 0.0f, EC_ERR_SOFT_IRON);
    EXPECT_REFUSED((cfg.soft_iron.m[1][0] = 1.0f, cfg.soft_iron.m[1][1] = 0.0f), EC_ERR_SOFT_IRON);
    EXPECT_REFUSED(cfg.soft_iron.m[0][1] = nan, EC_ERR_SOFT_IRON);
    EXPECT_REFUSED(cfg.counts_per_g = -1.0f, EC_ERR_SCALE);
    EXPECT_REFUSED(cfg.counts_per_ut = nan, EC_ERR_SCALE);
    EXPECT_REFUSED(cfg.accel_noise_g = -0.1f, EC_ERR_NOISE);
    EXPECT_REFUSED(cfg.mag_noise_ut = inf, EC_ERR_NOISE);
    cfg = EC_SIM_CONFIG_DEFAULT;
    CHECK(ec_sim_batch_random((ec_frame)3, &cfg, EC_ORIENT_EULER, 10, &rng, &o) == EC_ERR_FRAME);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &cfg, (ec_orient_mode)2, 10, &rng, &o) == EC_ERR_MODE);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &cfg, EC_ORIENT_EULER, 10, NULL, &o) == EC_ERR_NULL);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, NULL, EC_ORIENT_EULER, 10, &rng, &o) == EC_ERR_NULL);
    angles[1] = nan;
    CHECK(ec_sim_batch_angles(EC_FRAME_NED, &cfg, angles, angles + 1, angles + 2, 1, NULL, &o) == EC_ERR_ANGLE);
    angles[1] = 2.0e5f;
    CHECK(ec_sim_batch_angles(EC_FRAME_NED, &cfg, angles, angles + 1, angles + 2, 1, NULL, &o) == EC_ERR_ANGLE);
    cfg.mag_noise_ut = 1.0f; /* noise needs a generator */
    angles[1] = 0.0f;
    CHECK(ec_sim_batch_angles(EC_FRAME_NED, &cfg, angles, angles + 1, angles + 2, 1, NULL, &o) == EC_ERR_NULL);
    /* Nothing was written and the generator did not move. */
    {
        unsigned char sentinel[30 * sizeof(float)];
        memset(sentinel, 0x7f, sizeof sentinel);
        CHECK(memcmp(a->mag, sentinel, sizeof sentinel) == 0);
        CHECK(memcmp(&rng, &rng0, sizeof rng) == 0);
    }
}

int main(void)
{
    big_out *a = malloc(sizeof *a), *b = malloc(sizeof *b);
    if (!a || !b) return 2;
    test_rotation_matches_table1();
    test_reading_invariants();
    test_batch_equals_scalar(a, b);
    test_ranges(a);
    test_heading_rule();
    test_counts();
    test_noise(a, b);
    test_bad_input(a);
    free(a);
    free(b);
    return CHECK_REPORT("test_sim");
}
