/* Magnetic calibration in float32 against the truth the simulation was
 * given (V, W): expected values never come from the fit itself. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/magcal.h"
#include "ecompass/sim.h"
#include "magcal_internal.h" /* the two quadric scales */

#define N 300

typedef struct {
    float ang[4 * N], acc[3 * N], mag[3 * N];
    int16_t c[6 * N];
    uint8_t s[N];
} buf;

static void simulate(buf *b, ec_sim_config *cfg, ec_orient_mode mode, uint64_t seed, size_t n)
{
    ec_sim_rng rng;
    ec_sim_out o = {b->ang, b->ang + N, b->ang + 2 * N, b->ang + 3 * N, b->acc, b->mag,
                    b->c, b->c + 3 * N, b->s};
    ec_sim_rng_seed(&rng, seed);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, cfg, mode, n, &rng, &o) == EC_OK);
}

/* W^-1 normalised to det 1, in double, from the W given to the simulation */
static void inverse_normalised(const ec_mat3 *w, double out[3][3])
{
    double a[3][3], det, k;
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) a[i][j] = w->m[i][j];
    det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
          a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
          a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            const int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
            out[i][j] = (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / det; /* adjugate */
        }
    k = cbrt(1.0 / det); /* det(W^-1) = 1 / det W */
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) out[i][j] /= k;
}

static void test_noise_free_recovery(buf *b)
{
    /* V up to 500 uT, W symmetric within +-30 % scale and 0.1 off-diagonal */
    const float vs[3][3] = {{500.0f, -20.0f, 10.0f}, {-150.0f, 300.0f, -250.0f}, {0.0f, 0.0f, -480.0f}};
    int t, model;
    for (t = 0; t < 3; ++t)
        for (model = 4; model <= 10; model += 3) {
            ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
            ec_magcal_result fit;
            double winv[3][3], worst_w = 0.0;
            int i, j, refine;
            cfg.hard_iron_ut.x = vs[t][0], cfg.hard_iron_ut.y = vs[t][1], cfg.hard_iron_ut.z = vs[t][2];
            if (model >= 7) { /* 7: diagonal W; 10: symmetric */
                cfg.soft_iron.m[0][0] = 1.3f - 0.25f * (float)t;
                cfg.soft_iron.m[1][1] = 0.72f + 0.1f * (float)t;
                cfg.soft_iron.m[2][2] = 1.05f;
            }
            if (model == 10) {
                cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.1f;
                cfg.soft_iron.m[0][2] = cfg.soft_iron.m[2][0] = -0.07f;
                cfg.soft_iron.m[1][2] = cfg.soft_iron.m[2][1] = 0.04f * (float)(t + 1);
            }
            simulate(b, &cfg, EC_ORIENT_UNIFORM, (uint64_t)(40 + t), N);
            inverse_normalised(&cfg.soft_iron, winv);
            for (refine = 0; refine <= 1; ++refine) {
                CHECK(ec_magcal_fit(model, b->mag, N, 0.0f, refine, &fit) == EC_OK);
                CHECK(fit.model == model);
                CHECK_NEAR(fit.hard_iron_ut.x, vs[t][0], 0.01);
                CHECK_NEAR(fit.hard_iron_ut.y, vs[t][1], 0.01);
                CHECK_NEAR(fit.hard_iron_ut.z, vs[t][2], 0.01);
                worst_w = 0.0;
                for (i = 0; i < 3; ++i)
                    for (j = 0; j < 3; ++j)
                        if (fabs(fit.inv_soft_iron.m[i][j] - winv[i][j]) > worst_w)
                            worst_w = fabs(fit.inv_soft_iron.m[i][j] - winv[i][j]);
                CHECK(worst_w <= 1e-4);
                /* B = 50 uT seen through det W: |det W|^(1/3) * 50 */
                CHECK(fit.fit_error_pct < 0.01f);
            }
        }
}

static void test_reference_field_scaling(buf *b)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_magcal_result fit;
    ec_magcal_figures q;
    float bc[3 * N];
    size_t i;
    cfg.soft_iron.m[0][0] = 1.2f, cfg.soft_iron.m[1][1] = 0.9f;
    cfg.hard_iron_ut.y = 33.0f;
    simulate(b, &cfg, EC_ORIENT_UNIFORM, 3u, N);
    CHECK(ec_magcal_fit(10, b->mag, N, 48.5f, 1, &fit) == EC_OK);
    CHECK(fit.field_ut == 48.5f);
    CHECK(ec_magcal_apply(b->mag, N, &fit, bc) == EC_OK);
    for (i = 0; i < N; ++i)
        CHECK_NEAR(sqrt((double)bc[3 * i] * bc[3 * i] + (double)bc[3 * i + 1] * bc[3 * i + 1] +
                        (double)bc[3 * i + 2] * bc[3 * i + 2]), 48.5, 1e-3);
    CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
    CHECK(q.coverage_pct > 85.0f);
    CHECK(q.field_spread_pct < 1e-3f);
    CHECK(q.wobble_pct < 1e-3f);
    CHECK(ec_magcal_reasons(&fit, &q, N, NULL) == 0u);
}

static double winv_error(const ec_magcal_result *f, const double winv[3][3])
{
    double e = 0.0;
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) e += pow(f->inv_soft_iron.m[i][j] - winv[i][j], 2);
    return sqrt(e);
}

static void test_refinement_reduces_noise_bias(buf *b)
{
    /* With 3 uT of noise the refined soft iron is closer to the truth on
     * average, and the hard iron is not made worse. */
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_magcal_result alg, ref;
    double winv[3][3], w_alg = 0.0, w_ref = 0.0, v_alg = 0.0, v_ref = 0.0;
    int t, kept = 0;
    const int trials = 30;
    cfg.mag_noise_ut = 3.0f;
    cfg.hard_iron_ut.x = 120.0f, cfg.hard_iron_ut.z = -60.0f;
    cfg.soft_iron.m[0][0] = 1.15f, cfg.soft_iron.m[1][1] = 0.85f;
    cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.06f;
    inverse_normalised(&cfg.soft_iron, winv);
    for (t = 0; t < trials; ++t) {
        simulate(b, &cfg, EC_ORIENT_UNIFORM, (uint64_t)(100 + t), N);
        CHECK(ec_magcal_fit(10, b->mag, N, 0.0f, 0, &alg) == EC_OK);
        ref = alg;
        CHECK(ec_magcal_refine(b->mag, N, 0.0f, &ref) == EC_OK);
        kept += ref.refined;
        w_alg += winv_error(&alg, winv), w_ref += winv_error(&ref, winv);
        v_alg += pow(alg.hard_iron_ut.x - 120.0, 2) + pow(alg.hard_iron_ut.y, 2) + pow(alg.hard_iron_ut.z + 60.0, 2);
        v_ref += pow(ref.hard_iron_ut.x - 120.0, 2) + pow(ref.hard_iron_ut.y, 2) + pow(ref.hard_iron_ut.z + 60.0, 2);
    }
    printf("3 uT noise, %d/%d refinements kept: W^-1 error %.4f -> %.4f, V RMS error %.3f -> %.3f uT\n",
           kept, trials, w_alg / trials, w_ref / trials, sqrt(v_alg / trials), sqrt(v_ref / trials));
    CHECK(kept > trials / 2);
    CHECK(w_ref < w_alg);
    CHECK(v_ref <= 1.05 * v_alg);
}

static void test_flat_turn_and_small_cap_are_refused(buf *b)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    float roll[N], pitch[N], yaw[N];
    ec_sim_out o = {b->ang, b->ang + N, b->ang + 2 * N, b->ang + 3 * N, b->acc, b->mag,
                    b->c, b->c + 3 * N, b->s};
    int model;
    size_t i;
    for (i = 0; i < N; ++i) roll[i] = 0.0f, pitch[i] = 0.0f, yaw[i] = 360.0f * (float)i / N;
    cfg.hard_iron_ut.x = 80.0f;
    cfg.mag_noise_ut = 0.3f;
    ec_sim_rng_seed(&rng, 9u);
    CHECK(ec_sim_batch_angles(EC_FRAME_NED, &cfg, roll, pitch, yaw, N, &rng, &o) == EC_OK);
    for (model = 4; model <= 10; model += 3) {
        ec_magcal_result fit;
        ec_magcal_figures q;
        const ec_status st = ec_magcal_fit(model, b->mag, N, 0.0f, 1, &fit);
        if (st == EC_ERR_DEGENERATE) continue; /* refused even more firmly */
        CHECK(st == EC_OK);
        CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
        CHECK(q.coverage_pct < 30.0f);
        CHECK(ec_magcal_reasons(&fit, &q, N, NULL) & EC_MAGCAL_LOW_COVERAGE);
    }
}

static void test_sliced_job_equals_one_shot(buf *b)
{
    /* The job in slices of 7 samples gives the one-shot fit and figures bit
     * for bit, for every model. */
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    int model;
    cfg.hard_iron_ut.x = 70.0f, cfg.soft_iron.m[1][1] = 0.8f, cfg.mag_noise_ut = 0.4f;
    simulate(b, &cfg, EC_ORIENT_UNIFORM, 77u, N);
    for (model = 4; model <= 10; model += 3) {
        ec_magcal_job job;
        ec_magcal_result fit;
        ec_magcal_figures q;
        int steps = 0;
        CHECK(ec_magcal_fit_algebraic(model, b->mag, N, 0.0f, &fit) == EC_OK);
        CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
        CHECK(ec_magcal_job_start(&job, model, b->mag, N, 0.0f) == EC_OK);
        while (ec_magcal_job_step(&job, 7)) ++steps;
        CHECK(job.status == EC_OK);
        CHECK(steps > 2 * (N / 7)); /* the folds and the uncertainty pass visit 7 per step */
        CHECK(memcmp(&job.fit, &fit, sizeof fit) == 0);
        CHECK(memcmp(&job.figures, &q, sizeof q) == 0);
    }
    {
        ec_magcal_job job;
        CHECK(ec_magcal_job_start(&job, 10, b->mag, 5, 0.0f) == EC_ERR_TOO_FEW);
        CHECK(ec_magcal_job_step(&job, 7) == 0 && job.status == EC_ERR_TOO_FEW);
    }
}

/* ec_magcal_job_decidable turns 1 once the figures acceptance reads are
 * final: at that step they equal the one-shot figures bit for bit, while
 * the field spread and wobble still read NaN; at the end all are equal. */
static void test_job_is_decidable_before_it_is_done(buf *b)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_magcal_result fit;
    ec_magcal_figures q;
    ec_magcal_job job;
    int steps_after = -1, more = 1;
    cfg.hard_iron_ut.y = -45.0f, cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.1f;
    cfg.mag_noise_ut = 0.3f;
    simulate(b, &cfg, EC_ORIENT_UNIFORM, 78u, N);
    CHECK(ec_magcal_fit_algebraic(10, b->mag, N, 0.0f, &fit) == EC_OK);
    CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
    CHECK(ec_magcal_job_decidable(NULL) == 0);
    CHECK(ec_magcal_job_start(&job, 10, b->mag, N, 0.0f) == EC_OK);
    while (more) {
        const int before = ec_magcal_job_decidable(&job);
        more = ec_magcal_job_step(&job, 24);
        if (!before && ec_magcal_job_decidable(&job)) {
            CHECK(more); /* decidable before done: what the online engine uses */
            CHECK(memcmp(&job.fit, &fit, sizeof fit) == 0);
            CHECK(job.figures.fit_error_pct == q.fit_error_pct &&
                  job.figures.coverage_pct == q.coverage_pct &&
                  job.figures.heading_sigma_deg == q.heading_sigma_deg &&
                  job.figures.hard_iron_sigma_ut == q.hard_iron_sigma_ut &&
                  job.figures.soft_iron_sigma == q.soft_iron_sigma);
            CHECK(isnan(job.figures.field_spread_pct) && isnan(job.figures.wobble_pct));
            steps_after = 0;
        } else if (steps_after >= 0) {
            steps_after++;
        }
    }
    CHECK(steps_after > 0 && ec_magcal_job_decidable(&job));
    CHECK(memcmp(&job.figures, &q, sizeof q) == 0);
}

/* ec_magcal_job_extend: samples appended before the fit is solved join it.
 * Extended during the first pass the job is the one-shot fit of all the
 * samples, bit for bit; during the fold it normalises by the first
 * samples' centre and scale and lands within float rounding of it (V to
 * 1e-3 uT, W^-1 to 1e-4, against a noise-driven spread of ~0.05 uT). After
 * the fold, to fewer samples or with a NaN, it is refused. */
static void test_job_takes_appended_samples(buf *b)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_magcal_result fit;
    ec_magcal_figures q;
    ec_magcal_job job;
    int when, k;
    cfg.hard_iron_ut.x = 60.0f, cfg.hard_iron_ut.z = 25.0f, cfg.soft_iron.m[2][2] = 0.85f;
    cfg.mag_noise_ut = 0.3f;
    simulate(b, &cfg, EC_ORIENT_UNIFORM, 79u, N);
    CHECK(ec_magcal_fit_algebraic(10, b->mag, N, 0.0f, &fit) == EC_OK);
    CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
    CHECK(ec_magcal_job_extend(NULL, N) == 0);
    for (when = 0; when < 2; ++when) { /* 0: at the start, 1: mid-fold */
        size_t n = 150;
        CHECK(ec_magcal_job_start(&job, 10, b->mag, n, 0.0f) == EC_OK);
        if (when == 1)
            while (job.phase != J_FOLD || job.next < 100) ec_magcal_job_step(&job, 24);
        CHECK(ec_magcal_job_extend(&job, n - 1) == 0 && job.raw.n == n);
        {
            const float keep = b->mag[3 * n + 1];
            b->mag[3 * n + 1] = NAN; /* refused, as ec_magcal_job_start would */
            CHECK(ec_magcal_job_extend(&job, n + 1) == 0 && job.raw.n == n);
            b->mag[3 * n + 1] = keep;
        }
        for (; n < N; n += 10) CHECK(ec_magcal_job_extend(&job, n + 10) == 1);
        while (ec_magcal_job_step(&job, 24))
            if (ec_magcal_job_decidable(&job)) CHECK(ec_magcal_job_extend(&job, N + 1) == 0);
        CHECK(job.status == EC_OK && job.raw.n == N);
        if (when == 0) {
            CHECK(memcmp(&job.fit, &fit, sizeof fit) == 0);
            CHECK(memcmp(&job.figures, &q, sizeof q) == 0);
        } else {
            CHECK(fabsf(job.fit.hard_iron_ut.x - fit.hard_iron_ut.x) < 1e-3f &&
                  fabsf(job.fit.hard_iron_ut.y - fit.hard_iron_ut.y) < 1e-3f &&
                  fabsf(job.fit.hard_iron_ut.z - fit.hard_iron_ut.z) < 1e-3f);
            for (k = 0; k < 9; ++k)
                CHECK(fabsf(job.fit.inv_soft_iron.m[k / 3][k % 3] - fit.inv_soft_iron.m[k / 3][k % 3]) <
                      1e-4f);
        }
    }
}

/* The 10-element fit's second scale: the factor folded at
 * EC_MC_QUADRIC_SCALE with its columns rescaled solves as a fold made at
 * EC_MC_QUADRIC_SCALE_ALT would, and the fit keeps the candidate with the
 * lower geometric cost. */
static void test_two_quadric_scales(buf *b)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    int kind, k, picked_alt = 0;
    cfg.hard_iron_ut.x = -140.0f, cfg.hard_iron_ut.z = 60.0f, cfg.mag_noise_ut = 1.0f;
    cfg.soft_iron.m[0][0] = 1.2f, cfg.soft_iron.m[1][1] = 0.85f;
    cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.08f;
    for (kind = 0; kind < 8; ++kind) {
        ec_magcal_sample_set s, s2;
        ec_magcal_qr_state q, q2;
        ec_magcal_result r1, r2, fit;
        float c1[3], l1[9], c2[3], l2[9], ca[3], la[9], cost_a = 0.0f, cost_b = 0.0f;
        if (kind < 2) {
            simulate(b, &cfg, kind ? EC_ORIENT_UNIFORM : EC_ORIENT_EULER, 300u + (uint64_t)kind, N);
        } else { /* a vehicle: tilt within 12 deg, any yaw (where the second scale helps) */
            ec_sim_rng rng;
            uint32_t u = 12345u + (uint32_t)kind;
            size_t i;
            ec_sim_rng_seed(&rng, 40u + (uint64_t)kind);
            for (i = 0; i < N; ++i) {
                ec_sim_reading r;
                float a[3];
                int j;
                for (j = 0; j < 3; ++j) {
                    u = u * 1664525u + 1013904223u;
                    a[j] = (float)(u >> 8) / 16777216.0f; /* [0, 1) */
                }
                CHECK(ec_sim_sample(EC_FRAME_NED, &cfg, 24.0f * a[0] - 12.0f, 24.0f * a[1] - 12.0f,
                                    360.0f * a[2], &rng, &r) == EC_OK);
                memcpy(b->mag + 3 * i, r.mag_ut, sizeof r.mag_ut);
            }
        }
        memset(&s, 0, sizeof s);
        s.b = b->mag, s.n = N;
        CHECK(ec_mc_normalise(&s));
        s2 = s;
        s2.scale = s.scale * (EC_MC_QUADRIC_SCALE / EC_MC_QUADRIC_SCALE_ALT); /* 4 p2 = 10 p */
        ec_mc_qr_init(&q, ec_mc_qr_width(10));
        ec_mc_fold_range(10, &s, &q, 0, N);
        ec_mc_qr_init(&q2, ec_mc_qr_width(10));
        ec_mc_fold_range(10, &s2, &q2, 0, N);
        CHECK(ec_mc_solve_scaled(10, &q, ca, la));
        ec_mc_qr_rescale(10, &q, EC_MC_QUADRIC_SCALE_ALT / EC_MC_QUADRIC_SCALE);
        CHECK(ec_mc_solve_scaled_at(10, &q, EC_MC_QUADRIC_SCALE_ALT, c1, l1));
        CHECK(ec_mc_solve_scaled(10, &q2, c2, l2));
        memset(&r1, 0, sizeof r1), memset(&r2, 0, sizeof r2);
        ec_mc_unscale(10, &s, c1, l1, 0.0f, &r1);
        ec_mc_unscale(10, &s2, c2, l2, 0.0f, &r2);
        CHECK_NEAR(r1.hard_iron_ut.x, r2.hard_iron_ut.x, 0.01);
        CHECK_NEAR(r1.hard_iron_ut.y, r2.hard_iron_ut.y, 0.01);
        CHECK_NEAR(r1.hard_iron_ut.z, r2.hard_iron_ut.z, 0.01);
        for (k = 0; k < 9; ++k)
            CHECK_NEAR(r1.inv_soft_iron.m[k / 3][k % 3], r2.inv_soft_iron.m[k / 3][k % 3], 1e-4);
        /* the pick: the candidate of the lower sum of (|L (p - c)| - 1)^2,
         * the refinement's cost (ec_mc_lm_acc), which the one pass over
         * both candidates rounds as */
        {
            const float tha[9] = {ca[0], ca[1], ca[2], la[0], la[4], la[8], la[1], la[2], la[5]};
            const float thb[9] = {c1[0], c1[1], c1[2], l1[0], l1[4], l1[8], l1[1], l1[2], l1[5]};
            float both_a = 0.0f, both_b = 0.0f, only_b = 0.0f;
            ec_mc_lm_acc(10, &s, tha, 0, N, NULL, NULL, &cost_a);
            ec_mc_lm_acc(10, &s, thb, 0, N, NULL, NULL, &cost_b);
            ec_mc_acc_geo_costs(&s, ca, la, &both_a, c1, l1, &both_b, 0, N);
            ec_mc_acc_geo_costs(&s, ca, la, NULL, c1, l1, &only_b, 0, N);
            CHECK(both_a == cost_a && both_b == cost_b && only_b == cost_b);
        }
        CHECK(ec_magcal_fit_algebraic(10, b->mag, N, 0.0f, &fit) == EC_OK);
        ec_mc_unscale(10, &s, cost_b < cost_a ? c1 : ca, cost_b < cost_a ? l1 : la, 0.0f, &r1);
        CHECK(memcmp(&r1.hard_iron_ut, &fit.hard_iron_ut, sizeof fit.hard_iron_ut) == 0);
        CHECK(memcmp(&r1.inv_soft_iron, &fit.inv_soft_iron, sizeof fit.inv_soft_iron) == 0);
        picked_alt += cost_b < cost_a;
    }
    printf("two quadric scales: the second kept in %d of 8 sets\n", picked_alt);
    CHECK(ec_mc_pick_quadric(1, 2.0f, 1, 1.0f) == 1 && ec_mc_pick_quadric(1, 1.0f, 1, 1.0f) == 0);
    CHECK(ec_mc_pick_quadric(0, 0.0f, 1, 5.0f) == 1 && ec_mc_pick_quadric(1, 5.0f, 0, 0.0f) == 0);
    CHECK(ec_mc_pick_quadric(0, 0.0f, 0, 0.0f) == -1);
    CHECK(ec_mc_pick_quadric(1, 1.0f, 1, strtof("nan", NULL)) == 0);
    CHECK(picked_alt > 0 && picked_alt < 8); /* both happen */
}

/* A 4- or 7-element fit is checked against the 10-element fit of the same
 * samples, forced or not. Full sphere, 1 uT of noise: off-diagonals of
 * 0.03 leave 1.8 deg of heading error that a diagonal W^-1 cannot remove
 * (tests/python/calib_peers.heading_rms_deg with the exact V), and fit
 * errors of 2.7-3.4 % beside the 10-element fit's ~2 %: inside the ratio
 * test (1.5 x 2 + 0.3), caught by the model error beside the noise. The
 * right model (diagonal W for 7, W = I for 4) is never too simple. */
static void test_lower_model_checked_against_ten(buf *b)
{
    int t, model, caught[2] = {0, 0};
    const int trials = 10;
    for (t = 0; t < trials; ++t)
        for (model = 4; model <= 7; model += 3) {
            ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
            ec_magcal_result fit;
            ec_magcal_figures q;
            uint32_t why = 0u;
            cfg.mag_noise_ut = 1.0f;
            cfg.hard_iron_ut.x = 150.0f, cfg.hard_iron_ut.y = -40.0f;
            if (model == 7) cfg.soft_iron.m[0][0] = 1.1f, cfg.soft_iron.m[1][1] = 0.92f;
            simulate(b, &cfg, EC_ORIENT_UNIFORM, (uint64_t)(500 + t), N);
            CHECK(ec_magcal_fit(model, b->mag, N, 0.0f, 1, &fit) == EC_OK);
            CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
            CHECK(ec_magcal_check_model(model, b->mag, N, q.fit_error_pct, &why) == EC_OK);
            CHECK(why == 0u); /* the model the data were made with */
            cfg.soft_iron.m[0][1] = cfg.soft_iron.m[1][0] = 0.03f;
            cfg.soft_iron.m[1][2] = cfg.soft_iron.m[2][1] = -0.03f;
            simulate(b, &cfg, EC_ORIENT_UNIFORM, (uint64_t)(500 + t), N);
            CHECK(ec_magcal_fit(model, b->mag, N, 0.0f, 1, &fit) == EC_OK);
            CHECK(ec_magcal_quality(b->mag, N, &fit, &q) == EC_OK);
            why = EC_MAGCAL_LOW_COVERAGE; /* ORed into, not replaced */
            CHECK(ec_magcal_check_model(model, b->mag, N, q.fit_error_pct, &why) == EC_OK);
            CHECK(why & EC_MAGCAL_LOW_COVERAGE);
            caught[model == 7] += (why & EC_MAGCAL_MODEL_TOO_SIMPLE) != 0u;
        }
    printf("0.03 off-diagonals: too simple for 4 in %d, for 7 in %d of %d sets\n", caught[0],
           caught[1], trials);
    CHECK(caught[0] == trials && caught[1] == trials);
    {
        uint32_t why = 0u;
        CHECK(ec_magcal_check_model(10, b->mag, N, 50.0f, &why) == EC_OK && why == 0u);
        CHECK(ec_magcal_check_model(7, b->mag, 9, 50.0f, &why) == EC_OK && why == 0u);
        CHECK(ec_magcal_check_model(7, NULL, N, 1.0f, &why) == EC_ERR_NULL);
        CHECK(ec_magcal_check_model(7, b->mag, N, 1.0f, NULL) == EC_ERR_NULL);
    }
}

static void test_bad_input(buf *b)
{
    ec_magcal_result fit;
    float plane[3 * 40];
    int i;
    CHECK(ec_magcal_fit(10, b->mag, 9, 0.0f, 0, &fit) == EC_ERR_TOO_FEW);
    CHECK(ec_magcal_fit(5, b->mag, N, 0.0f, 0, &fit) == EC_ERR_MODEL);
    CHECK(ec_magcal_fit(10, b->mag, N, -1.0f, 0, &fit) == EC_ERR_FIELD);
    CHECK(ec_magcal_fit(10, NULL, N, 0.0f, 0, &fit) == EC_ERR_NULL);
    b->mag[7] = strtof("nan", NULL);
    CHECK(ec_magcal_fit(4, b->mag, N, 0.0f, 0, &fit) == EC_ERR_NONFINITE);
    for (i = 0; i < 40; ++i) { /* all samples on one line: no ellipsoid */
        plane[3 * i] = (float)i, plane[3 * i + 1] = 2.0f * (float)i, plane[3 * i + 2] = 5.0f;
    }
    CHECK(ec_magcal_fit(10, plane, 40, 0.0f, 0, &fit) == EC_ERR_DEGENERATE);
    CHECK(strcmp(ec_magcal_reason_str(EC_MAGCAL_LOW_COVERAGE), "insufficient_coverage") == 0);
}

/* The coverage map's regions: band by z in 10 equal heights, sector by
 * azimuth in 10 of 36 deg from -180; directions about V (or the mean). */
static void test_coverage_map_regions(void)
{
    /* V = (100, 0, 0); samples at V + 50 d */
    const float d[4][3] = {{0.0f, 0.0f, 1.0f},    /* z = 1: band 9; azimuth 0: sector 5 */
                           {0.0f, 0.0f, -1.0f},   /* band 0, sector 5 */
                           {-1.0f, 0.001f, 0.0f}, /* z = 0: band 5; azimuth ~180: sector 9 */
                           {0.0f, -1.0f, 0.0f}};  /* band 5; azimuth -90: sector 2 */
    const int want[4] = {95, 5, 59, 52};
    float mag[5 * 3];
    uint32_t occ[4];
    ec_magcal_result fit;
    int i, k, count = 0;
    memset(&fit, 0, sizeof fit);
    fit.hard_iron_ut.x = 100.0f;
    for (i = 0; i < 4; ++i)
        for (k = 0; k < 3; ++k) mag[3 * i + k] = (k == 0 ? 100.0f : 0.0f) + 50.0f * d[i][k];
    mag[12] = NAN, mag[13] = 0.0f, mag[14] = 0.0f; /* skipped */
    CHECK(ec_magcal_coverage_map(mag, 5, &fit, occ) == EC_OK);
    for (i = 0; i < 4; ++i) CHECK((occ[want[i] / 32] >> (want[i] % 32)) & 1u);
    for (k = 0; k < 100; ++k) count += (int)((occ[k / 32] >> (k % 32)) & 1u);
    CHECK(count == 4);
    /* without a calibration: about the mean; +-z pairs around V give +-z */
    mag[0] = 100.0f, mag[1] = 0.0f, mag[2] = 50.0f, mag[3] = 100.0f, mag[4] = 0.0f, mag[5] = -50.0f;
    CHECK(ec_magcal_coverage_map(mag, 2, NULL, occ) == EC_OK);
    CHECK(occ[95 / 32] == 1u << (95 % 32) && occ[0] == 1u << 5 && occ[1] == 0u && occ[3] == 0u);
    CHECK(ec_magcal_coverage_map(NULL, 2, &fit, occ) == EC_ERR_NULL);
    CHECK(ec_magcal_coverage_map(mag, 2, &fit, NULL) == EC_ERR_NULL);
}

int main(void)
{
    buf *b = malloc(sizeof *b);
    if (!b) return 2;
    test_noise_free_recovery(b);
    test_reference_field_scaling(b);
    test_refinement_reduces_noise_bias(b);
    test_flat_turn_and_small_cap_are_refused(b);
    test_sliced_job_equals_one_shot(b);
    test_job_is_decidable_before_it_is_done(b);
    test_job_takes_appended_samples(b);
    test_two_quadric_scales(b);
    test_lower_model_checked_against_ten(b);
    test_bad_input(b);
    free(b);
    /* the lower model's bound: a NaN figure never passes it */
    CHECK(ec_magcal_model_too_simple(0.5f, 0.5f) == 0);
    CHECK(ec_magcal_model_too_simple(3.0f, 0.5f) == 1);
    CHECK(ec_magcal_model_too_simple(NAN, 0.5f) == 1);
    CHECK(ec_magcal_model_too_simple(0.5f, NAN) == 1);
    CHECK(ec_magcal_model_too_simple(INFINITY, INFINITY) == 1);
    test_coverage_map_regions();
    return CHECK_REPORT("test_magcal");
}
