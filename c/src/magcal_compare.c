/*
 * How far one calibration moves what another shows: the largest angle
 * between the calibrated field directions the two give to the same raw
 * readings. A live session resends a calibration to the board only when
 * this exceeds EC_MAGCAL_RESEND_MIN_CHANGE_DEG (ecompass/magcal.h).
 */
#include "magcal_internal.h"

#include <math.h>

ec_status ec_magcal_direction_change_deg(const float *mag_ut, size_t n,
                                         const ec_magcal_result *a, const ec_magcal_result *b,
                                         float *change_deg)
{
    float worst = -1.0f;
    size_t i;
    if (!mag_ut || !a || !b || !change_deg) return EC_ERR_NULL;
    for (i = 0; i < n; ++i) {
        const float *m = mag_ut + 3 * i;
        float u[3], v[3], c[3], dot, cross;
        if (!(isfinite(m[0]) && isfinite(m[1]) && isfinite(m[2]))) continue;
        ec_mc_calibrate_one(a, m, u);
        ec_mc_calibrate_one(b, m, v);
        /* atan2(|u x v|, u.v): exact near 0, where acos of the cosine
         * loses half the float's digits (0.02 deg at float32); the core's
         * own atan2 keeps host and target bit-identical */
        c[0] = u[1] * v[2] - u[2] * v[1];
        c[1] = u[2] * v[0] - u[0] * v[2];
        c[2] = u[0] * v[1] - u[1] * v[0];
        dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        cross = sqrtf(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        if (!(dot != 0.0f || cross != 0.0f)) continue; /* a zero calibrated field: no direction */
        {
            const float deg = ec_i_atan2_deg(cross, dot);
            if (deg > worst) worst = deg; /* NaN (overflow) never replaces */
        }
    }
    if (worst < 0.0f) {
        *change_deg = INFINITY;
        return EC_ERR_ARGUMENT;
    }
    *change_deg = worst;
    return EC_OK;
}
