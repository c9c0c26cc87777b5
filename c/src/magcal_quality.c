/*
 * Quality figures and acceptance of a magnetic calibration: coverage,
 * spread, wobble, the reasons for rejection, and applying a calibration.
 */
#include "magcal_internal.h"

#include <math.h>
#include <string.h>

/* Defaults, each with its reason. A calibration that would leave a large
 * heading error must not pass: on partial coverage a sphere (4) or an
 * axis-aligned ellipsoid (7) fits a patch of a tilted ellipsoid well while V
 * is far off, so those models need the coverage at which their model error
 * shows in the fit error; the 10-element model is held by its predicted
 * heading uncertainty instead. */
const ec_magcal_limits EC_MAGCAL_LIMITS_DEFAULT = {
    /* the companion software's bounds (docs/references.md section 2) */
    .min_field_ut = 10.0f,
    .max_field_ut = 90.0f,
    /* The companion software allows 15. A 4- or 7-element fit of a
     * non-diagonal W shows 4-13 % with degrees of heading error, while 1 uT
     * of noise on 50 uT costs 2 %. */
    .max_fit_error_pct = 3.0f,
    /* % of 100 equal-area regions, for 4, 7, 10: on a hemisphere (~50 %)
     * 7-element fits of a tilted W still pass the fit-error bound with
     * 5-10 deg of heading error */
    .min_coverage_pct = {70.0f, 70.0f, 40.0f},
    .min_samples = {12u, 21u, 30u}, /* three per unknown */
    /* largest / smallest eigenvalue of W^-1 (ArduPilot allows diagonals
     * 0.2-5; a real board is near 1) */
    .max_soft_iron_ratio = 3.0f,
    /* it tracks the true heading RMS within about 2x on simulated data */
    .max_heading_sigma_deg = 1.0f,
};

/* Add (|T(b_i)| - mean)^2 over [i0, i1) into *dev2: the spread's second pass. */
void ec_mc_acc_dev2(const ec_magcal_sample_set *s, size_t i0, size_t i1, float mean, float *dev2)
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        float t[3], d;
        ec_mc_sample_raw(s, i, t);
        d = sqrtf(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) - mean;
        *dev2 += d * d;
    }
}

/* Wobble from the scaled sphere fit (c) of the calibrated samples s. */
float ec_mc_wobble_pct(const ec_magcal_sample_set *s, const float c[3], float field_ut)
{
    float o[3];
    int k;
    for (k = 0; k < 3; ++k) o[k] = s->centre[k] + s->scale * c[k];
    return 100.0f * sqrtf(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) / field_ut;
}

ec_status ec_magcal_quality(const float *mag_ut, size_t n, const ec_magcal_result *fit,
                            ec_magcal_figures *q)
{
    ec_magcal_sample_set s;
    uint32_t occupied[4] = {0u, 0u, 0u, 0u};
    float sum = 0.0f, mean, dev2 = 0.0f, c[3], l[9];
    if (!fit || !q || (n > 0 && !mag_ut)) return EC_ERR_NULL;
    if (n == 0) return EC_ERR_TOO_FEW;
    ec_mc_fit_to_samples(fit, mag_ut, n, &s);
    if (!ec_mc_acc_cover(&s, 0, n, occupied, &sum)) return EC_ERR_NONFINITE;
    q->coverage_pct = ec_mc_count_regions(occupied);
    mean = sum / (float)n;
    ec_mc_acc_dev2(&s, 0, n, mean, &dev2);
    q->field_spread_pct = 100.0f * sqrtf(dev2 / (float)n) / mean;
    /* wobble: centre of the sphere best fitting the calibrated samples */
    q->wobble_pct = NAN;
    if (n >= 4 && ec_mc_normalise(&s) && ec_mc_fit_scaled(4, &s, c, l))
        q->wobble_pct = ec_mc_wobble_pct(&s, c, fit->field_ut);
    q->fit_error_pct = ec_mc_fit_error_pct(fit, mag_ut, n);
    if (!ec_mc_fit_uncertainty(fit, mag_ut, n, q))
        q->hard_iron_sigma_ut = q->soft_iron_sigma = q->heading_sigma_deg = INFINITY;
    return EC_OK;
}

uint32_t ec_magcal_reasons(const ec_magcal_result *fit, const ec_magcal_figures *q, size_t n,
                           const ec_magcal_limits *lim)
{
    uint32_t why = 0u;
    int m;
    float wi[9];
    if (!lim) lim = &EC_MAGCAL_LIMITS_DEFAULT;
    if (!fit || !q) return EC_MAGCAL_FIT_FAILED;
    m = ec_mc_model_index(fit->model);
    if (n < lim->min_samples[m]) why |= EC_MAGCAL_TOO_FEW_SAMPLES;
    if (!(q->coverage_pct >= lim->min_coverage_pct[m])) why |= EC_MAGCAL_LOW_COVERAGE;
    if (!(fit->fitted_field_ut >= lim->min_field_ut && fit->fitted_field_ut <= lim->max_field_ut))
        why |= EC_MAGCAL_FIELD_RANGE;
    if (!(q->fit_error_pct <= lim->max_fit_error_pct)) why |= EC_MAGCAL_FIT_ERROR;
    for (m = 0; m < 9; ++m) wi[m] = fit->inv_soft_iron.m[m / 3][m % 3];
    if (!ec_mc_sym3_ratio_ok(wi, lim->max_soft_iron_ratio)) why |= EC_MAGCAL_SOFT_IRON;
    if (!(q->heading_sigma_deg <= lim->max_heading_sigma_deg)) why |= EC_MAGCAL_UNCERTAIN;
    return why;
}

/* The fit errors of noise and of a soft iron the model cannot express add
 * in quadrature, so sqrt(lower^2 - ten^2) is the |B| error the lower model
 * leaves. The ratio test alone let it reach 1.5-2 % beside 1-2 % of noise
 * (1.5 x 1.5 + 0.3 = 2.55): 0.05 off-diagonals on hand-held sets, 2-5 deg
 * of heading error accepted. 1 % of it went with 1.2-1.7 deg. */
#define EC_MC_MAX_MODEL_ERROR_PCT 1.0f

int ec_magcal_model_too_simple(float lower_pct, float ten_pct)
{
    /* written as "not within both bounds", so a NaN figure is too simple */
    return !(lower_pct <= 1.5f * ten_pct + 0.3f &&
             lower_pct * lower_pct - ten_pct * ten_pct <=
                 EC_MC_MAX_MODEL_ERROR_PCT * EC_MC_MAX_MODEL_ERROR_PCT);
}

ec_status ec_magcal_check_model(int32_t model, const float *mag_ut, size_t n,
                                float fit_error_pct, uint32_t *why)
{
    ec_magcal_result ten;
    if (!why || (n > 0 && !mag_ut)) return EC_ERR_NULL;
    if (model == EC_MAGCAL_MODEL_10 || n < (size_t)EC_MAGCAL_MODEL_10) return EC_OK;
    /* no 10-element ellipsoid: nothing to compare with, the model stands */
    if (ec_magcal_fit_algebraic(EC_MAGCAL_MODEL_10, mag_ut, n, 0.0f, &ten) != EC_OK) return EC_OK;
    if (ec_magcal_model_too_simple(fit_error_pct, ten.fit_error_pct))
        *why |= EC_MAGCAL_MODEL_TOO_SIMPLE;
    return EC_OK;
}

const char *ec_magcal_reason_str(uint32_t bit)
{
    switch (bit) {
    case EC_MAGCAL_TOO_FEW_SAMPLES: return "too_few_samples";
    case EC_MAGCAL_LOW_COVERAGE: return "insufficient_coverage";
    case EC_MAGCAL_FIELD_RANGE: return "field_out_of_range";
    case EC_MAGCAL_FIT_ERROR: return "fit_error_too_high";
    case EC_MAGCAL_SOFT_IRON: return "implausible_soft_iron";
    case EC_MAGCAL_FIT_FAILED: return "fit_failed";
    case EC_MAGCAL_UNCERTAIN: return "uncertain";
    case EC_MAGCAL_MODEL_TOO_SIMPLE: return "model_too_simple";
    default: return "unknown";
    }
}

ec_status ec_magcal_apply(const float *mag_ut, size_t n, const ec_magcal_result *fit,
                          float *calibrated_ut)
{
    ec_magcal_sample_set s;
    size_t i;
    if (!fit || (n > 0 && (!mag_ut || !calibrated_ut))) return EC_ERR_NULL;
    ec_mc_fit_to_samples(fit, mag_ut, n, &s);
    for (i = 0; i < n; ++i) {
        float t[3];
        ec_mc_sample_raw(&s, i, t);
        calibrated_ut[3 * i] = t[0];
        calibrated_ut[3 * i + 1] = t[1];
        calibrated_ut[3 * i + 2] = t[2];
    }
    return EC_OK;
}
