/* ec_accelcal_six_pose, ec_accelcal_fit and ec_accelcal_apply on arbitrary
 * floats. Contract: no crash; six_pose refuses a non-finite pose with
 * EC_ERR_NONFINITE; under EC_OK the offset and gain are finite (or, from
 * the fit only, all NaN with fit_failed), every figure that is not finite
 * carries its reason, so an accepted result (no reasons) is finite
 * throughout; an accepted calibration maps a unit vector to a finite one. */
#include "ecompass/accelcal.h"
#include "fuzz.h"

#define MAXN 64

static const uint32_t KNOWN = EC_ACCELCAL_TOO_FEW_SAMPLES | EC_ACCELCAL_LOW_COVERAGE |
                              EC_ACCELCAL_SCALE_RANGE | EC_ACCELCAL_FIT_ERROR |
                              EC_ACCELCAL_CROSS_AXIS | EC_ACCELCAL_FIT_FAILED;

static void check_ok(const ec_accelcal_result *r)
{
    const float b[3] = {r->offset.x, r->offset.y, r->offset.z};
    float k[9], c[3];
    const float e[3] = {0.0f, 0.0f, 1.0f};
    int i;
    for (i = 0; i < 9; ++i) k[i] = r->gain.m[i / 3][i % 3];
    FUZZ_ASSERT((r->reasons & ~KNOWN) == 0u);
    if (r->reasons & EC_ACCELCAL_FIT_FAILED) {
        FUZZ_ASSERT(all_nan(b, 3) && all_nan(k, 9));
        return;
    }
    FUZZ_ASSERT(all_finite(b, 3) && all_finite(k, 9));
    FUZZ_ASSERT(isfinite(r->fit_error_pct) || (r->reasons & EC_ACCELCAL_FIT_ERROR));
    FUZZ_ASSERT(isfinite(r->coverage_pct) || (r->reasons & EC_ACCELCAL_LOW_COVERAGE));
    if (r->reasons == 0u) {
        FUZZ_ASSERT(isfinite(r->fit_error_pct) && isfinite(r->coverage_pct));
        /* a unit vector stays finite wherever K (e - b) is within float32 range */
        FUZZ_ASSERT(ec_accelcal_apply(e, 1, r, c) == EC_OK);
        {
            double bmax = 1.0, ksum = 0.0;
            for (i = 0; i < 3; ++i) bmax += fabs((double)b[i]);
            for (i = 0; i < 9; ++i) ksum += fabs((double)k[i]);
            if (bmax * ksum < 1e37) FUZZ_ASSERT(all_finite(c, 3));
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_in in = {data, size};
    const uint8_t head = fuzz_u8(&in);
    float p[3 * MAXN];
    ec_accelcal_result r;
    ec_status s;
    size_t n, i;
    if (head & 1) { /* six poses */
        for (i = 0; i < 18; ++i) p[i] = fuzz_f32(&in);
        s = ec_accelcal_six_pose(p, &r);
        FUZZ_ASSERT(s == EC_OK || s == EC_ERR_NONFINITE || s == EC_ERR_DEGENERATE);
        FUZZ_ASSERT((s == EC_ERR_NONFINITE) == !all_finite(p, 18));
        if (s == EC_OK) {
            FUZZ_ASSERT(r.model == 6 && !(r.reasons & EC_ACCELCAL_FIT_FAILED));
            FUZZ_ASSERT(r.gain.m[0][1] == 0.0f && r.gain.m[1][2] == 0.0f && r.gain.m[2][0] == 0.0f);
            check_ok(&r);
        }
        return 0;
    }
    n = in.n / 12 < MAXN ? in.n / 12 : MAXN;
    for (i = 0; i < 3 * n; ++i) p[i] = fuzz_f32(&in);
    s = ec_accelcal_fit((head & 2) ? EC_MAGCAL_MODEL_7 : EC_MAGCAL_MODEL_10, p, n, &r);
    if (s == EC_OK) {
        FUZZ_ASSERT(r.n_samples == n);
        check_ok(&r);
    }
    return 0;
}
