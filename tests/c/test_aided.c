/* The aided fit in C: on field directions within a 60 deg cap it recovers
 * the truth the simulation was given far better than the magnetometer-only
 * fit; static detection and dip figures on constructed data. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/aided.h"
#include "ecompass/sim.h"

#define POOL 20000
#define N 300

static float pool_a[3 * POOL], pool_m[3 * POOL], ang[4 * POOL];
static int16_t cnt[6 * POOL];
static uint8_t sat[POOL];

/* Q is exactly the identity where no rotation was fitted. */
static int is_identity(const float q[9])
{
    int k;
    for (k = 0; k < 9; ++k)
        if (q[k] != (k == 0 || k == 4 || k == 8 ? 1.0f : 0.0f)) return 0;
    return 1;
}

/* Non-finite accelerometer rows are never static: flagged static, their
 * NaN would reach the dip (an int cast in the sine) and the static count. */
static void test_nonfinite_static(const float *acc, const float *mag)
{
    static float bad[3 * N];
    static uint8_t st1[N], st0[N];
    const float nan = strtof("nan", NULL), inf = strtof("inf", NULL);
    ec_aided_result r_flag, r_clear;
    ec_aided_dip dip, want;
    size_t i;
    /* every third row's accelerometer NaN, infinite or overflowing (1e20:
     * finite, but its square is not) yet flagged static; in the reference
     * run those rows are not flagged */
    memcpy(bad, acc, sizeof bad);
    for (i = 0; i < N; ++i) {
        st1[i] = 1, st0[i] = 1;
        if (i % 3 == 0) {
            bad[3 * i + i % 2] = i % 9 == 0 ? nan : i % 9 == 3 ? inf : 1.0e20f;
            st0[i] = 0;
        }
    }
    memset(&r_flag, 0x5a, sizeof r_flag), memset(&r_clear, 0x5a, sizeof r_clear);
    CHECK(ec_aided_fit(10, mag, bad, st1, N, 0.0f, 1, &r_flag) == EC_OK);
    CHECK(ec_aided_fit(10, mag, acc, st0, N, 0.0f, 1, &r_clear) == EC_OK);
    CHECK(r_flag.aided == 1 && r_flag.dip.n_static == N - N / 3);
    CHECK(memcmp(&r_flag, &r_clear, sizeof r_flag) == 0);
    CHECK(ec_aided_dip_figures(bad, mag, st1, N, &r_flag.fit, NULL, &dip) == EC_OK);
    CHECK(ec_aided_dip_figures(acc, mag, st0, N, &r_flag.fit, NULL, &want) == EC_OK);
    CHECK(dip.n_static == want.n_static && dip.dip_deg == want.dip_deg);
    /* no usable static row: an error, not a fit from a NaN dip */
    for (i = 0; i < 3 * N; ++i) bad[i] = nan;
    CHECK(ec_aided_fit(10, mag, bad, st1, N, 0.0f, 0, &r_flag) == EC_ERR_TOO_FEW);
    CHECK(r_flag.aided == 0 && r_flag.dip.n_static == 0 && isnan(r_flag.dip.dip_deg));
    CHECK(is_identity(r_flag.accel_to_mag_rotation) && r_flag.rotation_deg == 0.0f);
    memset(&r_flag, 0x5a, sizeof r_flag);
    CHECK(ec_aided_fit(10, mag, bad, st1, 0, 0.0f, 1, &r_flag) != EC_OK); /* no samples */
    CHECK(is_identity(r_flag.accel_to_mag_rotation));
    CHECK(ec_aided_dip_figures(bad, mag, st1, N, NULL, NULL, &dip) == EC_ERR_TOO_FEW);
    /* static detection never flags such a row, whatever the tolerance */
    for (i = 0; i < 6; ++i) bad[i] = i % 3 == 2 ? 1.0f : 0.0f;
    bad[8] = inf, bad[11] = 1.0e20f;
    CHECK(ec_aided_static_detect(bad, 4, inf, 0u, inf, st1) == EC_OK);
    CHECK(st1[0] == 1 && st1[1] == 1 && st1[2] == 0 && st1[3] == 0);
}

int main(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT, unit = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_out o = {ang, ang + POOL, ang + 2 * POOL, ang + 3 * POOL, pool_a, pool_m, cnt,
                    cnt + 3 * POOL, sat};
    float roll[N], pitch[N], yaw[N], acc[3 * N], mag[3 * N];
    uint8_t st[N];
    ec_aided_result aided;
    ec_magcal_result alg;
    ec_aided_dip dip;
    size_t i, k = 0;
    double e_aided, e_alg;
    /* Haar orientations whose body-frame field lies within 60 deg of +z */
    unit.field_ut = 1.0f;
    ec_sim_rng_seed(&rng, 5u);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &unit, EC_ORIENT_UNIFORM, POOL, &rng, &o) == EC_OK);
    for (i = 0; i < POOL && k < N; ++i)
        if (pool_m[3 * i + 2] >= 0.5f) roll[k] = ang[i], pitch[k] = ang[POOL + i], yaw[k] = ang[2 * POOL + i], ++k;
    CHECK(k == N);
    cfg.hard_iron_ut.x = 150.0f, cfg.hard_iron_ut.y = -60.0f, cfg.hard_iron_ut.z = 20.0f;
    cfg.soft_iron.m[0][0] = 1.2f, cfg.soft_iron.m[1][1] = 0.9f, cfg.soft_iron.m[2][2] = 1.05f;
    cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.05f;
    cfg.mag_noise_ut = 0.3f, cfg.accel_noise_g = 0.005f;
    {
        ec_sim_out o2 = {ang, ang + POOL, ang + 2 * POOL, ang + 3 * POOL, acc, mag, cnt,
                         cnt + 3 * POOL, sat};
        ec_sim_rng_seed(&rng, 6u);
        CHECK(ec_sim_batch_angles(EC_FRAME_NED, &cfg, roll, pitch, yaw, N, &rng, &o2) == EC_OK);
    }
    CHECK(ec_aided_static_detect(acc, N, 0.05f, 0u, 0.01f, st) == EC_OK);
    for (i = 0; i < N; ++i) CHECK(st[i] == 1);
    CHECK(ec_magcal_fit_algebraic(10, mag, N, 0.0f, &alg) == EC_OK);
    CHECK(ec_aided_fit(10, mag, acc, st, N, 0.0f, 0, &aided) == EC_OK);
    CHECK(aided.aided == 1);
    CHECK(is_identity(aided.accel_to_mag_rotation) && aided.rotation_deg == 0.0f);
    e_alg = sqrt(pow(alg.hard_iron_ut.x - 150.0, 2) + pow(alg.hard_iron_ut.y + 60.0, 2) +
                 pow(alg.hard_iron_ut.z - 20.0, 2));
    e_aided = sqrt(pow(aided.fit.hard_iron_ut.x - 150.0, 2) + pow(aided.fit.hard_iron_ut.y + 60.0, 2) +
                   pow(aided.fit.hard_iron_ut.z - 20.0, 2));
    printf("60 deg cap: hard-iron error algebraic %.2f uT, aided %.2f uT; dip %.2f +- %.2f deg\n",
           e_alg, e_aided, (double)aided.dip.dip_deg, (double)aided.dip.dip_std_deg);
    CHECK(e_aided < 0.5 * e_alg && e_aided < 0.5);
    CHECK_NEAR(aided.dip.dip_deg, 50.0, 0.3); /* NED is gravity-positive: the inclination */
    CHECK(aided.dip.dip_std_deg < 1.0f);
    CHECK(ec_aided_dip_figures(acc, mag, st, N, NULL, NULL, &dip) == EC_OK);
    CHECK(dip.dip_std_deg > 5.0f * aided.dip.dip_std_deg); /* raw: the hard iron shows */
    { /* the fit's raw dip spread: that of the raw field, here in double */
        double d[N], mean = 0.0, var = 0.0;
        for (i = 0; i < N; ++i) {
            const float *u = acc + 3 * i, *v = mag + 3 * i;
            const double dot = (double)u[0] * v[0] + (double)u[1] * v[1] + (double)u[2] * v[2];
            const double nu = sqrt((double)u[0] * u[0] + (double)u[1] * u[1] + (double)u[2] * u[2]);
            const double nv = sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]);
            d[i] = asin(dot / (nu * nv)) * 57.29577951308232;
            mean += d[i] / N;
        }
        for (i = 0; i < N; ++i) var += (d[i] - mean) * (d[i] - mean) / N;
        CHECK(aided.raw_dip.n_static == N);
        CHECK_NEAR(aided.raw_dip.dip_std_deg, sqrt(var), 1e-3);
        CHECK_NEAR(aided.raw_dip.dip_deg, mean, 1e-3);
    }
    test_nonfinite_static(acc, mag);
    /* a time-ordered log: a 0.3 g burst is not static, nor its window */
    for (i = 0; i < 40; ++i) acc[3 * i] = 0.0f, acc[3 * i + 1] = 0.0f, acc[3 * i + 2] = 1.0f;
    acc[3 * 20] = 0.3f;
    CHECK(ec_aided_static_detect(acc, 40, 0.05f, 3u, 0.01f, st) == EC_OK);
    CHECK(st[10] == 1 && st[17] == 0 && st[20] == 0 && st[23] == 0 && st[30] == 1);
    return CHECK_REPORT("test_aided");
}
