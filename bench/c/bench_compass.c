/* C batch eCompass speed: n simulated samples per frame, all outputs
 * (angles, heading, inclination, field, R, quaternion, status).
 * Prints "frame ns_per_sample". With "callgrind N" as arguments it instead
 * solves N single samples (NED), and with "callgrind-batch N" one batch of N
 * per frame, for instruction counting:
 *   valgrind --tool=callgrind bench_compass callgrind 1000
 * usage: bench_compass [N] [R] */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ecompass/compass.h"
#include "ecompass/sim.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int simulate(ec_frame f, size_t n, float *acc, float *mag)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    float *ang = malloc(4 * n * sizeof(float));
    int16_t *c = malloc(6 * n * sizeof(int16_t));
    uint8_t *s = malloc(n);
    ec_sim_out o;
    int st;
    if (!ang || !c || !s) return 2;
    o.roll_deg = ang, o.pitch_deg = ang + n, o.yaw_deg = ang + 2 * n, o.heading_deg = ang + 3 * n;
    o.accel_g = acc, o.mag_ut = mag, o.accel_counts = c, o.mag_counts = c + 3 * n, o.saturated = s;
    ec_sim_rng_seed(&rng, 1u);
    st = ec_sim_batch_random(f, &cfg, EC_ORIENT_UNIFORM, n, &rng, &o);
    free(ang), free(c), free(s);
    return st;
}

int main(int argc, char **argv)
{
    const char *names[3] = {"ned", "android", "win8"};
    int callgrind = argc > 1 && strcmp(argv[1], "callgrind") == 0;
    int callgrind_batch = argc > 1 && strcmp(argv[1], "callgrind-batch") == 0;
    const size_t n = (callgrind || callgrind_batch) ? (size_t)strtoul(argv[2], NULL, 10)
                     : argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 1000000u;
    const int reps = callgrind_batch ? 1 : (!callgrind && argc > 2) ? atoi(argv[2]) : 5;
    float *acc = malloc(3 * n * sizeof(float)), *mag = malloc(3 * n * sizeof(float));
    float *out = malloc(19 * n * sizeof(float));
    uint8_t *st = malloc(n);
    ec_compass_out o;
    int f, r;
    volatile float sink = 0.0f;
    if (!acc || !mag || !out || !st) return 2;
    o.roll_deg = out, o.pitch_deg = out + n, o.yaw_deg = out + 2 * n, o.heading_deg = out + 3 * n;
    o.inclination_deg = out + 4 * n, o.field_ut = out + 5 * n, o.rotation = out + 6 * n;
    o.quaternion_wxyz = out + 15 * n, o.status = st;
    for (f = 0; f < 3; ++f) {
        double best = 1e30;
        if (simulate((ec_frame)f, n, acc, mag) != EC_OK) return 2;
        if (callgrind) { /* single-sample calls, NED only */
            size_t i;
            if (f != 0) break;
            for (i = 0; i < n; ++i) {
                ec_attitude a;
                ec_vec3 g = {acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]};
                ec_vec3 m = {mag[3 * i], mag[3 * i + 1], mag[3 * i + 2]};
                ec_compass_solve(EC_FRAME_NED, g, m, NULL, &a);
                sink += a.heading_deg;
            }
            break;
        }
        for (r = 0; r < reps; ++r) {
            double t0 = now_s(), t1;
            if (ec_compass_batch((ec_frame)f, acc, mag, n, NULL, &o, NULL) != EC_OK) return 2;
            t1 = now_s();
            if (t1 - t0 < best) best = t1 - t0;
        }
        printf("%s %.3f\n", names[f], 1e9 * best / (double)n);
    }
    free(acc), free(mag), free(out), free(st);
    return 0;
}
