/* Calibration fit cost. "bench_magcal callgrind N" does one 10-element
 * algebraic fit of N simulated samples (for valgrind --tool=callgrind,
 * symbol ec_magcal_fit); "bench_magcal N R" prints the best wall time in
 * microseconds of each model's fit, without and with refinement. */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ecompass/magcal.h"
#include "ecompass/sim.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const int cg = argc > 1 && strcmp(argv[1], "callgrind") == 0;
    const size_t n = (size_t)strtoul(argc > (cg ? 2 : 1) ? argv[cg ? 2 : 1] : "300", NULL, 10);
    const int reps = (!cg && argc > 2) ? atoi(argv[2]) : 20;
    float *buf = malloc(n * 10 * sizeof(float));
    int16_t *c = malloc(n * 6 * sizeof(int16_t));
    uint8_t *s = malloc(n);
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_out o;
    ec_magcal_result fit;
    int model, refine, r;
    if (!buf || !c || !s) return 2;
    o.roll_deg = buf, o.pitch_deg = buf + n, o.yaw_deg = buf + 2 * n, o.heading_deg = buf + 3 * n;
    o.accel_g = buf + 4 * n, o.mag_ut = buf + 7 * n, o.accel_counts = c, o.mag_counts = c + 3 * n;
    o.saturated = s;
    cfg.hard_iron_ut.x = 200.0f, cfg.soft_iron.m[0][0] = 1.2f, cfg.soft_iron.m[0][1] = 0.05f;
    cfg.soft_iron.m[1][0] = 0.05f, cfg.mag_noise_ut = 0.5f;
    ec_sim_rng_seed(&rng, 1u);
    if (ec_sim_batch_random(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, n, &rng, &o) != EC_OK) return 2;
    if (cg) return ec_magcal_fit(10, o.mag_ut, n, 0.0f, 0, &fit) == EC_OK ? 0 : 2;
    for (model = 4; model <= 10; model += 3)
        for (refine = 0; refine <= 1; ++refine) {
            double best = 1e30;
            for (r = 0; r < reps; ++r) {
                const double t0 = now_s();
                if (ec_magcal_fit(model, o.mag_ut, n, 0.0f, refine, &fit) != EC_OK) return 2;
                if (now_s() - t0 < best) best = now_s() - t0;
            }
            printf("model %d refine %d: %.1f us\n", model, refine, 1e6 * best);
        }
    free(buf), free(c), free(s);
    return 0;
}
