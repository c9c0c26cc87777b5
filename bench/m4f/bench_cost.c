/* Per-call cost of the entry points firmware calls per sample or per fit,
 * one program for both machines. On Cortex-M4F bench/bench_m4f.py runs it in
 * unicorn and counts, exactly, the instructions from each measured
 * function's entry to its return (inclusive of callees); on the host the
 * same calls run under callgrind. Inputs come from the core's own simulation
 * in static buffers (no heap, no I/O), so the image needs no startup code.
 * With HAVE_FUSION, x-io Fusion's heading is measured too.
 *
 * Each case calls bench_case(id) first: the counter learns which function
 * the next calls measure. usage (host): bench_cost [CASE] (0 = all) */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "ecompass/aided.h"
#include "ecompass/compass.h"
#include "ecompass/magcal.h"
#include "ecompass/online.h"
#include "ecompass/sim.h"

#ifdef HAVE_FUSION
#include "FusionCompass.h"
#ifndef FUSION_HEADING
#define FUSION_HEADING FusionCompass /* FusionCompassCalculateHeading before 1.3 */
#endif
#endif

#define NS 300        /* the fits */
#define NC 200        /* eCompass calls */
#define NSTREAM 3000  /* online engine: the example's 50 Hz stream */
#define CAP 256

enum { CASE_SOLVE = 1, CASE_BATCH, CASE_BATCH_NO_RQ, CASE_UPDATE, CASE_STEP, CASE_FIT4, CASE_FIT7,
       CASE_FIT10, CASE_AIDED, CASE_SIM, CASE_FUSION, CASE_KNOWN, CASE_KNOWN_CALL, CASE_HEADING,
       N_CASES };

/* Tells the counter (a breakpoint on this address) which case follows. */
__attribute__((noinline)) void bench_case(int id) { __asm__ volatile("" ::"r"(id) : "memory"); }

/* The counter's checks (tests/python/test_m4f_cost.py): 1 + 10 * 2 + 1 = 22
 * instructions, 16- and 32-bit; and 4 + 2 * 22 = 48 with its two calls. */
#if defined(__arm__)
__attribute__((naked, noinline)) void bench_known_22(void)
{
    __asm__ volatile("movw r0, #10\n"
                     "1: subs r0, r0, #1\n"
                     "bne.w 1b\n"
                     "bx lr\n");
}
__attribute__((naked, noinline)) void bench_known_48(void)
{
    __asm__ volatile("push {r4, lr}\n"
                     "bl bench_known_22\n"
                     "bl bench_known_22\n"
                     "pop {r4, pc}\n");
}
#else
__attribute__((noinline)) void bench_known_22(void) { __asm__ volatile(""); }
__attribute__((noinline)) void bench_known_48(void) { __asm__ volatile(""); }
#endif

static float acc[3 * NSTREAM], mag[3 * NSTREAM], ang[4 * NSTREAM];
static int16_t counts[6 * NSTREAM];
static uint8_t sat[NSTREAM], is_static[NSTREAM], st[NC];
static float out[19 * NC];
static float storage[EC_ONLINE_STORAGE_BYTES(CAP) / sizeof(float)];
static ec_online engine;
static ec_magcal_result fit;
static ec_aided_result aided;
volatile float bench_sink;

static void simulate(size_t n, const ec_sim_config *cfg, uint64_t seed)
{
    ec_sim_rng rng;
    ec_sim_out o;
    o.roll_deg = ang, o.pitch_deg = ang + n, o.yaw_deg = ang + 2 * n, o.heading_deg = ang + 3 * n;
    o.accel_g = acc, o.mag_ut = mag, o.accel_counts = counts, o.mag_counts = counts + 3 * n;
    o.saturated = sat;
    ec_sim_rng_seed(&rng, seed);
    ec_sim_batch_random(EC_FRAME_NED, cfg, EC_ORIENT_UNIFORM, n, &rng, &o);
}

static void compass_cases(int which)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_compass_out o;
    int i;
    simulate(NC, &cfg, 1u);
    if (which == 0 || which == CASE_SOLVE) {
        bench_case(CASE_SOLVE);
        for (i = 0; i < NC; ++i) {
            ec_vec3 a = {acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]};
            ec_vec3 m = {mag[3 * i], mag[3 * i + 1], mag[3 * i + 2]};
            ec_attitude att;
            ec_compass_solve(EC_FRAME_NED, a, m, NULL, &att);
            bench_sink = att.heading_deg;
        }
    }
    if (which == 0 || which == CASE_HEADING) {
        bench_case(CASE_HEADING);
        for (i = 0; i < NC; ++i) {
            ec_vec3 a = {acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]};
            ec_vec3 m = {mag[3 * i], mag[3 * i + 1], mag[3 * i + 2]};
            float h;
            ec_compass_heading(EC_FRAME_NED, a, m, NULL, &h);
            bench_sink = h;
        }
    }
    o.roll_deg = out, o.pitch_deg = out + NC, o.yaw_deg = out + 2 * NC, o.heading_deg = out + 3 * NC;
    o.inclination_deg = out + 4 * NC, o.field_ut = out + 5 * NC, o.rotation = out + 6 * NC;
    o.quaternion_wxyz = out + 15 * NC, o.status = st;
    if (which == 0 || which == CASE_BATCH) {
        bench_case(CASE_BATCH);
        ec_compass_batch(EC_FRAME_NED, acc, mag, NC, NULL, &o, NULL);
    }
    o.rotation = NULL, o.quaternion_wxyz = NULL;
    if (which == 0 || which == CASE_BATCH_NO_RQ) {
        bench_case(CASE_BATCH_NO_RQ);
        ec_compass_batch(EC_FRAME_NED, acc, mag, NC, NULL, &o, NULL);
    }
#ifdef HAVE_FUSION
    if (which == 0 || which == CASE_FUSION) {
        bench_case(CASE_FUSION);
        for (i = 0; i < NC; ++i) {
            const FusionVector a = {{acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]}};
            const FusionVector m = {{mag[3 * i], mag[3 * i + 1], mag[3 * i + 2]}};
            bench_sink = FUSION_HEADING(a, m, FusionConventionNed);
        }
    }
#endif
}

static float frac(float x) { return x - (float)(int32_t)x; }

static void online_cases(int which)
{
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    ec_sim_config board = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    int i;
    if (which && which != CASE_UPDATE && which != CASE_STEP) return;
    cfg.capacity = CAP;
    board.hard_iron_ut.x = 120.0f, board.soft_iron.m[0][0] = 1.15f, board.mag_noise_ut = 0.5f;
    ec_sim_rng_seed(&rng, 2027u);
    ec_online_init(&engine, &cfg, storage, sizeof storage);
    for (i = 0; i < NSTREAM; ++i) { /* bench_online.c's stream */
        const float t = (float)i / 50.0f;
        ec_sim_reading r;
        ec_online_event ev;
        ec_sim_sample(EC_FRAME_NED, &board, 360.0f * frac(0.13f * t) - 180.0f,
                      80.0f * (2.0f * frac(0.071f * t) - 1.0f), 360.0f * frac(0.047f * t), &rng, &r);
        bench_case(CASE_UPDATE);
        ec_online_update(&engine, r.mag_ut, t);
        bench_case(CASE_STEP);
        ec_online_step(&engine, &ev);
    }
}

static void fit_cases(int which)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    static const int32_t models[3] = {4, 7, 10};
    int k;
    cfg.hard_iron_ut.x = -31.0f, cfg.hard_iron_ut.y = 42.0f, cfg.hard_iron_ut.z = 9.5f;
    cfg.soft_iron.m[0][0] = 1.2f, cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.05f;
    cfg.soft_iron.m[1][1] = 0.9f, cfg.mag_noise_ut = 0.5f, cfg.accel_noise_g = 0.0f;
    simulate(NS, &cfg, 5u);
    for (k = 0; k < 3; ++k)
        if (which == 0 || which == CASE_FIT4 + k) {
            bench_case(CASE_FIT4 + k);
            ec_magcal_fit(models[k], mag, NS, 0.0f, 1, &fit); /* algebraic + refinement */
        }
    if (which == 0 || which == CASE_AIDED) {
        memset(is_static, 1, NS);
        bench_case(CASE_AIDED);
        ec_aided_fit(10, mag, acc, is_static, NS, 0.0f, 0, &aided);
    }
}

static void sim_case(int which)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_reading r;
    int i;
    if (which && which != CASE_SIM) return;
    cfg.mag_noise_ut = 0.5f, cfg.accel_noise_g = 0.01f;
    ec_sim_rng_seed(&rng, 9u);
    bench_case(CASE_SIM);
    for (i = 0; i < NC; ++i) {
        ec_sim_random_sample(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, &rng, &r);
        bench_sink = r.heading_deg;
    }
}

int bench_main(int which)
{
    if (which == 0 || which == CASE_KNOWN) {
        bench_case(CASE_KNOWN);
        bench_known_22();
    }
    if (which == 0 || which == CASE_KNOWN_CALL) {
        bench_case(CASE_KNOWN_CALL);
        bench_known_48();
    }
    compass_cases(which);
    online_cases(which);
    fit_cases(which);
    sim_case(which);
    return 0;
}

#ifndef __arm__
#include <stdlib.h>
int main(int argc, char **argv) { return bench_main(argc > 1 ? atoi(argv[1]) : 0); }
#endif
