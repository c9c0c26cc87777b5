/**
 * @file mathf.h
 * @brief The core's float32 elementary functions, in degrees.
 *
 * These are the functions every algorithm of the core uses (no libm call but
 * sqrtf), exposed for testing and for firmware that wants the same numbers.
 * Accuracy (measured against float64 in tests/c): sin/cos within 2e-7 absolute,
 * atan2 and asin within 2e-5 deg.
 */
#ifndef ECOMPASS_MATHF_H
#define ECOMPASS_MATHF_H

#ifdef __cplusplus
extern "C" {
#endif

/** sin and cos of @p x_deg (|x_deg| <= 1e5, else accuracy degrades). */
void ec_sincos_deg(float x_deg, float *sin_out, float *cos_out);

/** atan2(y, x) in degrees, in [-180, 180]; (0, 0) gives 0. */
float ec_atan2_deg(float y, float x);

/** asin(x) in degrees for |x| <= 1. */
float ec_asin_deg(float x);

/** Natural logarithm of a positive, finite, normal float. */
float ec_logf(float x);

/** @p x_deg wrapped into [0, 360), for |x_deg| <= 1e5. */
float ec_wrap360_deg(float x_deg);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_MATHF_H */
