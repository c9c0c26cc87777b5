/* The aided fit as a job in bounded slices (what ec_online runs): the same
 * bits as the one-shot ec_aided_fit, and with the engine's int16 unit
 * vectors for the accelerometer, the same fit within their quantisation. */
#include <math.h>
#include <string.h>

#include "aided_internal.h"
#include "check.h"
#include "ecompass/sim.h"

#define N 300

static float ang[4 * N], acc[3 * N], mag[3 * N];
static int16_t cnt[6 * N], accq[3 * N];
static uint8_t sat[N], st[N];

int main(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_out o = {ang, ang + N, ang + 2 * N, ang + 3 * N, acc, mag, cnt, cnt + 3 * N, sat};
    const ec_magcal_model models[3] = {EC_MAGCAL_MODEL_4, EC_MAGCAL_MODEL_7, EC_MAGCAL_MODEL_10};
    size_t i;
    int m, rot, k;
    cfg.hard_iron_ut.x = 40.0f, cfg.hard_iron_ut.y = -25.0f, cfg.hard_iron_ut.z = 60.0f;
    cfg.soft_iron.m[0][0] = 1.1f, cfg.soft_iron.m[1][1] = 0.95f;
    cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.04f;
    cfg.mag_noise_ut = 0.3f, cfg.accel_noise_g = 0.005f;
    ec_sim_rng_seed(&rng, 21u);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, N, &rng, &o) == EC_OK);
    for (i = 0; i < N; ++i) {
        const float *a = acc + 3 * i;
        const float na = sqrtf(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        st[i] = (uint8_t)(i % 4 != 0); /* three of four static */
        for (k = 0; k < 3; ++k)
            accq[3 * i + (size_t)k] = st[i] ? (int16_t)lrintf(a[k] / na * 32767.0f) : (int16_t)0;
    }
    for (m = 0; m < 3; ++m)
        for (rot = 0; rot < 2; ++rot) {
            ec_aided_result one;
            ec_aided_job job;
            ec_magcal_result start;
            int steps = 0;
            CHECK(ec_aided_fit(models[m], mag, acc, st, N, 0.0f, rot, &one) == EC_OK);
            CHECK(one.aided == 1);
            CHECK(ec_magcal_fit_algebraic(models[m], mag, N, 0.0f, &start) == EC_OK);
            CHECK(ec_aided_i_job_start(&job, &start, 0, mag, acc, st, NULL, N, 0.0f, rot) == EC_OK);
            while (ec_aided_i_job_step(&job, 7)) ++steps;
            CHECK(job.status == EC_OK);
            CHECK(steps > 3 * (N / 7)); /* it was sliced: J^T J passes visit 4 per step */
            CHECK(memcmp(&job.out, &one, sizeof one) == 0);
            /* the engine's accelerometer: unit vectors x 32767, zero = not static */
            CHECK(ec_aided_i_job_start(&job, &start, 0, mag, NULL, NULL, accq, N, 0.0f, rot) == EC_OK);
            while (ec_aided_i_job_step(&job, 24)) {
            }
            CHECK(job.status == EC_OK && job.out.aided == 1);
            CHECK(job.out.dip.n_static == one.dip.n_static);
            CHECK(fabsf(job.out.fit.hard_iron_ut.x - one.fit.hard_iron_ut.x) < 0.02f);
            CHECK(fabsf(job.out.fit.hard_iron_ut.y - one.fit.hard_iron_ut.y) < 0.02f);
            CHECK(fabsf(job.out.fit.hard_iron_ut.z - one.fit.hard_iron_ut.z) < 0.02f);
            CHECK(fabsf(job.out.dip.dip_deg - one.dip.dip_deg) < 0.01f);
        }
    /* bad input */
    {
        ec_aided_job job;
        ec_magcal_result start;
        memset(&start, 0, sizeof start);
        CHECK(ec_aided_i_job_start(&job, &start, 0, mag, NULL, NULL, NULL, N, 0.0f, 0) == EC_ERR_NULL);
        CHECK(ec_aided_i_job_start(NULL, &start, 0, mag, acc, st, NULL, N, 0.0f, 0) == EC_ERR_NULL);
        CHECK(ec_aided_i_job_step(NULL, 7) == 0);
    }
    return CHECK_REPORT("test_aided_job");
}
