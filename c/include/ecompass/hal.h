/**
 * @file hal.h
 * @brief HAL axis mapping (note section 4): signed permutations from sensor
 * channels to product axes, solving them from the note's six-pose
 * procedure, and detecting the magnetometer's mapping relative to the
 * accelerometer from a free-motion log.
 *
 * A mapping says, for each product axis i, which sensor channel feeds it and
 * with which sign: product[i] = sign[i] * sensor[channel[i]]. Written as a
 * triple such as {"+y", "-x", "+z"}. 24 of the 48 signed permutations are
 * proper (det +1); the other 24 mirror the board (a left-handed result),
 * which is almost always an error and is flagged.
 */
#ifndef ECOMPASS_HAL_H
#define ECOMPASS_HAL_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/frame.h"
#include "ecompass/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** product[i] = sign[i] * sensor[channel[i]]; channel 0..2 (x, y, z), sign +-1. */
typedef struct {
    uint8_t channel[3];
    int8_t sign[3];
} ec_hal_map;

/**
 * Check a mapping: each channel used once, signs +-1.
 * @param proper  receives 1 for det +1, 0 for a mirror (may be NULL)
 * @return EC_OK or EC_ERR_HAL_MAP
 */
/* Stack: <= 36 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_hal_check(const ec_hal_map *map, int *proper);

/** The inverse mapping: sensor[j] from product axes. */
/* Stack: <= 52 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_hal_invert(const ec_hal_map *map, ec_hal_map *inverse);

/** Apply to n int16 triples (counts); negating -32768 saturates to 32767. */
/* Stack: <= 84 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_hal_apply_i16(const int16_t *in, size_t n, const ec_hal_map *map, int16_t *out);

/** Apply to n float triples (in and out must not overlap). */
/* Stack: <= 68 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_hal_apply_f(const float *in, size_t n, const ec_hal_map *map, float *out);

/** The i-th of the 24 proper mappings (i in 0..23), in a fixed order. */
ec_status ec_hal_proper(int i, ec_hal_map *map);

/** Poses of the six-pose procedure, in this order in ec_hal_solve's input. */
typedef enum {
    EC_HAL_POSE_NONE = -1, /**< no single pose to blame */
    EC_HAL_X_DOWN = 0,
    EC_HAL_X_UP = 1,
    EC_HAL_Y_DOWN = 2,
    EC_HAL_Y_UP = 3,
    EC_HAL_Z_DOWN = 4,
    EC_HAL_Z_UP = 5
} ec_hal_pose;

/** The number of poses (EC_HAL_X_DOWN .. EC_HAL_Z_UP). */
#define EC_HAL_POSE_COUNT 6

/** The pose's name ("x_down", "x_up", "y_down", "y_up", "z_down", "z_up"),
 * "none" for EC_HAL_POSE_NONE, "unknown" for any other value. */
const char *ec_hal_pose_str(ec_hal_pose pose);

/** Why a six-pose solve is not ok (ec_hal_solution.problem). */
typedef enum {
    EC_HAL_PROBLEM_NONE = 0,          /**< every check passed */
    EC_HAL_PROBLEM_POSE_PAIR = 1,     /**< the two poses of an axis read different channels */
    EC_HAL_PROBLEM_CHANNEL_TWICE = 2, /**< two axes map to one sensor channel */
    EC_HAL_PROBLEM_CHANGE_SIZE = 3,   /**< an axis's change is off the median by > 30 % */
    EC_HAL_PROBLEM_CROSS_TALK = 4     /**< another channel changes by > 30 % of the winner */
} ec_hal_problem;

/** Outcome of the six-pose solve for one sensor. */
typedef struct {
    ec_hal_map map;
    int32_t proper;          /**< 1 if det +1 */
    int32_t ok;              /**< 1 if every check passed */
    int32_t bad_pose;        /**< an ec_hal_pose: the pose that looks wrong, or EC_HAL_POSE_NONE */
    int32_t problem;         /**< an ec_hal_problem (int32_t keeps the layout fixed) */
    float change[3];         /**< down - up on the winning channel, per product axis */
    float worst_cross_ratio; /**< largest change on a non-winning channel / winner */
} ec_hal_solution;

/**
 * Solve a sensor's mapping from its readings in the six poses
 * (readings[pose][channel], any consistent unit; poses in EC_HAL_* order).
 * For product axis a the channel with the largest |down - up| is the axis,
 * the sign of the change the sign. The expected sign of down - up is
 * @p expected_sign: +1 for a gravity-positive accelerometer (NED, Windows 8:
 * +1 g on an axis pointing down), -1 for Android's acceleration-positive
 * one, +1 for a magnetometer in the northern hemisphere (its vertical
 * component points down), -1 in the southern.
 * Checks: without an offset (@p has_offset 0: an accelerometer), the two
 * poses of an axis read it on the same, dominant channel; each channel is
 * used once; the three changes agree within 30 % of their median; no other
 * channel changes by more than 30 % of the winner; the result is proper.
 * A magnetometer (has_offset 1) skips the first check: its hard iron, which
 * cancels only in the differences, may dominate every single reading.
 * @return EC_OK (then see out->ok and out->problem); EC_ERR_NULL;
 *         EC_ERR_ARGUMENT for an expected_sign other than +-1; EC_ERR_NONFINITE
 *         for NaN or infinity in a reading, or a difference down - up that
 *         overflows float32. @p out (when not NULL) is written on every
 *         return: on an error it is the identity map with ok 0 and NaN changes.
 */
/* Stack: <= 160 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_hal_solve(const float readings[6][3], float expected_sign, int has_offset,
                       ec_hal_solution *out);

/** ec_hal_detect needs the device to turn: the accelerometer or the field
 * direction must vary by at least this angle (1 - |mean unit vector| >=
 * 1 - cos of it), else every mapping gives a near-constant angle. deg. */
#define EC_HAL_DETECT_MIN_TURN_DEG 5.0f

/**
 * Relative mapping of the magnetometer to the accelerometer from a
 * free-motion log: for each of the 24 proper mappings M, the spread (std,
 * deg) of the angle between gravity (accel) and M applied to the calibrated
 * field; the angle is the constant dip when they agree. Each vector is
 * scaled by its largest component first, so any finite magnitude works.
 * @param accel   [n][3], any unit, finite; a row with a zero vector here or
 *                in @p mag is skipped (it has no direction)
 * @param mag     [n][3] calibrated field (hard/soft iron removed), finite
 * @param best    receives the mapping with the smallest spread
 * @param spread_deg  receives [24] spreads, or NULL; best_deg / second_deg the two smallest
 * @return EC_OK; EC_ERR_NULL; EC_ERR_TOO_FEW for fewer than 3 rows (after
 *         skipping); EC_ERR_NONFINITE for NaN or infinity in the input;
 *         EC_ERR_UNDETERMINED for a device that turned less than
 *         EC_HAL_DETECT_MIN_TURN_DEG (or no finite spread, which the scaling
 *         rules out). On every return but a NULL @p best, @p best_deg or
 *         @p second_deg, all outputs are written: on an error @p best is the
 *         identity and the spreads are NaN.
 */
/* Stack: <= 224 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_hal_detect(const float *accel, const float *mag, size_t n, ec_hal_map *best,
                        float *best_deg, float *second_deg, float *spread_deg);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_HAL_H */
