/* Firmware example: the online calibration engine in a 50 Hz sensor loop,
 * fed by the simulation (a board with hard and soft iron, turned by hand in
 * a Lissajous sweep), one ec_online_update + ec_online_step per sample.
 * It exits 0 when a calibration was accepted and the calibrated eCompass
 * then reads headings within 1 deg of the truth.
 *
 * Memory: the engine and its storage are caller-owned statics here
 * (sizeof(ec_online) + EC_ONLINE_STORAGE_BYTES(256)); no heap. Built for
 * the host (run by ctest) and for Cortex-M4F with EC_EXAMPLE_QUIET (only
 * compiled and linked; scripts/arm_check.sh prints its size and RAM). */
#include <stdint.h>

#include "ecompass/compass.h"
#include "ecompass/online.h"
#include "ecompass/sim.h"

#ifndef EC_EXAMPLE_QUIET
#include <stdio.h>
#endif

#define CAPACITY 256u
#define RATE_HZ 50.0f
#define N_SAMPLES 3000

static ec_online engine;
static float storage[EC_ONLINE_STORAGE_BYTES(CAPACITY) / sizeof(float)];

static float frac(float x) { return x - (float)(int32_t)x; }

int main(void)
{
    ec_sim_config board = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    ec_magcal_result final_cal;
    int i, accepted = 0;
    float worst = 0.0f;
    board.hard_iron_ut.x = 120.0f, board.hard_iron_ut.y = -45.0f, board.hard_iron_ut.z = 80.0f;
    board.soft_iron.m[0][0] = 1.15f, board.soft_iron.m[1][1] = 0.9f, board.soft_iron.m[2][2] = 1.05f;
    board.soft_iron.m[0][1] = board.soft_iron.m[1][0] = 0.05f;
    board.mag_noise_ut = 0.5f;
    board.accel_noise_g = 0.005f;
    ec_sim_rng_seed(&rng, 2027u);
    cfg.capacity = CAPACITY;
    if (ec_online_init(&engine, &cfg, storage, sizeof storage) != EC_OK) return 2;
    for (i = 0; i < N_SAMPLES; ++i) { /* the sensor loop */
        const float t = (float)i / RATE_HZ;
        ec_sim_reading r;
        ec_online_event ev;
        ec_sim_sample(EC_FRAME_NED, &board, 360.0f * frac(0.13f * t) - 180.0f,
                      80.0f * (2.0f * frac(0.071f * t) - 1.0f),
                      360.0f * frac(0.047f * t), &rng, &r);
        ec_online_update(&engine, r.mag_ut, t);
        ec_online_step(&engine, &ev);
        if (ev == EC_ONLINE_ACCEPTED) {
            ec_magcal_result cur;
            ec_magcal_figures fig;
            ++accepted;
            if (ec_online_calibration(&engine, &cur, &fig) != EC_OK) return 1;
#ifndef EC_EXAMPLE_QUIET
            printf("t = %6.2f s: accepted a %d-element calibration, fit error %.2f %%, "
                   "coverage %.0f %%, heading sigma %.2f deg\n",
                   (double)t, (int)cur.model, (double)cur.fit_error_pct,
                   (double)fig.coverage_pct, (double)fig.heading_sigma_deg);
#endif
        }
    }
    if (!accepted || ec_online_calibration(&engine, &final_cal, NULL) != EC_OK) return 1;
    for (i = 0; i < 360; ++i) { /* check: heading with the accepted calibration */
        ec_sim_config clean = board;
        ec_sim_reading r;
        ec_calibration cal;
        ec_attitude att;
        ec_vec3 a, m;
        float err;
        clean.mag_noise_ut = clean.accel_noise_g = 0.0f;
        ec_sim_sample(EC_FRAME_NED, &clean, (float)(i % 7) * 20.0f - 60.0f,
                      (float)(i % 11) * 12.0f - 60.0f, (float)i, NULL, &r);
        cal.hard_iron_ut = final_cal.hard_iron_ut;
        cal.inv_soft_iron = final_cal.inv_soft_iron;
        a.x = r.accel_g[0], a.y = r.accel_g[1], a.z = r.accel_g[2];
        m.x = r.mag_ut[0], m.y = r.mag_ut[1], m.z = r.mag_ut[2];
        if (ec_compass_solve(EC_FRAME_NED, a, m, &cal, &att) != EC_COMPASS_OK) return 1;
        err = att.heading_deg - r.heading_deg;
        err = err > 180.0f ? err - 360.0f : err < -180.0f ? err + 360.0f : err;
        err = err < 0.0f ? -err : err;
        worst = err > worst ? err : worst;
    }
#ifndef EC_EXAMPLE_QUIET
    printf("RAM for capacity %u: engine %u B + storage %u B; worst heading error %.3f deg\n",
           CAPACITY, (unsigned)sizeof engine, (unsigned)sizeof storage, (double)worst);
#endif
    return worst <= 1.0f ? 0 : 1;
}
