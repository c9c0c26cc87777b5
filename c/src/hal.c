/* HAL axis mapping; see ecompass/hal.h. */
#include "ecompass/hal.h"

#include <math.h>

#include "mathf_inline.h"

ec_status ec_hal_check(const ec_hal_map *m, int *proper)
{
    int used = 0, i, parity = 0, neg = 0;
    if (!m) return EC_ERR_NULL;
    for (i = 0; i < 3; ++i) {
        if (m->channel[i] > 2u || (m->sign[i] != 1 && m->sign[i] != -1)) return EC_ERR_HAL_MAP;
        used |= 1 << m->channel[i];
        neg += m->sign[i] < 0;
    }
    if (used != 7) return EC_ERR_HAL_MAP;
    /* det = sign(permutation) * product of signs; a permutation is odd when
     * it has exactly one fixed point (a transposition) */
    for (i = 0; i < 3; ++i) parity += m->channel[i] == (uint8_t)i;
    if (proper) *proper = ((parity == 1) ^ (neg % 2 == 1)) ? 0 : 1;
    return EC_OK;
}

ec_status ec_hal_invert(const ec_hal_map *m, ec_hal_map *inv)
{
    int i;
    ec_status st = ec_hal_check(m, NULL);
    if (st != EC_OK) return st;
    if (!inv) return EC_ERR_NULL;
    for (i = 0; i < 3; ++i) { /* product[i] = s sensor[c]  =>  sensor[c] = s product[i] */
        inv->channel[m->channel[i]] = (uint8_t)i;
        inv->sign[m->channel[i]] = m->sign[i];
    }
    return EC_OK;
}

ec_status ec_hal_apply_i16(const int16_t *in, size_t n, const ec_hal_map *m, int16_t *out)
{
    size_t k;
    int i;
    ec_status st = ec_hal_check(m, NULL);
    if (st != EC_OK) return st;
    if (n && (!in || !out)) return EC_ERR_NULL;
    for (k = 0; k < n; ++k) {
        int16_t t[3];
        for (i = 0; i < 3; ++i) {
            const int32_t v = (int32_t)m->sign[i] * (int32_t)in[3 * k + m->channel[i]];
            t[i] = (int16_t)(v > 32767 ? 32767 : v); /* -(-32768) saturates */
        }
        for (i = 0; i < 3; ++i) out[3 * k + (size_t)i] = t[i];
    }
    return EC_OK;
}

ec_status ec_hal_apply_f(const float *in, size_t n, const ec_hal_map *m, float *out)
{
    size_t k;
    int i;
    ec_status st = ec_hal_check(m, NULL);
    if (st != EC_OK) return st;
    if (n && (!in || !out)) return EC_ERR_NULL;
    for (k = 0; k < n; ++k)
        for (i = 0; i < 3; ++i)
            out[3 * k + (size_t)i] = (float)m->sign[i] * in[3 * k + m->channel[i]];
    return EC_OK;
}

ec_status ec_hal_proper(int index, ec_hal_map *m)
{
    /* 6 permutations x 8 sign patterns, keeping the proper ones in order */
    static const uint8_t perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int p, s, found = 0, i;
    if (!m) return EC_ERR_NULL;
    for (p = 0; p < 6; ++p)
        for (s = 0; s < 8; ++s) {
            int proper = 0;
            for (i = 0; i < 3; ++i) {
                m->channel[i] = perms[p][i];
                m->sign[i] = (int8_t)(((s >> i) & 1) ? -1 : 1);
            }
            (void)ec_hal_check(m, &proper);
            if (proper && found++ == index) return EC_OK;
        }
    return EC_ERR_ARGUMENT;
}

/* A result that claims nothing: identity map, not ok, no pose named. */
static void solution_clear(ec_hal_solution *out)
{
    int i;
    for (i = 0; i < 3; ++i) {
        out->map.channel[i] = (uint8_t)i;
        out->map.sign[i] = 1;
        out->change[i] = NAN;
    }
    out->ok = 0, out->proper = 0;
    out->bad_pose = EC_HAL_POSE_NONE, out->problem = EC_HAL_PROBLEM_NONE;
    out->worst_cross_ratio = NAN;
}

ec_status ec_hal_solve(const float r[6][3], float expected_sign, int has_offset,
                       ec_hal_solution *out)
{
    int axis, j, used = 0, dup_axis = -1;
    int chan[6];
    float med, ch[3];
    if (!out) return EC_ERR_NULL;
    solution_clear(out); /* written on every path, errors included */
    if (!r) return EC_ERR_NULL;
    if (!(expected_sign == 1.0f || expected_sign == -1.0f)) return EC_ERR_ARGUMENT;
    /* down - up is non-finite for a NaN or inf reading, and for finite
     * readings that overflow (3e38 - -3e38): one test covers all 18 */
    for (j = 0; j < 9; ++j)
        if (!isfinite(r[2 * (j / 3)][j % 3] - r[2 * (j / 3) + 1][j % 3])) return EC_ERR_NONFINITE;
    out->worst_cross_ratio = 0.0f;
    /* each pose's dominant channel: the vertical axis reads the full vector */
    for (j = 0; j < 6; ++j) {
        int c, best = 0;
        for (c = 1; c < 3; ++c)
            if (fabsf(r[j][c]) > fabsf(r[j][best])) best = c;
        chan[j] = best;
    }
    for (axis = 0; axis < 3; ++axis) {
        const float *down = r[2 * axis], *up = r[2 * axis + 1];
        int best = 0, c;
        float d[3];
        for (c = 0; c < 3; ++c) d[c] = down[c] - up[c];
        for (c = 1; c < 3; ++c)
            if (fabsf(d[c]) > fabsf(d[best])) best = c;
        out->map.channel[axis] = (uint8_t)best;
        out->map.sign[axis] = (int8_t)((d[best] * expected_sign) >= 0.0f ? 1 : -1);
        out->change[axis] = d[best];
        ch[axis] = fabsf(d[best]);
        for (c = 0; c < 3; ++c)
            if (c != best && fabsf(d[c]) > out->worst_cross_ratio * ch[axis])
                out->worst_cross_ratio = ch[axis] > 0.0f ? fabsf(d[c]) / ch[axis] : INFINITY;
        if (used & (1 << best)) dup_axis = axis;
        used |= 1 << best;
    }
    /* A pose pair that disagrees on its dominant channel names the pose. */
    for (axis = 0; axis < 3 && !has_offset; ++axis) {
        const int c = out->map.channel[axis];
        if (chan[2 * axis] != c || chan[2 * axis + 1] != c) {
            out->problem = EC_HAL_PROBLEM_POSE_PAIR;
            out->bad_pose = chan[2 * axis] != c ? 2 * axis : 2 * axis + 1;
            return EC_OK;
        }
    }
    if (dup_axis >= 0) { /* two axes on one channel: the later pair repeats a pose */
        out->problem = EC_HAL_PROBLEM_CHANNEL_TWICE;
        out->bad_pose = 2 * dup_axis;
        return EC_OK;
    }
    med = ch[0] > ch[1] ? (ch[1] > ch[2] ? ch[1] : (ch[0] > ch[2] ? ch[2] : ch[0]))
                        : (ch[0] > ch[2] ? ch[0] : (ch[1] > ch[2] ? ch[2] : ch[1]));
    for (axis = 0; axis < 3; ++axis)
        if (!(fabsf(ch[axis] - med) <= 0.3f * med)) {
            out->problem = EC_HAL_PROBLEM_CHANGE_SIZE;
            out->bad_pose = 2 * axis;
            return EC_OK;
        }
    if (!(out->worst_cross_ratio <= 0.3f)) { /* NaN fails */
        out->problem = EC_HAL_PROBLEM_CROSS_TALK;
        return EC_OK;
    }
    (void)ec_hal_check(&out->map, &j);
    out->proper = j;
    out->ok = 1;
    return EC_OK;
}

/* out = v / max |v_i| for a finite v; 0 for a zero vector (no direction).
 * The scaled products below stay finite for any finite v, huge or
 * subnormal (a reciprocal of a subnormal would overflow), and no angle
 * changes. */
static int scaled(const float v[3], float out[3])
{
    float m = fabsf(v[0]);
    m = fabsf(v[1]) > m ? fabsf(v[1]) : m;
    m = fabsf(v[2]) > m ? fabsf(v[2]) : m;
    if (!(m > 0.0f)) return 0;
    out[0] = v[0] / m, out[1] = v[1] / m, out[2] = v[2] / m;
    return 1;
}

/* Both vectors of a row scaled; 0 (the row is skipped) if one is zero. */
static int usable_row(const float *a, const float *m, float as[3], float ms[3])
{
    return scaled(a, as) && scaled(m, ms);
}

/* Add the unit vector of a scaled vector v to sum. */
static void add_unit(const float v[3], float sum[3])
{
    const float il = 1.0f / sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    sum[0] += v[0] * il, sum[1] += v[1] * il, sum[2] += v[2] * il;
}

/* 1 - |mean unit vector| of n directions: 0 when they all agree, about
 * rms_angle^2 / 2 for a small spread. */
static float direction_spread(const float sum[3], size_t n)
{
    const float x = sum[0] / (float)n, y = sum[1] / (float)n, z = sum[2] / (float)n;
    return 1.0f - sqrtf(x * x + y * y + z * z);
}

ec_status ec_hal_detect(const float *accel, const float *mag, size_t n, ec_hal_map *best,
                        float *best_deg, float *second_deg, float *spread_deg)
{
    float lo = INFINITY, lo2 = INFINITY, sum_a[3] = {0.0f, 0.0f, 0.0f};
    float sum_m[3] = {0.0f, 0.0f, 0.0f};
    float min_spread, s_turn, c_turn;
    size_t i, used = 0;
    int k, found = 0;
    if (!best || !best_deg || !second_deg) return EC_ERR_NULL;
    /* Every output is written before any other return: a failed call
     * leaves no stale or uninitialised result behind. */
    (void)ec_hal_proper(0, best); /* the identity */
    *best_deg = NAN;
    *second_deg = NAN;
    if (spread_deg)
        for (k = 0; k < 24; ++k) spread_deg[k] = NAN;
    if (!accel || !mag) return EC_ERR_NULL;
    if (n < 3) return EC_ERR_TOO_FEW;
    for (i = 0; i < 3 * n; ++i)
        if (!isfinite(accel[i]) || !isfinite(mag[i])) return EC_ERR_NONFINITE;
    for (i = 0; i < n; ++i) {
        float as[3], ms[3];
        if (!usable_row(accel + 3 * i, mag + 3 * i, as, ms)) continue;
        add_unit(as, sum_a);
        add_unit(ms, sum_m);
        ++used;
    }
    if (used < 3) return EC_ERR_TOO_FEW;
    ec_i_sincos_deg(EC_HAL_DETECT_MIN_TURN_DEG, &s_turn, &c_turn);
    min_spread = 1.0f - c_turn;
    /* A device that hardly turned gives a near-constant angle under every
     * mapping: all spreads are about equal and the winner is noise. */
    if (!(direction_spread(sum_a, used) >= min_spread || direction_spread(sum_m, used) >= min_spread))
        return EC_ERR_UNDETERMINED;
    for (k = 0; k < 24; ++k) {
        ec_hal_map m;
        float sum = 0.0f, mean = 0.0f, dev2 = 0.0f, sd;
        int pass;
        (void)ec_hal_proper(k, &m);
        for (pass = 0; pass < 2; ++pass) { /* mean, then spread of the angle */
            for (i = 0; i < n; ++i) {
                float a[3], b[3], mb[3], dot, cr[3], ang;
                int c;
                if (!usable_row(accel + 3 * i, mag + 3 * i, a, b)) continue;
                for (c = 0; c < 3; ++c) mb[c] = (float)m.sign[c] * b[m.channel[c]];
                dot = a[0] * mb[0] + a[1] * mb[1] + a[2] * mb[2];
                cr[0] = a[1] * mb[2] - a[2] * mb[1];
                cr[1] = a[2] * mb[0] - a[0] * mb[2];
                cr[2] = a[0] * mb[1] - a[1] * mb[0];
                ang = ec_i_atan2_deg(sqrtf(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]), dot);
                if (pass == 0) sum += ang;
                else dev2 += (ang - mean) * (ang - mean);
            }
            mean = sum / (float)used;
        }
        sd = sqrtf(dev2 / (float)used);
        if (spread_deg) spread_deg[k] = sd;
        if (!isfinite(sd)) continue; /* a NaN spread never wins */
        if (sd < lo) {
            lo2 = lo;
            lo = sd;
            *best = m;
            found = 1;
        } else if (sd < lo2) {
            lo2 = sd;
        }
    }
    if (!found) { /* unreachable with the scaling above; kept as the contract */
        if (spread_deg)
            for (k = 0; k < 24; ++k) spread_deg[k] = NAN;
        return EC_ERR_UNDETERMINED; /* *best is still the identity */
    }
    *best_deg = lo;
    *second_deg = lo2;
    return EC_OK;
}

const char *ec_hal_pose_str(ec_hal_pose pose)
{
    switch (pose) {
    case EC_HAL_POSE_NONE: return "none";
    case EC_HAL_X_DOWN: return "x_down";
    case EC_HAL_X_UP: return "x_up";
    case EC_HAL_Y_DOWN: return "y_down";
    case EC_HAL_Y_UP: return "y_up";
    case EC_HAL_Z_DOWN: return "z_down";
    case EC_HAL_Z_UP: return "z_up";
    }
    return "unknown";
}
