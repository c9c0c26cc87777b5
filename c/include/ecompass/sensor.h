/**
 * @file sensor.h
 * @brief Sensor error models applied to simulated readings.
 *
 * Per sensor, every term optional and zero by default (EC_SENSOR_IDEAL), in
 * this order, per axis k of the true reading x (output units: g or uT):
 *   1. y = (1 + s_k) (M x)_k            scale-factor error s, misalignment M
 *   2. y += b_k + w_k                   bias b; bias random walk
 *                                       w_k += sigma_w n (one step per sample,
 *                                       before the sample is produced)
 *   3. y += sigma_n n                   white noise (RMS per axis)
 *   4. y = lsb * rint(y / lsb)          quantisation, ties to even (lsb > 0;
 *                                       left as is beyond 2^22 LSB)
 *   5. |y| > range: y = +-range, flagged  full-scale saturation (range > 0)
 *
 * Draws come from a sensor stream of their own (ec_sensor_seed: SplitMix64
 * outputs o5, o6 of the simulation seed), so the simulation's orientation and
 * noise streams, and hence the noise-free golden vectors, do not change.
 * When any noise or walk sigma of either sensor is positive, each sample
 * draws six Box-Muller pairs (rng.h) giving normals n0..n11 used as
 * accel walk xyz, accel noise xyz, mag walk xyz, mag noise xyz; otherwise
 * nothing is drawn.
 *
 * Memory: no heap, no globals; a few dozen bytes of stack.
 */
#ifndef ECOMPASS_SENSOR_H
#define ECOMPASS_SENSOR_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/rng.h"
#include "ecompass/status.h"
#include "ecompass/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest magnitude accepted for any term (keeps every product finite). */
#define EC_SENSOR_MAX_ABS 1.0e6f

/** One sensor's error model. Copy EC_SENSOR_IDEAL and edit. */
typedef struct {
    ec_vec3 bias;         /**< b, output units per axis */
    ec_vec3 scale_error;  /**< s, fraction per axis, > -1 (gain 1 + s) */
    ec_mat3 misalignment; /**< M, cross-axis coupling, near identity */
    float noise_rms;      /**< sigma_n, output units, >= 0 */
    float bias_walk;      /**< sigma_w per sample step, output units, >= 0 */
    float lsb;            /**< quantisation step, output units; 0 = none */
    float range;          /**< full scale +-range, output units; 0 = none */
} ec_sensor_model;

/** No error at all: b = 0, s = 0, M = I, no noise, walk, quantisation or range. */
extern const ec_sensor_model EC_SENSOR_IDEAL;

/**
 * Seed the sensor stream from the simulation's 64-bit seed: SplitMix64
 * outputs o5, o6 (o1..o4 seed the simulation's two streams).
 * @return EC_OK or EC_ERR_NULL
 */
/* Stack: <= 56 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sensor_seed(ec_rng *rng, uint64_t seed);

/**
 * Check a model: every field finite and within EC_SENSOR_MAX_ABS; s > -1;
 * noise, walk, lsb and range >= 0.
 * @return EC_OK, EC_ERR_NULL, EC_ERR_NOISE (noise or walk) or EC_ERR_CONFIG
 */
/* Stack: <= 48 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sensor_check(const ec_sensor_model *m);

/** 1 if the model is EC_SENSOR_IDEAL in effect (applying it changes nothing). */
/* Stack: <= 16 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
int ec_sensor_is_ideal(const ec_sensor_model *m);

/**
 * Apply both models to n samples in place.
 * @param accel_g, mag_ut  [n][3] readings, overwritten with the sensor outputs
 * @param rng    sensor stream; may be NULL when no sigma is positive
 * @param walk   [6] bias-walk state (accel xyz, mag xyz), caller-owned, start at 0
 * @param clipped [n] set to 1 where any axis hit its range, else left alone
 *        (so it can be the simulation's saturated flags); may be NULL
 * @return EC_OK; on any error nothing is written and @p rng is unchanged
 */
/* Stack: <= 224 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sensor_apply(float *accel_g, float *mag_ut, size_t n,
                          const ec_sensor_model *accel, const ec_sensor_model *mag,
                          ec_rng *rng, float *walk, uint8_t *clipped);

/** Largest counts per unit accepted by ec_sensor_counts (the simulation's bound). */
#define EC_SENSOR_MAX_SCALE 1.0e9f

/**
 * int16 counts of n readings by the simulation's rule (docs/simulation.md,
 * Counts): round(float32(value * counts_per_unit)), to nearest with ties to
 * even, clamped to [-32768, 32767]; the sensor stage's outputs get their
 * counts this way after the error models.
 * @param values  [n][3] readings (g or uT); a NaN reads -32768, flagged
 * @param counts_per_unit  finite, in (0, EC_SENSOR_MAX_SCALE]
 * @param counts  [n][3] out
 * @param saturated [n] set to 1 where any of the row's three counts was
 *        clamped, else left alone (so it ORs into the simulation's flags);
 *        may be NULL
 * @return EC_OK, EC_ERR_NULL or EC_ERR_SCALE (nothing written)
 */
/* Stack: <= 24 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sensor_counts(const float *values, size_t n, float counts_per_unit,
                           int16_t *counts, uint8_t *saturated);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_SENSOR_H */
