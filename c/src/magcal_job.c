/*
 * The algebraic fit and its quality figures in bounded slices, so that a
 * sensor loop can run them one ec_magcal_job_step() per period. Every pass
 * accumulates exactly as the one-shot functions do, so both give the same bits.
 */
#include "magcal_internal.h"

#include <math.h>
#include <string.h>

static void job_finish(ec_magcal_job *j, ec_status st)
{
    j->status = st;
    j->phase = J_DONE;
}

ec_status ec_magcal_job_start(ec_magcal_job *j, ec_magcal_model model, const float *mag_ut, size_t n,
                              float field_ut)
{
    ec_status st;
    if (!j) return EC_ERR_NULL;
    memset(j, 0, sizeof *j);
    j->model = (int32_t)model;
    j->field_ut = field_ut;
    j->raw.b = mag_ut;
    j->raw.n = n;
    j->raw.scale = 1.0f;
    st = ec_mc_check_input((int32_t)model, mag_ut, n, field_ut, j);
    j->phase = J_MEAN;
    if (st != EC_OK) job_finish(j, st);
    return st;
}

/* The algebraic fit from scaled (c, L); the quality passes follow. */
static void job_solved(ec_magcal_job *j, const float c[3], const float l[9])
{
    if (!ec_mc_unscale(j->model, &j->raw, c, l, j->field_ut, &j->fit)) {
        job_finish(j, EC_ERR_DEGENERATE);
        return;
    }
    j->fit.refined = 0;
    ec_mc_fit_to_samples(&j->fit, j->raw.b, j->raw.n, &j->cal);
    j->acc = 0.0f;
    j->phase = J_ERR;
}

/* Advance one stage's pass over [next, next + budget); 1 when the pass ended. */
static int job_pass(ec_magcal_job *j, size_t budget, size_t *i0, size_t *i1)
{
    *i0 = j->next;
    *i1 = j->raw.n - j->next < budget ? j->raw.n : j->next + budget;
    j->next = *i1;
    if (j->next < j->raw.n) return 0;
    j->next = 0;
    return 1;
}

/* One stage's work: a pass over at most `visits` more samples, or a stage
 * without samples. */
static void stage(ec_magcal_job *j, size_t visits)
{
    const size_t n = j->raw.n;
    size_t a, b;
    float c[3], l[9];
    switch (j->phase) {
    case J_MEAN:
        if (job_pass(j, visits, &a, &b), ec_mc_acc_sum(&j->raw, a, b, j->sum), j->next == 0) {
            ec_mc_set_centre(&j->raw, j->sum);
            j->acc = 0.0f;
            j->phase = J_R2;
        }
        break;
    case J_R2:
        if (job_pass(j, visits, &a, &b), ec_mc_acc_r2(&j->raw, a, b, &j->acc), j->next == 0) {
            if (!ec_mc_set_scale(&j->raw, j->acc)) {
                job_finish(j, EC_ERR_DEGENERATE);
                break;
            }
            ec_mc_qr_init(&j->q, ec_mc_qr_width(j->model));
            j->phase = J_FOLD;
        }
        break;
    case J_FOLD:
        if (job_pass(j, visits, &a, &b), ec_mc_fold_range(j->model, &j->raw, &j->q, a, b), j->next == 0)
            j->phase = J_SOLVE;
        break;
    case J_SOLVE:
        if (j->model == 10) {
            /* ec_mc_fit_scaled's two quadrics, kept in jtj (unused until
             * the uncertainty pass), their "solved" flags in th, the costs
             * in sum */
            float *cand = j->jtj;
            j->th[0] = (float)ec_mc_solve_scaled(j->model, &j->q, cand, cand + 3);
            j->phase = J_SOLVE_ALT; /* a solve is ~10 000 instructions: one a stage */
            break;
        }
        if (!ec_mc_solve_scaled(j->model, &j->q, c, l)) {
            job_finish(j, EC_ERR_DEGENERATE);
            break;
        }
        job_solved(j, c, l);
        break;
    case J_SOLVE_ALT: /* the 10-element fit's second quadric scale */
        ec_mc_qr_rescale(j->model, &j->q, EC_MC_QUADRIC_SCALE_ALT / EC_MC_QUADRIC_SCALE);
        j->th[1] = (float)ec_mc_solve_scaled_at(j->model, &j->q, EC_MC_QUADRIC_SCALE_ALT,
                                                j->jtj + 12, j->jtj + 15);
        j->sum[0] = j->sum[1] = 0.0f;
        j->phase = J_PICK;
        break;
    case J_PICK:
        job_pass(j, visits, &a, &b);
        ec_mc_acc_geo_costs(&j->raw, j->jtj, j->jtj + 3, j->th[0] != 0.0f ? &j->sum[0] : NULL,
                            j->jtj + 12, j->jtj + 15, j->th[1] != 0.0f ? &j->sum[1] : NULL, a, b);
        if (j->next == 0) {
            const int pick = ec_mc_pick_quadric(j->th[0] != 0.0f, j->sum[0], j->th[1] != 0.0f,
                                                j->sum[1]);
            if (pick < 0) {
                job_finish(j, EC_ERR_DEGENERATE);
                break;
            }
            job_solved(j, j->jtj + 12 * pick, j->jtj + 12 * pick + 3);
        }
        break;
    case J_ERR:
        if (job_pass(j, visits, &a, &b), ec_mc_acc_fit_error(&j->fit, j->raw.b, a, b, &j->acc),
            j->next == 0) {
            j->fit.fit_error_pct = 50.0f * sqrtf(j->acc / (float)n);
            j->figures.fit_error_pct = j->fit.fit_error_pct;
            j->acc = 0.0f;
            j->phase = J_COVER;
        }
        break;
    case J_COVER:
        job_pass(j, visits, &a, &b);
        if (!ec_mc_acc_cover(&j->cal, a, b, j->occupied, &j->acc)) {
            job_finish(j, EC_ERR_NONFINITE);
            break;
        }
        if (j->next == 0) {
            j->figures.coverage_pct = ec_mc_count_regions(j->occupied);
            if (j->figures.coverage_pct < j->stop_below_coverage_pct) { /* refused anyway */
                j->figures.field_spread_pct = j->figures.wobble_pct = NAN;
                j->figures.hard_iron_sigma_ut = j->figures.soft_iron_sigma =
                    j->figures.heading_sigma_deg = INFINITY;
                job_finish(j, EC_OK);
                break;
            }
            j->sum[0] = j->acc / (float)n; /* mean |Bc|, for J_DEV */
            /* the uncertainty before the remaining figures: a fit it
             * refuses needs none of them (stop_above_sigma_deg) */
            ec_mc_fit_to_params(&j->fit, &j->raw, j->th);
            memset(j->jtj, 0, sizeof j->jtj);
            memset(j->jtr, 0, sizeof j->jtr);
            j->acc = 0.0f;
            j->phase = (int)n > ec_mc_n_params(j->model) ? J_UNC : J_UNCFIN;
        }
        break;
    case J_DEV:
        if (job_pass(j, visits, &a, &b), ec_mc_acc_dev2(&j->cal, a, b, j->sum[0], &j->acc),
            j->next == 0) {
            j->figures.field_spread_pct = 100.0f * sqrtf(j->acc / (float)n) / j->sum[0];
            j->sum[0] = j->sum[1] = j->sum[2] = 0.0f;
            j->phase = J_WMEAN;
        }
        break;
    case J_WMEAN:
        if (job_pass(j, visits, &a, &b), ec_mc_acc_sum(&j->cal, a, b, j->sum), j->next == 0) {
            ec_mc_set_centre(&j->cal, j->sum);
            j->acc = 0.0f;
            j->phase = J_WR2;
        }
        break;
    case J_WR2:
        if (job_pass(j, visits, &a, &b), ec_mc_acc_r2(&j->cal, a, b, &j->acc), j->next == 0) {
            j->figures.wobble_pct = NAN;
            if (n >= 4 && ec_mc_set_scale(&j->cal, j->acc)) {
                ec_mc_qr_init(&j->q, ec_mc_qr_width(4));
                j->phase = J_WFOLD;
            } else {
                j->q.w = 0; /* no wobble */
                j->phase = J_WSOLVE;
            }
        }
        break;
    case J_WFOLD:
        if (job_pass(j, visits, &a, &b), ec_mc_fold_range(4, &j->cal, &j->q, a, b), j->next == 0)
            j->phase = J_WSOLVE;
        break;
    case J_WSOLVE:
        if (j->q.w == 5 && ec_mc_solve_scaled(4, &j->q, c, l))
            j->figures.wobble_pct = ec_mc_wobble_pct(&j->cal, c, j->fit.field_ut);
        job_finish(j, EC_OK);
        break;
    case J_UNC:
        if (job_pass(j, visits, &a, &b),
            ec_mc_lm_acc(j->model, &j->raw, j->th, a, b, j->jtj, j->jtr, &j->acc), j->next == 0)
            j->phase = J_UNCFIN;
        break;
    case J_UNCFIN:
        ec_mc_lm_symmetrise(j->jtj, ec_mc_n_params(j->model));
        if (!ec_mc_uncertainty_finish(&j->fit, j->raw.scale, n, j->jtj, j->acc, &j->figures))
            j->figures.hard_iron_sigma_ut = j->figures.soft_iron_sigma =
                j->figures.heading_sigma_deg = INFINITY;
        if (j->stop_above_sigma_deg > 0.0f &&
            !(j->figures.heading_sigma_deg <= j->stop_above_sigma_deg)) { /* refused anyway */
            j->figures.field_spread_pct = j->figures.wobble_pct = NAN;
            job_finish(j, EC_OK);
            break;
        }
        j->figures.field_spread_pct = j->figures.wobble_pct = NAN; /* not yet measured */
        j->acc = 0.0f;
        j->phase = J_DEV;
        break;
    default: /* unreachable: ec_magcal_job_step calls valid stages only */
        break;
    }
}

/* What a stage costs, in 1/64 of a unit of ~760 x86 and ~830 Cortex-M4F
 * instructions: per sample visited, and once (a solve, or what ends a
 * pass). The larger of the x86 (gcc -O3, callgrind) and the Cortex-M4F
 * (-Os, bench/m4f_count.py) counts: the 10-element fold ~470 and ~710 a
 * visit in blocks of EC_MC_FOLD_ROWS (bench/bench_fit.py), charged a whole
 * unit (a step folds whole blocks: 24 units, 24 visits), sums and squares
 * 10-25 on x86 but 35-60 on M4F (its loops are not vectorised), fit
 * error, deviations and the wobble's centre 40-80, coverage and the two
 * quadrics' geometric costs 110-150, the wobble's sphere fold 330-370,
 * the uncertainty's Jacobian 510-590; a quadric solve 10 700-12 700 and
 * the uncertainty's 9x9 inversion 9 900-10 800. */
static const struct {
    uint16_t per_sample, once;
} COST[J_DONE] = {
    [J_MEAN] = {3, 8},   [J_R2] = {5, 24},      [J_FOLD] = {64, 8},   [J_SOLVE] = {0, 1010},
    [J_SOLVE_ALT] = {0, 1080},                  [J_PICK] = {11, 160}, [J_ERR] = {5, 8},
    [J_COVER] = {12, 120}, [J_DEV] = {5, 8},    [J_WMEAN] = {5, 8},   [J_WR2] = {7, 24},
    [J_WFOLD] = {31, 8}, [J_WSOLVE] = {0, 40},  [J_UNC] = {45, 8},    [J_UNCFIN] = {0, 910},
};

/* As many stages as the budget of max_samples fold visits pays for, and
 * at least one visit or stage: a step costs about max_samples fold visits
 * at most, and the cheap stages share steps (one stage per step left most
 * steps a fraction full, and a firmware waits on rounds). A step ends
 * where the job becomes decidable. */
int ec_magcal_job_step(ec_magcal_job *j, size_t max_samples)
{
    size_t left = (max_samples ? max_samples : 1u) * 64u; /* budget */
    int first = 1;
    if (!j || j->phase == J_DONE) return 0;
    while (j->phase >= 0 && j->phase < J_DONE) {
        const size_t per = COST[j->phase].per_sample, once = COST[j->phase].once;
        const size_t todo = per ? j->raw.n - j->next : 0; /* samples left in the pass */
        /* a fold's slices are whole blocks of ec_mc_fold_range, as the
         * one-shot pass folds them */
        const size_t g = j->phase == J_FOLD || j->phase == J_WFOLD ? EC_MC_FOLD_ROWS : 1u;
        size_t visits = per ? (left < todo * per ? left / per : todo) : 0, cost;
        if (visits < todo) visits -= visits % g;
        cost = visits * per;
        if (visits == todo) cost += once;   /* the pass (or stage) ends here */
        if (cost > left && visits == todo && visits > 0) { /* end next step */
            visits = (visits - 1) - (visits - 1) % g;
            cost = visits * per;
        }
        if ((per && visits == 0) || cost > left) {
            if (!first) break;
            visits = per ? (todo < g ? todo : g) : 0u; /* progress, over budget */
            cost = left;
        }
        stage(j, visits);
        left -= cost;
        first = 0;
        if (j->phase == J_DEV) break; /* decidable: the caller may decide now */
    }
    if (j->phase < 0 || j->phase > J_DONE) job_finish(j, EC_ERR_STATE);
    return j->phase != J_DONE;
}

int ec_magcal_job_decidable(const ec_magcal_job *j)
{
    return j && j->phase >= J_DEV && j->phase <= J_DONE; /* the stages after the uncertainty */
}

int ec_magcal_job_extend(ec_magcal_job *j, size_t n)
{
    size_t i;
    if (!j || n < j->raw.n || !(j->phase == J_MEAN || j->phase == J_R2 || j->phase == J_FOLD))
        return 0;
    for (i = 3u * j->raw.n; i < 3u * n; ++i) /* as ec_magcal_job_start checks its samples */
        if (!isfinite(j->raw.b[i])) return 0;
    j->raw.n = n;
    return 1;
}
