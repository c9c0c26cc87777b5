/* ec_hal_solve and ec_hal_detect on arbitrary floats. Contract: no crash;
 * the outputs are written on every return; solve's ok result is a proper,
 * valid map with finite changes; detect's ok result is a proper map whose
 * spread is the smallest finite one, with best <= second; an error leaves
 * the identity and NaN. */
#include "ecompass/hal.h"
#include "fuzz.h"

#define MAXN 64

static int is_identity(const ec_hal_map *m)
{
    return m->channel[0] == 0 && m->channel[1] == 1 && m->channel[2] == 2 && m->sign[0] == 1 &&
           m->sign[1] == 1 && m->sign[2] == 1;
}

/* Rows detect uses: neither vector zero. */
static size_t used_rows(const float *a, const float *m, size_t n)
{
    size_t i, k = 0;
    for (i = 0; i < n; ++i)
        k += (a[3 * i] != 0.0f || a[3 * i + 1] != 0.0f || a[3 * i + 2] != 0.0f) &&
             (m[3 * i] != 0.0f || m[3 * i + 1] != 0.0f || m[3 * i + 2] != 0.0f);
    return k;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_in in = {data, size};
    const uint8_t head = fuzz_u8(&in);
    float r[6][3], sign, acc[3 * MAXN], mag[3 * MAXN], spread[24], b1, b2, lo = INFINITY;
    ec_hal_solution sol;
    ec_hal_map best;
    ec_status s;
    size_t n, i;
    int j, proper;
    if (head & 1) { /* six-pose solve */
        for (j = 0; j < 18; ++j) r[j / 3][j % 3] = fuzz_f32(&in);
        sign = (head & 2) ? fuzz_f32(&in) : ((head & 4) ? -1.0f : 1.0f);
        memset(&sol, 0xee, sizeof sol);
        s = ec_hal_solve((const float(*)[3])r, sign, (head >> 3) & 1, &sol);
        /* written on every path (a map that is not ok may use a channel twice) */
        FUZZ_ASSERT(sol.ok == 0 || sol.ok == 1);
        FUZZ_ASSERT(sol.map.channel[0] < 3 && sol.map.channel[1] < 3 && sol.map.channel[2] < 3);
        if (s != EC_OK) {
            FUZZ_ASSERT(sol.ok == 0 && is_identity(&sol.map) && sol.bad_pose == -1);
            FUZZ_ASSERT(s == EC_ERR_ARGUMENT || s == EC_ERR_NONFINITE);
            return 0;
        }
        FUZZ_ASSERT(all_finite(&r[0][0], 18) && (sign == 1.0f || sign == -1.0f));
        FUZZ_ASSERT(all_finite(sol.change, 3));
        if (sol.ok)
            FUZZ_ASSERT(ec_hal_check(&sol.map, &proper) == EC_OK && proper == sol.proper &&
                        sol.problem == 0 && sol.bad_pose == -1);
        else FUZZ_ASSERT(sol.problem >= 1 && sol.problem <= 4);
        FUZZ_ASSERT(sol.bad_pose >= -1 && sol.bad_pose < 6);
        return 0;
    }
    n = in.n / 24 < MAXN ? in.n / 24 : MAXN;
    for (i = 0; i < 3 * n; ++i) acc[i] = fuzz_f32(&in), mag[i] = fuzz_f32(&in);
    memset(&best, 0xee, sizeof best);
    b1 = b2 = 0.0f;
    s = ec_hal_detect(acc, mag, n, &best, &b1, &b2, (head & 2) ? NULL : spread);
    FUZZ_ASSERT(ec_hal_check(&best, &proper) == EC_OK && proper == 1);
    if (s != EC_OK) {
        FUZZ_ASSERT(is_identity(&best) && isnan(b1) && isnan(b2));
        if (!(head & 2)) FUZZ_ASSERT(all_nan(spread, 24));
        FUZZ_ASSERT(s == EC_ERR_TOO_FEW || s == EC_ERR_NONFINITE || s == EC_ERR_UNDETERMINED);
        if (s == EC_ERR_TOO_FEW) FUZZ_ASSERT(used_rows(acc, mag, n) < 3);
        if (s == EC_ERR_NONFINITE) FUZZ_ASSERT(!all_finite(acc, 3 * n) || !all_finite(mag, 3 * n));
        return 0;
    }
    FUZZ_ASSERT(used_rows(acc, mag, n) >= 3 && all_finite(acc, 3 * n) && all_finite(mag, 3 * n));
    FUZZ_ASSERT(isfinite(b1) && b1 >= 0.0f && b1 <= b2 && !isnan(b2));
    if (!(head & 2)) {
        for (j = 0; j < 24; ++j)
            if (isfinite(spread[j]) && spread[j] < lo) lo = spread[j];
        FUZZ_ASSERT(lo == b1);
    }
    return 0;
}
