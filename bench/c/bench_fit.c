/* The 10-element algebraic fit's cost against N, one program for both
 * machines (bench/bench_fit.py builds it against the tree and a baseline).
 * Samples: the core's own simulation (200 uT hard iron, a soft iron with
 * an off-diagonal term, 0.5 uT noise, Haar-uniform orientations), into
 * static buffers, so the Cortex-M4F image needs no heap and no startup.
 *
 * Host: "bench_fit time N REPS" prints the min and median wall time of
 * REPS fits in microseconds; "bench_fit once N" does one fit (callgrind,
 * symbol ec_magcal_fit_algebraic). Cortex-M4F: bench_main(N) calls
 * bench_case(1) then one fit, for bench/m4f_count.py. */
#ifndef __arm__
#define _POSIX_C_SOURCE 199309L
#endif
#include <stddef.h>
#include <stdint.h>

#include "ecompass/magcal.h"
#include "ecompass/sim.h"

#define NMAX 3000

static float buf[10 * NMAX];
static int16_t counts[6 * NMAX];
static uint8_t sat[NMAX];
static ec_magcal_result fit;

/* Tells the counter (a breakpoint on this address) which case follows. */
__attribute__((noinline)) void bench_case(int id)
{
    __asm__ volatile("" ::"r"(id) : "memory");
}

static const float *samples(size_t n)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_out o;
    o.roll_deg = buf, o.pitch_deg = buf + n, o.yaw_deg = buf + 2 * n, o.heading_deg = buf + 3 * n;
    o.accel_g = buf + 4 * n, o.mag_ut = buf + 7 * n, o.accel_counts = counts;
    o.mag_counts = counts + 3 * n, o.saturated = sat;
    cfg.hard_iron_ut.x = 200.0f, cfg.soft_iron.m[0][0] = 1.2f, cfg.soft_iron.m[0][1] = 0.05f;
    cfg.soft_iron.m[1][0] = 0.05f, cfg.mag_noise_ut = 0.5f;
    ec_sim_rng_seed(&rng, 1u);
    if (ec_sim_batch_random(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, n, &rng, &o) != EC_OK) return 0;
    return o.mag_ut;
}

int bench_main(int n)
{
    const float *mag = samples(n > NMAX ? NMAX : (size_t)n);
    if (!mag) return 2;
    bench_case(1);
    return ec_magcal_fit_algebraic(10, mag, (size_t)n, 0.0f, &fit) == EC_OK ? 0 : 2;
}

#ifndef __arm__
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    const size_t n = argc > 2 ? (size_t)strtoul(argv[2], NULL, 10) : 300u;
    const int reps = argc > 3 ? atoi(argv[3]) : 50;
    const float *mag;
    double *t;
    int r;
    if (argc < 2 || n < 10 || n > NMAX || reps < 1) return 2;
    if (strcmp(argv[1], "once") == 0) return bench_main((int)n);
    if (strcmp(argv[1], "time") != 0 || !(mag = samples(n))) return 2;
    if (!(t = malloc(sizeof *t * (size_t)reps))) return 2;
    for (r = 0; r < reps; ++r) {
        const double t0 = now_s();
        if (ec_magcal_fit_algebraic(10, mag, n, 0.0f, &fit) != EC_OK) return 2;
        t[r] = now_s() - t0;
    }
    qsort(t, (size_t)reps, sizeof *t, cmp);
    printf("%.3f %.3f\n", 1e6 * t[0], 1e6 * t[reps / 2]);
    free(t);
    return 0;
}
#endif
