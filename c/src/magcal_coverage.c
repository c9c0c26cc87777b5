/*
 * Coverage of a calibration: the share of 100 equal-area sphere regions that
 * the measured field directions reach, about the fitted hard iron: b - V,
 * not the corrected W^-1 (b - V). The hard iron is a constant offset of
 * every reading, so the directions about it are those the sensor saw; a
 * soft-iron correction fitted to too few directions stretches them over
 * the sphere (a flat turn's 7-element fit read 69 % where its field
 * directions reach 20 %). The refinement's own gate keeps the calibrated
 * directions it was tuned on (ec_mc_coverage_pct). Its own file because both the quality figures
 * (magcal_quality.c) and the decision to refine (magcal_refine.c) need it,
 * while the quality figures also need the refinement's uncertainty: kept
 * here, the dependency runs one way only.
 */
#include "magcal_internal.h"

#include <math.h>

/* Mark the regions of the directions of b_i - V (b_i itself without a
 * calibration), i in [i0, i1); add |T(b_i)| into *sum. Returns 0 on a zero
 * or non-finite sample. */
int ec_mc_acc_cover(const ec_magcal_sample_set *s, size_t i0, size_t i1, uint32_t occupied[4],
                    float *sum)
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        const float *b = s->b + 3 * i;
        float t[3], d[3], m, md;
        int k;
        ec_mc_sample_raw(s, i, t);
        for (k = 0; k < 3; ++k) d[k] = s->has_cal ? b[k] - s->v[k] : b[k];
        m = sqrtf(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        md = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(m > 0.0f) || !isfinite(m) || !(md > 0.0f) || !isfinite(md)) return 0;
        {
            const int r = ec_mc_region(d[2] / md, d[1] / md, d[0] / md, EC_MAGCAL_COVERAGE_BANDS,
                                       EC_MAGCAL_COVERAGE_SECTORS);
            occupied[r / 32] |= 1u << (r % 32);
        }
        *sum += m;
    }
    return 1;
}

float ec_mc_count_regions(const uint32_t occupied[4])
{
    int k, count = 0;
    for (k = 0; k < 100; ++k) count += (int)((occupied[k / 32] >> (k % 32)) & 1u);
    return (float)count;
}

float ec_mc_coverage_pct(const ec_magcal_result *fit, const float *mag, size_t n)
{
    /* The refinement's gate (magcal_refine.c) was measured on the
     * calibrated directions W^-1 (b - V) (docs/calibration.md), so it keeps
     * counting those; the reported figure is ec_mc_acc_cover's. */
    ec_magcal_sample_set s;
    uint32_t occupied[4] = {0u, 0u, 0u, 0u};
    size_t i;
    ec_mc_fit_to_samples(fit, mag, n, &s);
    for (i = 0; i < n; ++i) {
        float t[3], m;
        ec_mc_sample_raw(&s, i, t);
        m = sqrtf(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (!(m > 0.0f) || !isfinite(m)) break;
        {
            const int r = ec_mc_region(t[2] / m, t[1] / m, t[0] / m, 10, 10);
            occupied[r / 32] |= 1u << (r % 32);
        }
    }
    return ec_mc_count_regions(occupied);
}

ec_status ec_magcal_coverage_map(const float *mag, size_t n, const ec_magcal_result *fit,
                                 uint32_t occupied[4])
{
    float c[3] = {0.0f, 0.0f, 0.0f};
    size_t i, m = 0;
    int k;
    if (!occupied || (n > 0 && !mag)) return EC_ERR_NULL;
    for (k = 0; k < 4; ++k) occupied[k] = 0u;
    if (fit) {
        c[0] = fit->hard_iron_ut.x, c[1] = fit->hard_iron_ut.y, c[2] = fit->hard_iron_ut.z;
    } else {
        for (i = 0; i < n; ++i) {
            const float *b = mag + 3 * i;
            if (!(isfinite(b[0]) && isfinite(b[1]) && isfinite(b[2]))) continue;
            for (k = 0; k < 3; ++k) c[k] += b[k];
            ++m;
        }
        for (k = 0; m && k < 3; ++k) c[k] /= (float)m;
    }
    for (i = 0; i < n; ++i) {
        float d[3], md;
        int r;
        for (k = 0; k < 3; ++k) d[k] = mag[3 * i + (size_t)k] - c[k];
        md = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(md > 0.0f) || !isfinite(md)) continue;
        r = ec_mc_region(d[2] / md, d[1] / md, d[0] / md, EC_MAGCAL_COVERAGE_BANDS,
                         EC_MAGCAL_COVERAGE_SECTORS);
        occupied[r / 32] |= 1u << (r % 32);
    }
    return EC_OK;
}
