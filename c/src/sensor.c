/* Sensor error models; the order and draws are documented in ecompass/sensor.h. */
#include "ecompass/sensor.h"

#include <math.h>

#include "counts_inline.h"
#include "mathf_inline.h"
#include "rng_inline.h"

const ec_sensor_model EC_SENSOR_IDEAL = {
    .bias = {.x = 0.0f, .y = 0.0f, .z = 0.0f},
    .scale_error = {.x = 0.0f, .y = 0.0f, .z = 0.0f},
    .misalignment = {.m = {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}},
    .noise_rms = 0.0f,
    .bias_walk = 0.0f,
    .lsb = 0.0f,
    .range = 0.0f,
};

ec_status ec_sensor_seed(ec_rng *rng, uint64_t seed)
{
    ec_rng skip;
    uint64_t sm = seed;
    if (!rng) return EC_ERR_NULL;
    /* o1..o4 belong to the simulation's orientation and noise streams */
    ec_rng_seed_splitmix(&skip, &sm);
    ec_rng_seed_splitmix(&skip, &sm);
    ec_rng_seed_splitmix(rng, &sm);
    return EC_OK;
}

static int ok(float x, float lo) { return x >= lo && x <= EC_SENSOR_MAX_ABS; }

ec_status ec_sensor_check(const ec_sensor_model *m)
{
    const float v[6] = {m ? m->bias.x : 0.0f, m ? m->bias.y : 0.0f, m ? m->bias.z : 0.0f,
                        m ? m->scale_error.x : 0.0f, m ? m->scale_error.y : 0.0f,
                        m ? m->scale_error.z : 0.0f};
    int i;
    if (!m) return EC_ERR_NULL;
    if (!ok(m->noise_rms, 0.0f) || !ok(m->bias_walk, 0.0f)) return EC_ERR_NOISE;
    for (i = 0; i < 3; ++i)
        if (!ok(v[i], -EC_SENSOR_MAX_ABS)) return EC_ERR_CONFIG;
    /* gain 1 + s must stay positive: a sign flip is an axis map, not an error */
    for (i = 3; i < 6; ++i)
        if (!(v[i] > -1.0f && v[i] <= EC_SENSOR_MAX_ABS)) return EC_ERR_CONFIG;
    for (i = 0; i < 9; ++i)
        if (!ok(m->misalignment.m[i / 3][i % 3], -EC_SENSOR_MAX_ABS)) return EC_ERR_CONFIG;
    if (!ok(m->lsb, 0.0f) || !ok(m->range, 0.0f)) return EC_ERR_CONFIG;
    return EC_OK;
}

int ec_sensor_is_ideal(const ec_sensor_model *m)
{
    int i;
    for (i = 0; i < 9; ++i)
        if (m->misalignment.m[i / 3][i % 3] != (i % 4 == 0 ? 1.0f : 0.0f)) return 0;
    return m->bias.x == 0.0f && m->bias.y == 0.0f && m->bias.z == 0.0f &&
           m->scale_error.x == 0.0f && m->scale_error.y == 0.0f &&
           m->scale_error.z == 0.0f && m->noise_rms == 0.0f && m->bias_walk == 0.0f &&
           m->lsb == 0.0f && m->range == 0.0f;
}

/* One sensor, one sample, steps 1-5 of sensor.h; n6 = walk xyz, noise xyz. */
static int apply_one(const ec_sensor_model *m, const float *n6, float *walk, float *x)
{
    const float b[3] = {m->bias.x, m->bias.y, m->bias.z};
    const float s[3] = {m->scale_error.x, m->scale_error.y, m->scale_error.z};
    float y[3];
    int k, hit = 0;
    for (k = 0; k < 3; ++k) {
        const float *r = m->misalignment.m[k];
        y[k] = (1.0f + s[k]) * (r[0] * x[0] + r[1] * x[1] + r[2] * x[2]);
    }
    for (k = 0; k < 3; ++k) {
        float v;
        walk[k] += m->bias_walk * n6[k];
        v = y[k] + b[k] + walk[k] + m->noise_rms * n6[3 + k];
        if (m->lsb > 0.0f) {
            const float q = v / m->lsb;
            /* beyond 2^22 LSB the float spacing is already >= 1/2 LSB */
            if (fabsf(q) < 4194304.0f) v = m->lsb * ec_i_rint(q);
        }
        if (m->range > 0.0f && !(v >= -m->range && v <= m->range)) {
            v = v > 0.0f ? m->range : -m->range;
            hit = 1;
        }
        x[k] = v;
    }
    return hit;
}

ec_status ec_sensor_apply(float *accel_g, float *mag_ut, size_t n,
                          const ec_sensor_model *accel, const ec_sensor_model *mag,
                          ec_rng *rng, float *walk, uint8_t *clipped)
{
    ec_status st;
    size_t i;
    int noisy, k;
    if (!accel || !mag || !walk || (n > 0 && (!accel_g || !mag_ut))) return EC_ERR_NULL;
    if ((st = ec_sensor_check(accel)) != EC_OK || (st = ec_sensor_check(mag)) != EC_OK)
        return st;
    for (k = 0; k < 6; ++k)
        if (!(walk[k] >= -EC_SENSOR_MAX_ABS && walk[k] <= EC_SENSOR_MAX_ABS))
            return EC_ERR_NONFINITE;
    noisy = accel->noise_rms > 0.0f || accel->bias_walk > 0.0f || mag->noise_rms > 0.0f ||
            mag->bias_walk > 0.0f;
    if (noisy && !rng) return EC_ERR_NULL;
    for (i = 0; i < n; ++i) {
        float z[12] = {0.0f};
        int hit;
        if (noisy)
            for (k = 0; k < 12; k += 2) ec_i_rng_normal_pair(rng, &z[k], &z[k + 1]);
        hit = apply_one(accel, z, walk, accel_g + 3 * i);
        hit |= apply_one(mag, z + 6, walk + 3, mag_ut + 3 * i);
        if (hit && clipped) clipped[i] = 1u;
    }
    return EC_OK;
}

ec_status ec_sensor_counts(const float *values, size_t n, float counts_per_unit,
                           int16_t *counts, uint8_t *saturated)
{
    size_t i;
    int j;
    if (n && (!values || !counts)) return EC_ERR_NULL;
    if (!(counts_per_unit > 0.0f && counts_per_unit <= EC_SENSOR_MAX_SCALE)) return EC_ERR_SCALE;
    for (i = 0; i < n; ++i) {
        float sat = 0.0f;
        for (j = 0; j < 3; ++j) {
            const size_t k = 3 * i + (size_t)j;
            counts[k] = (int16_t)(int32_t)ec_i_round_clamp16(values[k] * counts_per_unit, &sat);
        }
        if (saturated && sat > 0.0f) saturated[i] = 1;
    }
    return EC_OK;
}
