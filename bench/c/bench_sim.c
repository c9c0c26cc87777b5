/* C batch simulation throughput: N samples with counts, per frame and mode.
 * Prints one line per case: "frame mode samples_per_s". Timing is wall clock
 * (CLOCK_MONOTONIC), best of R repetitions. usage: bench_sim [N] [R] */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "ecompass/sim.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const size_t n = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 1000000u;
    const int reps = argc > 2 ? atoi(argv[2]) : 5;
    const char *fnames[3] = {"ned", "android", "win8"};
    const char *mnames[2] = {"euler", "uniform"};
    float *f = malloc(n * 10 * sizeof(float));
    int16_t *c = malloc(n * 6 * sizeof(int16_t));
    uint8_t *s = malloc(n);
    ec_sim_out o;
    int fi, mi, noisy, r;
    if (!f || !c || !s) return 2;
    o.roll_deg = f;
    o.pitch_deg = f + n;
    o.yaw_deg = f + 2 * n;
    o.heading_deg = f + 3 * n;
    o.accel_g = f + 4 * n;
    o.mag_ut = f + 7 * n;
    o.accel_counts = c;
    o.mag_counts = c + 3 * n;
    o.saturated = s;
    for (noisy = 0; noisy < 2; ++noisy)
        for (fi = 0; fi < 3; ++fi)
            for (mi = 0; mi < 2; ++mi) {
                ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
                double best = 1e30;
                cfg.hard_iron_ut.x = 20.0f;
                if (noisy) {
                    cfg.accel_noise_g = 0.01f;
                    cfg.mag_noise_ut = 0.5f;
                }
                for (r = 0; r < reps; ++r) {
                    ec_sim_rng rng;
                    double t0, t1;
                    ec_sim_rng_seed(&rng, (uint64_t)r);
                    t0 = now_s();
                    if (ec_sim_batch_random((ec_frame)fi, &cfg, (ec_orient_mode)mi, n, &rng, &o) != EC_OK)
                        return 2;
                    t1 = now_s();
                    if (t1 - t0 < best) best = t1 - t0;
                }
                printf("%s %s %s %.6g\n", fnames[fi], mnames[mi], noisy ? "noise" : "clean",
                       (double)n / best);
            }
    free(f);
    free(c);
    free(s);
    return 0;
}
