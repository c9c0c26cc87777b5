/**
 * @file accelcal.h
 * @brief Accelerometer calibration: offset, per-axis scale and cross-axis.
 *
 * Model: the calibrated specific force is a = K (r - b), r the raw reading,
 * b the offset, K a symmetric gain (per-axis scale on the diagonal,
 * cross-axis terms off it), so that |a| = 1 g at rest in every orientation.
 * An uncalibrated board reads a few percent off (one read 1.035 g at rest),
 * and that error biases the dip figure and the mounting rotation the aided
 * magnetometer fit absorbs it into (3.7 and 5.5 deg on two logs of one
 * board).
 *
 * Two ways to get it:
 * - ec_accelcal_six_pose(): the six poses of the HAL procedure (hal.h,
 *   each product axis straight down and up). Each pair cancels gravity in
 *   the mean (the offset) and doubles it in the difference (the scale), so
 *   offset and per-axis scale come out exactly; no cross-axis.
 * - ec_accelcal_fit(): an ellipsoid fit of static samples, the
 *   magnetometer's algebraic fit and refinement (magcal.h) with |a| = 1 g:
 *   model 7 gives offset and per-axis scale, 10 adds the cross-axis terms.
 *   A rotation of the sensor axes is not observable this way (as for the
 *   magnetometer): K is the symmetric part.
 *
 * The input may be in g or in counts; the offset is in the input's unit,
 * K maps it to g. Names carry the module prefix ec_accelcal_.
 */
#ifndef ECOMPASS_ACCELCAL_H
#define ECOMPASS_ACCELCAL_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/magcal.h"

#ifdef __cplusplus
extern "C" {
#endif

/** An accelerometer calibration with its figures and verdict. */
typedef struct {
    int32_t model;        /**< 6: six poses; 7: fit, per-axis scale; 10: fit, plus cross-axis */
    ec_vec3 offset;       /**< b, input units */
    ec_mat3 gain;         /**< K, symmetric: g per input unit */
    float fit_error_pct;  /**< RMS of |K (r - b)| - 1 over the samples, % */
    float coverage_pct;   /**< of 100 equal-area regions the measured (uncalibrated) gravity directions reach */
    uint32_t n_samples;   /**< samples (or poses) used */
    uint32_t reasons;     /**< EC_ACCELCAL_* bits; 0 = accepted */
} ec_accelcal_result;

/** Reasons an accelerometer calibration is not accepted (bit flags). */
enum {
    EC_ACCELCAL_TOO_FEW_SAMPLES = 1u << 0,
    EC_ACCELCAL_LOW_COVERAGE = 1u << 1,
    EC_ACCELCAL_SCALE_RANGE = 1u << 2,
    EC_ACCELCAL_FIT_ERROR = 1u << 3,
    EC_ACCELCAL_CROSS_AXIS = 1u << 4,
    EC_ACCELCAL_FIT_FAILED = 1u << 5
};

/** Acceptance bounds; copy EC_ACCELCAL_LIMITS_DEFAULT and edit. */
typedef struct {
    uint32_t min_samples;      /**< static samples for a fit */
    float min_coverage_pct;    /**< of gravity directions, for a fit */
    float max_fit_error_pct;   /**< RMS |a| error */
    float max_scale_ratio;     /**< largest / smallest eigenvalue of K */
    float max_cross_axis;      /**< |off-diagonal| / diagonal of K */
} ec_accelcal_limits;

extern const ec_accelcal_limits EC_ACCELCAL_LIMITS_DEFAULT;

/**
 * Offset and per-axis scale from the mean readings of the six HAL poses,
 * @p poses[3 k + c]: pose k in ec_hal_pose order (x_down, x_up, y_down,
 * y_up, z_down, z_up), channel c. Channel c's offset is its mean over the
 * six poses; its scale the norm of its half-differences over the three
 * pairs (a channel mounted slightly off its axis still sees all of g).
 * Under EC_OK the offset and gain are finite for any finite poses; a fit
 * error the poses overflow is +inf, with EC_ACCELCAL_FIT_ERROR (every bound
 * is written so that a NaN or inf figure fails it).
 * @return EC_OK; EC_ERR_NULL; EC_ERR_NONFINITE; EC_ERR_DEGENERATE when a
 *         channel sees no gravity difference (or its squared changes overflow)
 */
ec_status ec_accelcal_six_pose(const float poses[18], ec_accelcal_result *out);

/**
 * Ellipsoid fit of n static samples (select them with
 * ec_aided_static_adapt()) with the figures and the verdict.
 * @param model EC_MAGCAL_MODEL_7 or EC_MAGCAL_MODEL_10
 * @return EC_OK (reasons says whether accepted; a fit the data do not
 *         determine gives EC_ACCELCAL_FIT_FAILED); EC_ERR_NULL;
 *         EC_ERR_MODEL; EC_ERR_NONFINITE; EC_ERR_TOO_FEW (n < model)
 */
ec_status ec_accelcal_fit(ec_magcal_model model, const float *accel, size_t n,
                          ec_accelcal_result *out);

/** Apply: out = K (r - b) for n samples, g (may alias). A sample that is
 * not finite, or whose K (r - b) overflows float32 (readings near 3e38),
 * gives a non-finite output, which ec_compass_* marks nonfinite. */
ec_status ec_accelcal_apply(const float *accel, size_t n, const ec_accelcal_result *cal,
                            float *out_g);

/** Name of one reason bit ("too_few_samples", ...), or "unknown". */
const char *ec_accelcal_reason_str(uint32_t reason_bit);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_ACCELCAL_H */
