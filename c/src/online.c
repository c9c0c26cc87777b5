/* Online magnetic calibration; the buffer rules, the fit schedule, the
 * acceptance and the blob layout are documented in ecompass/online.h. */
#include "ecompass/online.h"

#include <math.h>
#include <string.h>

#include "aided_internal.h"
#include "bytes_inline.h"
#include "magcal_internal.h"
#include "mathf_inline.h"

const ec_online_config EC_ONLINE_CONFIG_DEFAULT = {
    .capacity = 256u,
    .slice_samples = 24u, /* ~650 instructions per sample in the 10-element fold */
    .min_samples = {40u, 80u, 100u}, /* for 4, 7, 10 elements */
    .change_window = 50u,            /* samples */
    .fit_interval = 200u,            /* updates: 2 s at 100 Hz */
    .min_distance_ut = 5.0f,         /* companion software, docs/references.md section 2 */
    .age_pct_per_day = 1.0f,         /* companion software */
    .update_rate_hz = 100.0f,
    /* Well above the 3 % fit-error bound and the extrapolation error of a
     * partial-coverage calibration in directions it has not seen (4 % reset
     * good calibrations in simulation); a new mount moving V by 10 uT gives
     * ~20 %. */
    .change_misfit_pct = 10.0f,
    .static_tol_g = EC_AIDED_STATIC_TOL_G,
    .static_max_std_g = 0.015f, /* 3x the |a| noise of a 0.005 g accelerometer */
    .aided = EC_AIDED_BOUNDS_INIT, /* the offline calibration's */
    /* The offline bounds, but a predicted heading sigma of 0.5 deg: a firmware
     * keeps what it accepts, and the true error runs up to ~2x the prediction */
    .limits = {.min_field_ut = 10.0f,
               .max_field_ut = 90.0f,
               .max_fit_error_pct = 3.0f,
               .min_coverage_pct = {70.0f, 70.0f, 40.0f},
               .min_samples = {12u, 21u, 30u},
               .max_soft_iron_ratio = 3.0f,
               .max_heading_sigma_deg = 0.5f},
};

/* Equal-area regions (ec_mc_region); bands x sectors <= capacity, so a
 * full buffer holds one sample per region and never has to retire coverage
 * it has. */
static uint16_t region_of(const ec_online *e, const float d[3])
{
    const float m = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(m > 0.0f)) return 0u;
    return (uint16_t)ec_mc_region(d[2] / m, d[1], d[0], (int)e->bands, (int)e->sectors);
}

/* The first field outside its range (ec_online_config's comments), or NULL. */
static const char *config_problem(const ec_online_config *c)
{
    const ec_magcal_limits *l = &c->limits;
    int k;
    if (c->capacity < 16u || c->capacity > 4096u) return "capacity: 16..4096";
    if (c->slice_samples == 0u) return "slice_samples: >= 1";
    if (c->min_samples[0] < 4u || c->min_samples[0] > c->capacity)
        return "min_samples[0] (4 elements): 4..capacity";
    if (c->min_samples[1] < 7u || c->min_samples[1] > c->capacity)
        return "min_samples[1] (7 elements): 7..capacity";
    if (c->min_samples[2] < 10u || c->min_samples[2] > c->capacity)
        return "min_samples[2] (10 elements): 10..capacity";
    if (c->change_window == 0u) return "change_window: >= 1";
    if (c->fit_interval == 0u) return "fit_interval: >= 1";
    if (!(c->min_distance_ut >= 0.0f && isfinite(c->min_distance_ut)))
        return "min_distance_ut: finite, >= 0";
    if (!(c->age_pct_per_day >= 0.0f && isfinite(c->age_pct_per_day)))
        return "age_pct_per_day: finite, >= 0";
    if (!(c->update_rate_hz > 0.0f && isfinite(c->update_rate_hz)))
        return "update_rate_hz: finite, > 0";
    if (!(c->change_misfit_pct > 0.0f && isfinite(c->change_misfit_pct)))
        return "change_misfit_pct: finite, > 0";
    if (!(c->static_tol_g > 0.0f && c->static_tol_g < 1.0f))
        return "static_tol_g: 0 < tol < 1 (g)";
    if (!(c->static_max_std_g > 0.0f && isfinite(c->static_max_std_g)))
        return "static_max_std_g: finite, > 0";
    if (!(c->aided.max_dip_std_deg > 0.0f && isfinite(c->aided.max_dip_std_deg)))
        return "aided.max_dip_std_deg: finite, > 0";
    if (!(c->aided.dip_noise_factor >= 0.0f && isfinite(c->aided.dip_noise_factor)))
        return "aided.dip_noise_factor: finite, >= 0";
    if (!(c->aided.max_dip_increase_deg >= 0.0f && isfinite(c->aided.max_dip_increase_deg)))
        return "aided.max_dip_increase_deg: finite, >= 0";
    if (!(c->aided.low_coverage_pct >= 0.0f && c->aided.low_coverage_pct <= 100.0f))
        return "aided.low_coverage_pct: 0..100";
    if (!(c->aided.low_coverage_sigma_deg > 0.0f && isfinite(c->aided.low_coverage_sigma_deg)))
        return "aided.low_coverage_sigma_deg: finite, > 0";
    if (!(l->min_field_ut > 0.0f && l->max_field_ut > l->min_field_ut && isfinite(l->max_field_ut)))
        return "limits.min_field_ut, max_field_ut: 0 < min < max, finite";
    if (!(l->max_fit_error_pct > 0.0f && isfinite(l->max_fit_error_pct)))
        return "limits.max_fit_error_pct: finite, > 0";
    for (k = 0; k < 3; ++k)
        if (!(l->min_coverage_pct[k] >= 0.0f && l->min_coverage_pct[k] <= 100.0f))
            return "limits.min_coverage_pct: 0..100";
    if (!(l->max_soft_iron_ratio >= 1.0f && isfinite(l->max_soft_iron_ratio)))
        return "limits.max_soft_iron_ratio: finite, >= 1";
    if (!(l->max_heading_sigma_deg > 0.0f && isfinite(l->max_heading_sigma_deg)))
        return "limits.max_heading_sigma_deg: finite, > 0";
    return NULL;
}

ec_status ec_online_check_config(const ec_online_config *cfg, const char **problem)
{
    const char *why;
    if (problem) *problem = NULL;
    if (!cfg) return EC_ERR_NULL;
    why = config_problem(cfg);
    if (problem) *problem = why;
    return why ? EC_ERR_CONFIG : EC_OK;
}

/* Point the engine's arrays into storage p (the layout of EC_ONLINE_STORAGE_BYTES). */
static void point_into(ec_online *e, uint8_t *p)
{
    const uint32_t n = e->cfg.capacity;
    e->mag = (float *)(void *)p;
    e->snap = (float *)(void *)(p + 12u * n);
    e->stamp = (uint32_t *)(void *)(p + 24u * n);
    e->accq = (int16_t *)(void *)(p + 28u * n);
    e->snapq = (int16_t *)(void *)(p + 34u * n);
    e->region = (uint16_t *)(void *)(p + 40u * n);
    e->occ = (uint16_t *)(void *)(p + 42u * n);
}

ec_status ec_online_init(ec_online *e, const ec_online_config *cfg, void *storage,
                         size_t storage_bytes)
{
    const ec_online_config *c = cfg ? cfg : &EC_ONLINE_CONFIG_DEFAULT;
    if (!e || !storage) return EC_ERR_NULL;
    if (config_problem(c)) return EC_ERR_CONFIG;
    if (storage_bytes < EC_ONLINE_STORAGE_BYTES(c->capacity)) return EC_ERR_STORAGE;
    memset(e, 0, sizeof *e);
    e->cfg = *c;
    point_into(e, (uint8_t *)storage);
    memset(e->occ, 0, (size_t)c->capacity * sizeof *e->occ);
    /* about twice as many sectors as bands keeps the regions square-ish */
    e->bands = 1u;
    while ((e->bands + 1u) * (e->bands + 1u) * 2u <= c->capacity) e->bands++;
    e->sectors = c->capacity / e->bands;
    return EC_OK;
}

ec_status ec_online_copy(ec_online *dst, const ec_online *src, void *storage,
                         size_t storage_bytes)
{
    if (!dst || !storage || !src || !src->mag) return EC_ERR_NULL; /* src initialised */
    if (storage_bytes < EC_ONLINE_STORAGE_BYTES(src->cfg.capacity)) return EC_ERR_STORAGE;
    memcpy(storage, src->mag, EC_ONLINE_STORAGE_BYTES(src->cfg.capacity));
    *dst = *src;
    point_into(dst, (uint8_t *)storage);
    /* the running job reads the snapshot (next_job); nothing else points out */
    if (src->job.raw.b == src->snap) dst->job.raw.b = dst->snap;
    if (src->job.cal.b == src->snap) dst->job.cal.b = dst->snap;
    if (src->ajob.p.s.b == src->snap) {
        dst->ajob.p.s.b = dst->snap;
        dst->ajob.p.accel_q = dst->snapq;
    }
    return EC_OK;
}

ec_status ec_online_clear(ec_online *e)
{
    if (!e) return EC_ERR_NULL;
    e->count = 0u;
    e->n_static = 0u;
    e->sum[0] = e->sum[1] = e->sum[2] = 0.0f;
    memset(e->occ, 0, (size_t)e->cfg.capacity * sizeof *e->occ);
    e->fitting = 0; /* a round on the old samples is abandoned */
    e->aided_running = 0;
    e->figures_pending = 0; /* NaN figures stay: not measured */
    e->job_ready = 0;
    return EC_OK;
}

float ec_online_aged_error_pct(const ec_online *e)
{
    if (!e || !e->have_cal || e->stale) return INFINITY;
    return e->cal.fit_error_pct +
           e->cfg.age_pct_per_day * (e->time_s - e->cal_time_s) * (1.0f / 86400.0f);
}

/* Store b (with its accelerometer unit vector q, zero when not static) in
 * slot i, replacing what was there when i < count. */
static void store(ec_online *e, uint32_t i, const float b[3], const int16_t q[3], uint16_t region)
{
    int k;
    if (i < e->count) {
        for (k = 0; k < 3; ++k) e->sum[k] -= e->mag[3 * i + (uint32_t)k];
        e->occ[e->region[i]]--;
        e->n_static -= (e->accq[3 * i] | e->accq[3 * i + 1] | e->accq[3 * i + 2]) != 0;
    } else {
        e->count = i + 1u;
    }
    for (k = 0; k < 3; ++k) {
        e->mag[3 * i + (uint32_t)k] = b[k];
        e->sum[k] += b[k];
        e->accq[3 * i + (uint32_t)k] = q[k];
    }
    e->n_static += (q[0] | q[1] | q[2]) != 0;
    e->stamp[i] = e->clock;
    e->region[i] = region;
    e->occ[region]++;
}

/* The accelerometer sample's unit vector x 32767 into q when it reads
 * gravity alone: this and the EC_ONLINE_STATIC_WINDOW - 1 samples before it
 * read |a| within static_tol_g of 1 g, with a std of |a| of at most
 * static_max_std_g; else q = 0. |a|, not the vector: turning the device
 * turns gravity in its axes but keeps |a| (a rotating hand-held device
 * would never be static by the vector's std), while an acceleration of the
 * device changes |a|. Without an accelerometer, 0. */
static void static_unit(ec_online *e, const float *a, int16_t q[3])
{
    const uint32_t w = EC_ONLINE_STATIC_WINDOW;
    float m, mean = 0.0f, var = 0.0f;
    uint32_t i;
    int k;
    q[0] = q[1] = q[2] = 0;
    if (!a) {
        e->acc_run = 0u;
        return;
    }
    m = sqrtf(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (!(fabsf(m - 1.0f) <= e->cfg.static_tol_g)) { /* NaN and inf fail too */
        e->acc_run = 0u;
        return;
    }
    e->acc_ring[e->acc_head] = m;
    e->acc_head = (e->acc_head + 1u) % w;
    if (++e->acc_run < w) return;
    e->acc_run = w;
    for (i = 0; i < w; ++i) mean += e->acc_ring[i] * (1.0f / (float)w);
    for (i = 0; i < w; ++i) var += (e->acc_ring[i] - mean) * (e->acc_ring[i] - mean);
    if (!(sqrtf(var / (float)w) <= e->cfg.static_max_std_g)) return;
    if (e->acc_noise_n < EC_ONLINE_NOISE_WINDOWS) e->acc_noise_n++;
    e->acc_noise_var += (var / (float)(w - 1u) - e->acc_noise_var) / (float)e->acc_noise_n;
    for (k = 0; k < 3; ++k) q[k] = (int16_t)lrintf(a[k] / m * 32767.0f);
}

ec_status ec_online_update(ec_online *e, const float b[3], float t_s)
{
    return ec_online_update_accel(e, b, NULL, t_s);
}

ec_status ec_online_update_accel(ec_online *e, const float b[3], const float *accel_g, float t_s)
{
    float d[3];
    uint32_t i, slot;
    uint16_t r;
    int16_t q[3];
    int k;
    if (!e || !b) return EC_ERR_NULL;
    /* squares and sums of larger values overflow (then NaN reaches the binning);
     * one bound test passes a good sample, NaN and inf fail it too */
    if (!(fabsf(b[0]) <= EC_ONLINE_MAX_ABS_UT && fabsf(b[1]) <= EC_ONLINE_MAX_ABS_UT &&
          fabsf(b[2]) <= EC_ONLINE_MAX_ABS_UT))
        return isfinite(b[0]) && isfinite(b[1]) && isfinite(b[2]) ? EC_ERR_ARGUMENT
                                                                  : EC_ERR_NONFINITE;
    static_unit(e, accel_g, q);
    e->clock++;
    e->time_s = t_s >= 0.0f ? t_s : e->time_s + 1.0f / e->cfg.update_rate_hz;
    if (e->have_cal && !e->stale) { /* does the calibration still fit? */
        ec_mc_calibrate_one(&e->cal, b, d);
        {
            const float m = fabsf(sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) /
                                  e->cal.field_ut - 1.0f);
            e->misfit += (m - e->misfit) / (float)e->cfg.change_window;
        }
        if (e->clock - e->cal_clock >= e->cfg.change_window &&
            e->misfit > 0.01f * e->cfg.change_misfit_pct) {
            ec_online_clear(e);
            e->stale = 1;
            e->misfit = 0.0f;
            e->last_event = EC_ONLINE_RESET;
            e->n_resets++;
            e->last_round = e->clock;
        }
    }
    if (!e->have_cal || e->stale) /* else d is the calibrated b from above */
        /* direction from the buffer's mean: the hard iron dominates raw directions */
        for (k = 0; k < 3; ++k) d[k] = e->count ? b[k] - e->sum[k] / (float)e->count : 0.0f;
    r = region_of(e, d);
    /* Until the buffer is full every new sample is appended, so a fit can
     * start after the first hundred-odd updates (one sample per region took
     * ~5 updates per stored sample). Full: a sample replaces one in its
     * region, or, in a new region, retires the oldest sample of a region
     * that holds several: coverage is never given up, and one exists, as
     * a full buffer holds more samples than there are regions. Duplicates
     * are looked for in the sample's region and among the last
     * EC_ONLINE_RECENT samples stored (the scan's cost: the region test is a
     * few instructions, the L1 distance a dozen; and before the first
     * calibration a still device's region is that of its noise, random). */
    for (i = 0; i < EC_ONLINE_RECENT; ++i) {
        const uint32_t j = e->recent[i];
        if (j < e->count && /* a slot of before a clear is no sample */
            fabsf(b[0] - e->mag[3 * j]) + fabsf(b[1] - e->mag[3 * j + 1]) +
                fabsf(b[2] - e->mag[3 * j + 2]) <
            e->cfg.min_distance_ut)
            return EC_OK; /* not stored twice */
    }
    {
        const int full = e->count == e->cfg.capacity, retire = full && e->occ[r] == 0u;
        uint32_t here = e->count, shared = 0u, best = 0xFFFFFFFFu;
        for (i = 0; i < e->count; ++i) {
            const uint16_t ri = e->region[i];
            if (ri == r) {
                const float l1 = fabsf(b[0] - e->mag[3 * i]) + fabsf(b[1] - e->mag[3 * i + 1]) +
                                 fabsf(b[2] - e->mag[3 * i + 2]);
                if (l1 < e->cfg.min_distance_ut) return EC_OK; /* not stored twice */
                here = i;
            } else if (retire && e->occ[ri] > 1u && e->stamp[i] < best) {
                best = e->stamp[i], shared = i;
            }
        }
        slot = !full ? e->count : here < e->count ? here : shared;
    }
    store(e, slot, b, q, r);
    /* appended while the round's first fit is still folding (the job
     * refuses once past its fold, and reads no slot beyond its count):
     * into its snapshot too, so the round does not decide on samples a
     * fold-length old (the buffer only appends until full, so the
     * snapshot is its prefix) */
    if (e->fitting && slot == e->round_count && e->round_next == 1) {
        memcpy(e->snap + 3u * slot, b, 3u * sizeof *b); /* what extend checks */
        memcpy(e->snapq + 3u * slot, q, 3u * sizeof *q);
        if (ec_magcal_job_extend(&e->job, slot + 1u)) {
            e->round_count++;
            e->round_static += (q[0] | q[1] | q[2]) != 0;
        }
    }
    e->recent[e->recent_head] = (uint16_t)slot;
    e->recent_head = (e->recent_head + 1u) % EC_ONLINE_RECENT;
    return EC_OK;
}

/* Start the job of the round's next model; 0 when the round is over. A
 * lower model whose coverage bound the round's 10-element fit already
 * missed is skipped: coverage is a property of the samples' directions,
 * the same within a region or two under every model, so its fit could not
 * pass (skipping it halves the wait for the first calibration). */
static int next_job(ec_online *e)
{
    while (e->round_next < 3 && e->round_models[e->round_next] != 0) {
        const int32_t m = e->round_models[e->round_next++];
        const int k = ec_mc_model_index(m);
        if (e->round_ten_coverage_pct >= 0.0f &&
            e->round_ten_coverage_pct < e->cfg.limits.min_coverage_pct[k])
            continue;
        if (ec_magcal_job_start(&e->job, (ec_magcal_model)m, e->snap, e->round_count, 0.0f) == EC_OK) {
            /* a fit refused on coverage or on its heading sigma needs no
             * more figures, unless the aided fit (which stands in for the
             * 10-element coverage bound and has its own sigma) may follow */
            if (!(m == 10 && e->round_static >= (uint32_t)e->cfg.limits.min_samples[2])) {
                e->job.stop_below_coverage_pct = e->cfg.limits.min_coverage_pct[k];
                e->job.stop_above_sigma_deg = e->cfg.limits.max_heading_sigma_deg;
            }
            return 1;
        }
    }
    return 0;
}

static int start_round(ec_online *e)
{
    int k = 0;
    const int32_t models[3] = {10, 7, 4};
    const uint16_t mins[3] = {e->cfg.min_samples[2], e->cfg.min_samples[1], e->cfg.min_samples[0]};
    int j;
    for (j = 0; j < 3; ++j)
        if (e->count >= mins[j]) e->round_models[k++] = models[j];
    for (; k < 3; ++k) e->round_models[k] = 0;
    memcpy(e->snap, e->mag, (size_t)e->count * 3u * sizeof(float));
    memcpy(e->snapq, e->accq, (size_t)e->count * 3u * sizeof(int16_t));
    e->round_count = e->count;
    e->round_static = e->n_static;
    e->aided_running = 0;
    e->round_next = 0;
    e->round_ten_error_pct = -1.0f;
    e->round_ten_coverage_pct = -1.0f;
    e->last_round = e->clock;
    e->fitting = next_job(e);
    return e->fitting;
}

/* Settle a finished candidate with reasons why; 1 when it was accepted. */
static int settle(ec_online *e, uint32_t why, const ec_magcal_result *fit,
                  const ec_magcal_figures *fig, int32_t model, int32_t aided)
{
    e->last_model = model;
    e->last_aided = aided;
    e->last_reasons = why;
    if (why != 0u) return 0;
    /* Better: a lower fit error than the current's aged one, a higher model,
     * or (beyond the companion software's rules) a lower predicted heading
     * uncertainty - fit errors are noise-dominated once the model is right,
     * so without it a first, partial-coverage calibration would never be
     * replaced by the fuller ones that follow. */
    if (e->have_cal && !e->stale && fit->fit_error_pct > ec_online_aged_error_pct(e) &&
        model <= e->cal.model && !(fig->heading_sigma_deg < e->cal_figures.heading_sigma_deg)) {
        e->last_reasons = EC_ONLINE_NOT_BETTER;
        return 0; /* not better than what we have */
    }
    e->cal = *fit;
    e->cal_figures = *fig;
    e->cal_figures_known = 1;
    e->cal_aided = aided;
    e->have_cal = 1;
    e->stale = 0;
    e->cal_time_s = e->time_s;
    e->cal_clock = e->clock;
    e->misfit = 0.0f;
    return 1;
}

/* Decide on the finished magnetometer-only job; 1 when it was accepted. */
static int decide(ec_online *e)
{
    const ec_magcal_job *j = &e->job;
    uint32_t why;
    if (j->status != EC_OK) {
        why = EC_MAGCAL_FIT_FAILED;
    } else {
        why = ec_magcal_reasons(&j->fit, &j->figures, e->round_count, &e->cfg.limits);
        if (j->model == 10) {
            e->round_ten_error_pct = j->fit.fit_error_pct;
            e->round_ten_coverage_pct = j->figures.coverage_pct;
        }
        else if (e->round_ten_error_pct >= 0.0f &&
                 ec_magcal_model_too_simple(j->fit.fit_error_pct, e->round_ten_error_pct))
            why |= EC_MAGCAL_MODEL_TOO_SIMPLE;
    }
    return settle(e, why, &j->fit, &j->figures, j->model, 0);
}

/* After a refused 10-element fit, start the aided fit from it when the
 * snapshot holds enough static samples (the 10-element minimum count);
 * 1 when it started. The mounting rotation is not fitted: the firmware's
 * HAL aligns the sensors (hal.h), and 3 more unknowns cost slices. */
static int start_aided(ec_online *e)
{
    const ec_magcal_job *j = &e->job;
    if (j->model != 10 || j->status != EC_OK ||
        e->round_static < (uint32_t)e->cfg.limits.min_samples[2])
        return 0;
    if (ec_aided_i_job_start(&e->ajob, &j->fit, 0, e->snap, NULL, NULL, e->snapq, e->round_count,
                             0.0f, 0) != EC_OK)
        return 0;
    e->aided_running = 1;
    return 1;
}

static float accel_noise_g(const ec_online *e)
{
    return e->acc_noise_n ? sqrtf(e->acc_noise_var) : 0.0f;
}

/* Decide on the finished aided fit by the aided acceptance
 * (ec_aided_reasons, the offline calibration's verdict) under the
 * engine's limits and aided bounds. Coverage, field spread and wobble are
 * the algebraic start's (the aided fit moves directions by far less than a
 * region); the centre and soft-iron sigmas are not measured (NaN). The
 * dip spread bound widens with the accelerometer noise the static windows
 * measured, about 1 g (the static test's level). */
static int decide_aided(ec_online *e)
{
    const ec_aided_result *a = &e->ajob.out;
    ec_magcal_figures fig = e->job.figures;
    fig.hard_iron_sigma_ut = NAN;
    fig.soft_iron_sigma = NAN;
    if (e->ajob.status != EC_OK) return settle(e, EC_MAGCAL_FIT_FAILED, &a->fit, &fig, 10, 1);
    fig.fit_error_pct = a->fit.fit_error_pct;
    fig.heading_sigma_deg = a->heading_sigma_deg;
    return settle(e,
                  ec_aided_reasons(EC_MAGCAL_MODEL_10, a, &fig, e->round_count, accel_noise_g(e),
                                   1.0f, &e->cfg.limits, &e->cfg.aided),
                  &a->fit, &fig, 10, 1);
}

/* The end of a candidate: accepted ends the round (but for the figures
 * still pending in the magnetometer-only job), else the next model. */
static ec_online_event round_on(ec_online *e, int accepted, int pending)
{
    if (accepted) {
        e->n_accepted++;
        e->figures_pending = pending;
        e->fitting = pending;
        return EC_ONLINE_ACCEPTED;
    }
    if (next_job(e)) return EC_ONLINE_NONE;
    e->n_rejected++;
    e->fitting = 0;
    return EC_ONLINE_REJECTED;
}

ec_status ec_online_step(ec_online *e, ec_online_event *event)
{
    ec_online_event ev = EC_ONLINE_NONE;
    if (!e) return EC_ERR_NULL;
    if (e->last_event == EC_ONLINE_RESET) { /* reported once, from update() */
        ev = EC_ONLINE_RESET;
        e->last_event = EC_ONLINE_NONE;
    } else if (!e->fitting) {
        /* without a current calibration rounds run back to back: the first
         * calibration is what the user waits for (a round every 50 updates
         * took a median of 346 updates to it, back to back 328; now 314,
         * bench/bench_online_latency.py) */
        const uint32_t every = e->have_cal && !e->stale
                                   ? e->cfg.fit_interval
                                   : 1u;
        if (e->count >= e->cfg.min_samples[0] && e->clock - e->last_round >= every)
            (void)start_round(e);
    } else if (e->figures_pending) {
        if (!ec_magcal_job_step(&e->job, e->cfg.slice_samples)) {
            /* the calibration is this round's: any other ends the round */
            e->cal_figures.field_spread_pct = e->job.figures.field_spread_pct;
            e->cal_figures.wobble_pct = e->job.figures.wobble_pct;
            e->figures_pending = 0;
            e->fitting = 0;
        }
    } else if (e->aided_running) {
        if (!ec_aided_i_job_step(&e->ajob, e->cfg.slice_samples)) {
            e->aided_running = 0;
            /* its spread and wobble are the paused algebraic job's */
            ev = round_on(e, decide_aided(e), 1);
        }
    } else {
        /* decided once the acceptance's figures are known: the spread and
         * wobble passes, reported only, come after an acceptance (they were
         * a third of an accepted round) */
        if (!e->job_ready) {
            const int more = ec_magcal_job_step(&e->job, e->cfg.slice_samples);
            e->job_ready = !more ? 2 : ec_magcal_job_decidable(&e->job);
        } else {
            /* a step of its own: a decision and the next job's start cost
             * ~5 000 instructions, too many beside a full slice */
            const int accepted = decide(e), more = e->job_ready == 1;
            e->job_ready = 0;
            if (accepted || !start_aided(e)) ev = round_on(e, accepted, more);
        }
    }
    if (event) *event = ev;
    return EC_OK;
}

/* ---- persistence ---------------------------------------------------------------- */

/* CRC-32, IEEE 802.3 (reflected polynomial 0xEDB88320), bitwise: no table. */
static uint32_t crc32(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; ++i) {
        c ^= p[i];
        for (k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

ec_status ec_online_save(const ec_online *e, uint8_t blob[EC_ONLINE_BLOB_BYTES])
{
    const ec_magcal_result *c;
    int k;
    if (!e || !blob) return EC_ERR_NULL;
    if (!e->have_cal) return EC_ERR_NO_CALIBRATION;
    c = &e->cal;
    memset(blob, 0, EC_ONLINE_BLOB_BYTES);
    blob[0] = 'E', blob[1] = 'C', blob[2] = 'M', blob[3] = 'C';
    blob[4] = 1u, blob[5] = 0u;                       /* version 1 */
    blob[6] = (uint8_t)EC_ONLINE_BLOB_BYTES, blob[7] = 0u; /* length */
    blob[8] = (uint8_t)c->model;
    blob[9] = (uint8_t)(c->refined ? 1u : 0u);
    ec_i_put_f32(blob + 12, c->hard_iron_ut.x);
    ec_i_put_f32(blob + 16, c->hard_iron_ut.y);
    ec_i_put_f32(blob + 20, c->hard_iron_ut.z);
    for (k = 0; k < 9; ++k) ec_i_put_f32(blob + 24 + 4 * k, c->inv_soft_iron.m[k / 3][k % 3]);
    ec_i_put_f32(blob + 60, c->field_ut);
    ec_i_put_f32(blob + 64, c->fitted_field_ut);
    ec_i_put_f32(blob + 68, c->fit_error_pct);
    ec_i_put_u32(blob + 72, crc32(blob, 72));
    return EC_OK;
}

/* Could the engine have accepted this calibration? (ec_online_restore's list) */
static int plausible(const ec_magcal_result *c, const ec_magcal_limits *l)
{
    float w[9];
    int k;
    if (!(fabsf(c->hard_iron_ut.x) <= EC_ONLINE_MAX_ABS_UT &&
          fabsf(c->hard_iron_ut.y) <= EC_ONLINE_MAX_ABS_UT &&
          fabsf(c->hard_iron_ut.z) <= EC_ONLINE_MAX_ABS_UT))
        return 0;
    if (!(c->field_ut >= l->min_field_ut && c->field_ut <= l->max_field_ut)) return 0;
    /* the acceptance's own field bound (ec_magcal_reasons: field_range) */
    if (!(c->fitted_field_ut >= l->min_field_ut && c->fitted_field_ut <= l->max_field_ut))
        return 0;
    if (!(c->fit_error_pct >= 0.0f && c->fit_error_pct <= l->max_fit_error_pct)) return 0;
    for (k = 0; k < 9; ++k) w[k] = c->inv_soft_iron.m[k / 3][k % 3];
    /* the model's shape, exact in every fit (ec_mc_params_to_l): 4 is a
     * sphere, W^-1 = s I; 7 a diagonal W^-1 */
    if (c->model != 10 && !(w[1] == 0.0f && w[2] == 0.0f && w[3] == 0.0f && w[5] == 0.0f &&
                            w[6] == 0.0f && w[7] == 0.0f))
        return 0;
    if (c->model == 4 && !(w[0] == w[4] && w[4] == w[8])) return 0;
    /* entries of a det-1 matrix within the ratio bound are O(1): the symmetry
     * tolerance is absolute */
    if (!(fabsf(w[1] - w[3]) <= 1e-5f && fabsf(w[2] - w[6]) <= 1e-5f &&
          fabsf(w[5] - w[7]) <= 1e-5f))
        return 0;
    if (!(fabsf(ec_mc_det3(w) - 1.0f) <= EC_ONLINE_DET_TOLERANCE)) return 0;
    return ec_mc_sym3_ratio_ok(w, l->max_soft_iron_ratio);
}

/* Make a checked calibration the current one. Nothing measured its
 * figures: unknown, never 0 (a 0 sigma could never be beaten in settle(), a
 * 0 % coverage would be a false figure). */
static void adopt(ec_online *e, const ec_magcal_result *c)
{
    e->cal = *c;
    e->cal_figures.coverage_pct = NAN;
    e->cal_figures.field_spread_pct = NAN;
    e->cal_figures.wobble_pct = NAN;
    e->cal_figures.fit_error_pct = c->fit_error_pct;
    e->cal_figures.hard_iron_sigma_ut = INFINITY;
    e->cal_figures.soft_iron_sigma = INFINITY;
    e->cal_figures.heading_sigma_deg = INFINITY;
    e->cal_figures_known = 0;
    e->cal_aided = 0; /* the source does not say; the engine knows no more */
    e->have_cal = 1;
    e->stale = 0;
    e->cal_time_s = e->time_s;
    e->cal_clock = e->clock;
    e->misfit = 0.0f;
}

ec_status ec_online_restore(ec_online *e, const uint8_t blob[EC_ONLINE_BLOB_BYTES])
{
    ec_magcal_result c;
    int k;
    if (!e || !blob) return EC_ERR_NULL;
    if (blob[0] != 'E' || blob[1] != 'C' || blob[2] != 'M' || blob[3] != 'C' || blob[4] != 1u ||
        blob[5] != 0u || blob[6] != EC_ONLINE_BLOB_BYTES || blob[7] != 0u || blob[10] != 0u ||
        blob[11] != 0u || ec_i_get_u32(blob + 72) != crc32(blob, 72) ||
        !(blob[8] == 4u || blob[8] == 7u || blob[8] == 10u) || blob[9] > 1u)
        return EC_ERR_BLOB;
    memset(&c, 0, sizeof c);
    c.model = blob[8];
    c.refined = blob[9];
    c.hard_iron_ut.x = ec_i_get_f32(blob + 12);
    c.hard_iron_ut.y = ec_i_get_f32(blob + 16);
    c.hard_iron_ut.z = ec_i_get_f32(blob + 20);
    for (k = 0; k < 9; ++k) c.inv_soft_iron.m[k / 3][k % 3] = ec_i_get_f32(blob + 24 + 4 * k);
    c.field_ut = ec_i_get_f32(blob + 60);
    c.fitted_field_ut = ec_i_get_f32(blob + 64);
    c.fit_error_pct = ec_i_get_f32(blob + 68);
    for (k = 12; k < 72; k += 4)
        if (!isfinite(ec_i_get_f32(blob + k))) return EC_ERR_BLOB;
    if (!plausible(&c, &e->cfg.limits)) return EC_ERR_BLOB;
    adopt(e, &c);
    return EC_OK;
}

ec_status ec_online_adopt_motioncal(ec_online *e, const ec_motioncal_cal *cal)
{
    ec_magcal_result c;
    const float(*w)[3];
    if (!e || !cal) return EC_ERR_NULL;
    w = cal->inv_soft_iron.m;
    memset(&c, 0, sizeof c);
    /* the packet names no model: the shape of W^-1 does (what plausible()
     * requires of each model) */
    if (w[0][1] != 0.0f || w[0][2] != 0.0f || w[1][2] != 0.0f || w[1][0] != 0.0f ||
        w[2][0] != 0.0f || w[2][1] != 0.0f)
        c.model = 10;
    else
        c.model = (w[0][0] == w[1][1] && w[1][1] == w[2][2]) ? 4 : 7;
    c.hard_iron_ut = cal->hard_iron_ut;
    c.inv_soft_iron = cal->inv_soft_iron;
    c.field_ut = cal->field_ut;
    c.fitted_field_ut = cal->field_ut;
    /* no fit error in the packet: the most the acceptance allows, so that a
     * fit of the engine's own with a lower error counts as better */
    c.fit_error_pct = e->cfg.limits.max_fit_error_pct;
    if (!(isfinite(c.hard_iron_ut.x) && isfinite(c.hard_iron_ut.y) && isfinite(c.hard_iron_ut.z) &&
          isfinite(c.field_ut)))
        return EC_ERR_ARGUMENT;
    if (!plausible(&c, &e->cfg.limits)) return EC_ERR_ARGUMENT;
    adopt(e, &c);
    return EC_OK;
}

ec_status ec_online_calibration(const ec_online *e, ec_magcal_result *cal,
                                ec_magcal_figures *figures)
{
    if (!e || !cal) return EC_ERR_NULL;
    if (!e->have_cal) return EC_ERR_NO_CALIBRATION;
    *cal = e->cal;
    if (figures) *figures = e->cal_figures;
    return EC_OK;
}

ec_status ec_online_get_state(const ec_online *e, ec_online_state *state)
{
    if (!e || !state) return EC_ERR_NULL;
    state->has_calibration = e->have_cal;
    state->stale = e->stale;
    state->fitting = e->fitting;
    state->calibration_aided = e->cal_aided;
    state->figures_known = e->cal_figures_known;
    state->stored_samples = e->count;
    state->static_samples = e->n_static;
    state->updates = e->clock;
    state->last_model = e->last_model;
    state->last_aided = e->last_aided;
    state->last_reasons = e->last_reasons;
    state->n_accepted = e->n_accepted;
    state->n_rejected = e->n_rejected;
    state->n_resets = e->n_resets;
    state->calibration_time_s = e->cal_time_s;
    state->accel_noise_g = accel_noise_g(e);
    return EC_OK;
}

const char *ec_online_event_str(ec_online_event event)
{
    switch (event) {
    case EC_ONLINE_NONE: return "none";
    case EC_ONLINE_ACCEPTED: return "accepted";
    case EC_ONLINE_REJECTED: return "rejected";
    case EC_ONLINE_RESET: return "reset";
    }
    return "unknown";
}
