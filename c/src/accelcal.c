/* Accelerometer calibration; see ecompass/accelcal.h. */
#include "ecompass/accelcal.h"

#include <math.h>
#include <string.h>

#include "magcal_internal.h"

/* Defaults, each with its reason. */
const ec_accelcal_limits EC_ACCELCAL_LIMITS_DEFAULT = {
    /* three per unknown of the 10-element model, as for the magnetometer */
    .min_samples = 30u,
    /* the fit needs gravity on both sides of each axis: on a cap the
     * offset along its axis trades against that axis' scale (a hand-held
     * log, tilt <= 75 deg, covers ~37 %) */
    .min_coverage_pct = 50.0f,
    /* 0.005 g of noise gives ~0.5 %; a model error (cross-axis left out)
     * of 1 % shows as ~1 % */
    .max_fit_error_pct = 2.0f,
    /* MEMS parts are specified within a few percent per axis */
    .max_scale_ratio = 1.25f,
    /* cross-axis sensitivity is specified at 1-2 %; 5 % means a wrong fit */
    .max_cross_axis = 0.05f,
};

static uint32_t gain_reasons(const ec_mat3 *k, const ec_accelcal_limits *lim)
{
    float a[9];
    uint32_t why = 0;
    int i, j;
    for (i = 0; i < 9; ++i) a[i] = k->m[i / 3][i % 3];
    if (!ec_mc_sym3_ratio_ok(a, lim->max_scale_ratio)) why |= EC_ACCELCAL_SCALE_RANGE;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            if (i != j && !(fabsf(k->m[i][j]) <= lim->max_cross_axis * k->m[i][i]))
                why |= EC_ACCELCAL_CROSS_AXIS;
    return why;
}

/* 100 x the RMS of |cal(a)| - 1 over n rows (NaN for none); infinity when
 * a calibrated row overflows float32 (r - b of readings near 3e38 does, and
 * a zero gain times that is NaN): a figure that fails every bound. */
static float magnitude_error_pct(const ec_accelcal_result *cal, const float *a, size_t n)
{
    float e2 = 0.0f;
    size_t i;
    for (i = 0; i < n; ++i) {
        float c[3], m;
        ec_accelcal_apply(a + 3 * i, 1, cal, c);
        m = sqrtf(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) - 1.0f;
        e2 += m * m;
    }
    if (!n) return NAN;
    e2 = 100.0f * sqrtf(e2 / (float)n);
    return isnan(e2) ? INFINITY : e2;
}

ec_status ec_accelcal_six_pose(const float p[18], ec_accelcal_result *out)
{
    int c, k;
    if (!p || !out) return EC_ERR_NULL;
    for (k = 0; k < 18; ++k)
        if (!isfinite(p[k])) return EC_ERR_NONFINITE;
    memset(out, 0, sizeof *out);
    out->model = 6;
    out->n_samples = 6u;
    for (c = 0; c < 3; ++c) {
        float mean = 0.0f, s2 = 0.0f, *off = c == 0 ? &out->offset.x : c == 1 ? &out->offset.y : &out->offset.z;
        /* sixths summed: the sum of six finite floats may overflow, their
         * mean may not */
        for (k = 0; k < 6; ++k) mean += p[3 * k + c] / 6.0f;
        *off = mean;
        for (k = 0; k < 3; ++k) { /* pose pair k: axis k down and up */
            const float h = 0.5f * p[3 * (2 * k) + c] - 0.5f * p[3 * (2 * k + 1) + c];
            s2 += h * h;
        }
        if (!(s2 > 0.0f) || !isfinite(s2)) return EC_ERR_DEGENERATE;
        out->gain.m[c][c] = 1.0f / sqrtf(s2);
    }
    /* fit error over the six poses: |a| = 1 exactly only without cross-axis */
    out->fit_error_pct = magnitude_error_pct(out, p, 6);
    out->coverage_pct = 6.0f; /* six directions, at most six regions */
    out->reasons = gain_reasons(&out->gain, &EC_ACCELCAL_LIMITS_DEFAULT);
    if (!(out->fit_error_pct <= EC_ACCELCAL_LIMITS_DEFAULT.max_fit_error_pct))
        out->reasons |= EC_ACCELCAL_FIT_ERROR; /* NaN fails */
    return EC_OK;
}

ec_status ec_accelcal_fit(ec_magcal_model model, const float *a, size_t n, ec_accelcal_result *out)
{
    const ec_accelcal_limits *lim = &EC_ACCELCAL_LIMITS_DEFAULT;
    ec_magcal_result fit;
    ec_status s;
    if (!a || !out) return EC_ERR_NULL;
    if (model != EC_MAGCAL_MODEL_7 && model != EC_MAGCAL_MODEL_10) return EC_ERR_MODEL;
    memset(out, 0, sizeof *out);
    out->model = (int32_t)model;
    out->n_samples = (uint32_t)n;
    s = ec_magcal_fit(model, a, n, 1.0f, 1, &fit); /* |a| = 1 g */
    if (s == EC_ERR_DEGENERATE) {
        out->reasons = EC_ACCELCAL_FIT_FAILED;
        out->offset.x = out->offset.y = out->offset.z = NAN;
        out->fit_error_pct = out->coverage_pct = NAN;
        {
            int k;
            for (k = 0; k < 9; ++k) out->gain.m[k / 3][k % 3] = NAN;
        }
        return EC_OK;
    }
    if (s != EC_OK) return s;
    out->offset = fit.hard_iron_ut;
    out->gain = fit.inv_soft_iron;
    { /* The coverage of the gravity directions as measured, not as
       * calibrated: a fit to a board that hardly turned stretches its few
       * directions (or its noise, about a centre among the samples) over
       * the sphere. An offset of a few hundredths of a g hardly turns a
       * direction, while the regions are ~20 deg across. */
        ec_magcal_sample_set raw;
        uint32_t occupied[4] = {0u, 0u, 0u, 0u};
        float sum = 0.0f;
        memset(&raw, 0, sizeof raw);
        raw.b = a;
        raw.n = n;
        raw.has_cal = 0;
        raw.scale = 1.0f;
        if (!ec_mc_acc_cover(&raw, 0, n, occupied, &sum)) return EC_ERR_NONFINITE;
        out->coverage_pct = ec_mc_count_regions(occupied);
    }
    /* the RMS error of |a| in %, which the magnetometer's fit error
     * approximates; exact here */
    out->fit_error_pct = magnitude_error_pct(out, a, n);
    out->reasons = gain_reasons(&out->gain, lim);
    if (n < lim->min_samples) out->reasons |= EC_ACCELCAL_TOO_FEW_SAMPLES;
    if (!(out->coverage_pct >= lim->min_coverage_pct)) out->reasons |= EC_ACCELCAL_LOW_COVERAGE;
    if (!(out->fit_error_pct <= lim->max_fit_error_pct)) out->reasons |= EC_ACCELCAL_FIT_ERROR;
    return EC_OK;
}

ec_status ec_accelcal_apply(const float *r, size_t n, const ec_accelcal_result *cal, float *out)
{
    size_t i;
    if (!cal || !r || !out) return EC_ERR_NULL;
    for (i = 0; i < n; ++i) {
        const float d[3] = {r[3 * i] - cal->offset.x, r[3 * i + 1] - cal->offset.y,
                            r[3 * i + 2] - cal->offset.z};
        int k;
        for (k = 0; k < 3; ++k)
            out[3 * i + (size_t)k] = cal->gain.m[k][0] * d[0] + cal->gain.m[k][1] * d[1] +
                                     cal->gain.m[k][2] * d[2];
    }
    return EC_OK;
}

const char *ec_accelcal_reason_str(uint32_t bit)
{
    switch (bit) {
    case EC_ACCELCAL_TOO_FEW_SAMPLES: return "too_few_samples";
    case EC_ACCELCAL_LOW_COVERAGE: return "insufficient_coverage";
    case EC_ACCELCAL_SCALE_RANGE: return "implausible_scale";
    case EC_ACCELCAL_FIT_ERROR: return "fit_error_too_high";
    case EC_ACCELCAL_CROSS_AXIS: return "implausible_cross_axis";
    case EC_ACCELCAL_FIT_FAILED: return "fit_failed";
    default: return "unknown";
    }
}
