/* ec_compass_batch / solve / tilt on arbitrary floats. Contract: no crash;
 * an ok row has finite outputs, an orthonormal R whose third column is the
 * accelerometer direction, a unit quaternion and angles in range; any other
 * row has NaN everywhere; n_ok counts the ok rows; the batch equals the
 * scalar solve bit for bit; the heading-only call agrees with both (status,
 * heading within 1e-4 deg); a calibration with NaN or infinity is refused
 * with nothing written. */
#include "ecompass/compass.h"
#include "fuzz.h"

#define MAXN 40

/* Bc = W^-1 (m - V) in float, in the core's order of operations: the check
 * below is of what follows from Bc, not of the rounding of Bc itself. */
static void calibrated(const ec_calibration *c, const float *m, float bc[3])
{
    const float px = m[0] - (c ? c->hard_iron_ut.x : 0.0f);
    const float py = m[1] - (c ? c->hard_iron_ut.y : 0.0f);
    const float pz = m[2] - (c ? c->hard_iron_ut.z : 0.0f);
    int k;
    for (k = 0; k < 3; ++k)
        bc[k] = c ? c->inv_soft_iron.m[k][0] * px + c->inv_soft_iron.m[k][1] * py +
                        c->inv_soft_iron.m[k][2] * pz
                  : (k == 0 ? px : k == 1 ? py : pz);
}

static void check_row(ec_frame f, const float *a, const float *bc, const float *r,
                      const float *q, const float *o6, uint8_t st)
{
    if (st == EC_COMPASS_OK) {
        /* columns of R: (north, east, down) in NED, (east, north, up) otherwise */
        const int ci_n = f == EC_FRAME_NED ? 0 : 1, ci_e = f == EC_FRAME_NED ? 1 : 0;
        const double nb = sqrt((double)bc[0] * bc[0] + (double)bc[1] * bc[1] + (double)bc[2] * bc[2]);
        double be = 0.0, bn = 0.0;
        const double na = sqrt((double)a[0] * a[0] + (double)a[1] * a[1] + (double)a[2] * a[2]);
        const double gs = f == EC_FRAME_WIN8 ? -1.0 : 1.0;
        double e = 0.0;
        int i, j, k;
        FUZZ_ASSERT(all_finite(o6, 6) && all_finite(r, 9) && all_finite(q, 4));
        for (i = 0; i < 3; ++i) /* R^T R = I */
            for (j = 0; j < 3; ++j) {
                double d = i == j ? -1.0 : 0.0;
                for (k = 0; k < 3; ++k) d += (double)r[3 * k + i] * r[3 * k + j];
                e = fabs(d) > e ? fabs(d) : e;
            }
        FUZZ_ASSERT(e < 1e-4);
        for (i = 0; i < 3; ++i) FUZZ_ASSERT(fabs(r[3 * i + 2] - gs * a[i] / na) < 1e-4);
        /* the field lies in the north-vertical plane, on the north side */
        for (i = 0; i < 3; ++i) be += r[3 * i + ci_e] * bc[i] / nb, bn += r[3 * i + ci_n] * bc[i] / nb;
        FUZZ_ASSERT(fabs(be) < 1e-4 && bn > 0.0);
        FUZZ_ASSERT(fabs(o6[5] / nb - 1.0) < 1e-5);
        FUZZ_ASSERT(fabs((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] +
                         (double)q[3] * q[3] - 1.0) < 1e-4 && q[0] >= 0.0f);
        FUZZ_ASSERT(o6[2] >= 0.0f && o6[2] < 360.0f && o6[3] >= 0.0f && o6[3] < 360.0f);
        FUZZ_ASSERT(o6[4] >= -90.0f && o6[4] <= 90.0f && o6[5] >= EC_COMPASS_MIN_FIELD_UT);
    } else {
        FUZZ_ASSERT(st <= EC_COMPASS_NONFINITE);
        FUZZ_ASSERT(all_nan(o6, 6) && all_nan(r, 9) && all_nan(q, 4));
    }
    if (!all_finite(a, 3)) FUZZ_ASSERT(st == EC_COMPASS_NONFINITE);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_in in = {data, size};
    const uint8_t head = fuzz_u8(&in);
    const ec_frame f = (ec_frame)(head % 4); /* 3: an unknown frame */
    float acc[3 * MAXN], mag[3 * MAXN], out[6][MAXN], rot[9 * MAXN], q[4 * MAXN];
    uint8_t st[MAXN];
    ec_compass_out o = {out[0], out[1], out[2], out[3], out[4], out[5], rot, q, st};
    ec_calibration cal;
    const int use_cal = (head >> 2) & 1;
    size_t n, i, n_ok = 99, ok = 0;
    int j;
    ec_status s;
    if (use_cal) {
        cal.hard_iron_ut.x = fuzz_f32(&in), cal.hard_iron_ut.y = fuzz_f32(&in);
        cal.hard_iron_ut.z = fuzz_f32(&in);
        for (j = 0; j < 9; ++j) cal.inv_soft_iron.m[j / 3][j % 3] = fuzz_f32(&in);
    }
    n = in.n / 24 < MAXN ? in.n / 24 : MAXN;
    for (i = 0; i < n; ++i)
        for (j = 0; j < 3; ++j) acc[3 * i + (size_t)j] = fuzz_f32(&in), mag[3 * i + (size_t)j] = fuzz_f32(&in);
    memset(st, 0xee, sizeof st);
    s = ec_compass_batch(f, acc, mag, n, use_cal ? &cal : NULL, &o, &n_ok);
    if (f > EC_FRAME_WIN8) {
        FUZZ_ASSERT(s == EC_ERR_FRAME);
        return 0;
    }
    if (use_cal && (!all_finite(&cal.hard_iron_ut.x, 3) || !all_finite(&cal.inv_soft_iron.m[0][0], 9))) {
        FUZZ_ASSERT(s == EC_ERR_NONFINITE);
        for (i = 0; i < MAXN; ++i) FUZZ_ASSERT(st[i] == 0xee);
        return 0;
    }
    FUZZ_ASSERT(s == EC_OK);
    for (i = 0; i < n; ++i) {
        float o6[6];
        ec_attitude att;
        const ec_vec3 a = {acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]};
        const ec_vec3 m = {mag[3 * i], mag[3 * i + 1], mag[3 * i + 2]};
        ec_compass_status s1;
        float roll, pitch;
        for (j = 0; j < 6; ++j) o6[j] = out[j][i];
        float bc[3];
        calibrated(use_cal ? &cal : NULL, mag + 3 * i, bc);
        check_row(f, acc + 3 * i, bc, rot + 9 * i, q + 4 * i, o6, st[i]);
        ok += st[i] == EC_COMPASS_OK;
        s1 = ec_compass_solve(f, a, m, use_cal ? &cal : NULL, &att);
        FUZZ_ASSERT((uint8_t)s1 == st[i]);
        for (j = 0; j < 6; ++j) FUZZ_ASSERT(memcmp((&att.roll_deg) + j, &o6[j], sizeof(float)) == 0);
        FUZZ_ASSERT(memcmp(&att.rotation, rot + 9 * i, 9 * sizeof(float)) == 0);
        FUZZ_ASSERT(memcmp(att.quaternion_wxyz, q + 4 * i, 4 * sizeof(float)) == 0);
        {   /* the heading-only call: the solve's status and heading */
            float h = 0.0f;
            const ec_compass_status sh = ec_compass_heading(f, a, m, use_cal ? &cal : NULL, &h);
            FUZZ_ASSERT((uint8_t)sh == st[i]);
            if (sh == EC_COMPASS_OK) {
                const double d = fmod(fabs((double)h - o6[3]), 360.0);
                FUZZ_ASSERT(h >= 0.0f && h < 360.0f && (d < 1e-4 || d > 360.0 - 1e-4));
            } else {
                FUZZ_ASSERT(isnan(h));
            }
        }
        s1 = ec_compass_tilt(f, a, &roll, &pitch);
        FUZZ_ASSERT(s1 == EC_COMPASS_OK ? isfinite(roll) && isfinite(pitch)
                                        : isnan(roll) && isnan(pitch));
        /* the tilt is ok exactly when the full solve's accelerometer part is */
        if (st[i] == EC_COMPASS_OK) FUZZ_ASSERT(s1 == EC_COMPASS_OK);
        if (s1 == EC_COMPASS_FREE_FALL)
            FUZZ_ASSERT(st[i] == EC_COMPASS_FREE_FALL || st[i] == EC_COMPASS_NONFINITE);
        if (!all_finite(mag + 3 * i, 3)) FUZZ_ASSERT(st[i] == EC_COMPASS_NONFINITE);
    }
    FUZZ_ASSERT(n_ok == ok);
    return 0;
}
