/**
 * @file compass.h
 * @brief Tilt-compensated eCompass for NED, Android and Windows 8.
 *
 * From one accelerometer reading (g) and one calibrated magnetometer reading
 * (uT) recover the orientation in the chosen frame: the rotation matrix R
 * (earth -> device, as in eq. 1-3), its quaternion, roll, pitch, yaw in the
 * frame's ranges, the compass heading, the inclination and the field
 * strength. Only directions matter for the orientation, so any consistent
 * units work; field_ut is in the magnetometer's unit.
 *
 * Method (TRIAD with gravity exact): the accelerometer gives the earth's z
 * axis in device coordinates (z = gsign * a / |a|, eq. 4-15); east is the
 * normalised z x m (the horizontal part of the field, taken by a cross product
 * because m - (m.z) z cancels near gimbal lock) and north completes the
 * right-handed triad. These three unit vectors are
 * the columns of R: (north, east, down) in NED, (east, north, up) in
 * Android and Windows 8. The Euler angles are read from R with the frame's
 * restricted angle (Table 1):
 *   NED:     roll [-180, 180), pitch [-90, 90], yaw [0, 360)
 *   Android: roll [-90, 90], pitch [-180, 180), yaw [0, 360)
 *   Win8:    roll [-90, 90], pitch [-180, 180), yaw [0, 360)
 * The heading is yaw in NED and Android, 360 - yaw in Windows 8 (360 -> 0).
 *
 * Singular sets (R stays exact there; only the angles are ill-defined):
 * - gimbal lock: the x axis vertical (NED pitch +-90, Android roll +-90) or
 *   the y axis vertical (Windows 8 pitch +-90). Roll (NED, Win8) or pitch
 *   (Android) is then reported as 0 and yaw carries the whole rotation.
 * - the Windows 8 branch cut: roll crossing +-90 (device on its edge, z
 *   horizontal). The Euler triple jumps from (phi, theta, psi) to
 *   (phi -+ 180, 180 - theta, psi + 180): the same R, the heading 180 deg off.
 * Upside-down orientations (|roll| > 90 in NED, |pitch| > 90 in Android and
 * Windows 8) are regular: R and the angles are recovered there. In Windows 8
 * the heading rule 360 - psi then follows the device's -y axis, as the note
 * defines it.
 *
 * Quaternion: scalar first, (w, x, y, z), Hamilton convention, the unit
 * quaternion whose rotation matrix is R; w >= 0.
 *
 * Degenerate input gives a per-sample status and NaN outputs, never a silent
 * number: free fall (|a| < EC_COMPASS_MIN_ACCEL_G), no field (|Bc| <
 * EC_COMPASS_MIN_FIELD_UT), field parallel to gravity (horizontal share of
 * the field below EC_COMPASS_MIN_HORIZONTAL), NaN or infinity anywhere, or a
 * norm that overflows float32 (EC_COMPASS_MAX_NORM). So every EC_COMPASS_OK
 * sample has finite outputs.
 */
#ifndef ECOMPASS_COMPASS_H
#define ECOMPASS_COMPASS_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/frame.h"
#include "ecompass/status.h"
#include "ecompass/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Accelerometer magnitude below which the sample is free fall, g. */
#define EC_COMPASS_MIN_ACCEL_G 0.1f
/** Calibrated field magnitude below which there is no field, uT. */
#define EC_COMPASS_MIN_FIELD_UT 0.1f
/** Smallest |m x a| / (|m| |a|): below it the field is parallel to gravity (0.057 deg). */
#define EC_COMPASS_MIN_HORIZONTAL 1.0e-3f
/** |a| and |Bc| must stay below sqrt(FLT_MAX) = 1.8e19 (any unit): their
 * squares overflow float32 beyond, and such a sample is EC_COMPASS_NONFINITE
 * rather than a heading computed from infinities. A W^-1 whose application
 * overflows is caught the same way, per sample. */
#define EC_COMPASS_MAX_NORM 1.8446743e19f

/** Per-sample outcome of the eCompass. */
typedef enum {
    EC_COMPASS_OK = 0,             /**< all outputs valid */
    EC_COMPASS_FREE_FALL = 1,      /**< accelerometer near zero */
    EC_COMPASS_NO_FIELD = 2,       /**< magnetometer (after calibration) near zero */
    EC_COMPASS_FIELD_PARALLEL = 3, /**< field parallel to gravity: no heading */
    EC_COMPASS_NONFINITE = 4       /**< NaN or infinity in an input, or |a| or |Bc| beyond
                                        EC_COMPASS_MAX_NORM (overflow) */
} ec_compass_status;

/** Magnetic calibration applied first: Bc = W^-1 (Bp - V) (eq. 25 inverted). */
typedef struct {
    ec_vec3 hard_iron_ut;  /**< V, uT, device frame */
    ec_mat3 inv_soft_iron; /**< W^-1, dimensionless */
} ec_calibration;

/** One solved orientation. */
typedef struct {
    float roll_deg, pitch_deg, yaw_deg; /**< Euler angles in the frame's ranges */
    float heading_deg;                  /**< compass heading rho, [0, 360) */
    float inclination_deg;              /**< delta, [-90, 90], < 0 south */
    float field_ut;                     /**< |Bc|, in the magnetometer's unit */
    ec_mat3 rotation;                   /**< R, earth -> device */
    float quaternion_wxyz[4];           /**< unit quaternion of R, w >= 0 */
} ec_attitude;

/** Output arrays of the batch solve; rotation and quaternion may be NULL. */
typedef struct {
    float *roll_deg, *pitch_deg, *yaw_deg, *heading_deg; /**< [n] */
    float *inclination_deg, *field_ut;                   /**< [n] */
    float *rotation;        /**< [n][3][3] row-major, or NULL */
    float *quaternion_wxyz; /**< [n][4], or NULL */
    uint8_t *status;        /**< [n] ec_compass_status */
} ec_compass_out;

/**
 * Solve one sample.
 * @param accel_g  accelerometer in the frame's convention (any unit, only the direction is used)
 * @param mag_ut   raw magnetometer, uT (or any unit consistent with @p cal)
 * @param cal      calibration applied first, or NULL for none
 * @param out      receives the attitude; all NaN unless EC_COMPASS_OK
 * @return the sample's ec_compass_status (EC_COMPASS_NONFINITE also for a
 *         NULL @p out or an unknown frame, with nothing written)
 */
/* Stack: <= 256 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_compass_status ec_compass_solve(ec_frame frame, ec_vec3 accel_g, ec_vec3 mag_ut,
                                   const ec_calibration *cal, ec_attitude *out);

/**
 * The compass heading alone: the full solve's heading (the same TRIAD east
 * and north, the same yaw and heading rules, Windows 8's 360 - yaw), without
 * R, the quaternion, roll, pitch, the inclination or the field strength.
 * Equal to ec_compass_solve's heading within float32 rounding (1e-4 deg).
 * @param accel_g      accelerometer in the frame's convention (only the direction is used)
 * @param mag_ut       raw magnetometer, uT (or any unit consistent with @p cal)
 * @param cal          calibration applied first, or NULL for none
 * @param heading_deg  receives the heading rho in [0, 360), NaN unless
 *                     EC_COMPASS_OK; may be NULL (status only)
 * @return the sample's ec_compass_status, by the same rules as
 *         ec_compass_solve (free fall, no field, field parallel to gravity,
 *         NaN, infinity or overflow); EC_COMPASS_NONFINITE also for an
 *         unknown frame or a calibration with NaN or infinity
 */
/* Stack: <= 120 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_compass_status ec_compass_heading(ec_frame frame, ec_vec3 accel_g, ec_vec3 mag_ut,
                                     const ec_calibration *cal, float *heading_deg);

/**
 * Solve n samples: accel and mag are [n][3]. Invalid samples get their
 * status and NaN outputs; the others are unaffected.
 * @param n_ok  receives the number of EC_COMPASS_OK samples (may be NULL)
 * @return EC_OK, EC_ERR_NULL, EC_ERR_FRAME, or EC_ERR_NONFINITE for a
 *         calibration with NaN or infinity (then nothing is written)
 */
/* Stack: <= 336 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_compass_batch(ec_frame frame, const float *accel_g, const float *mag_ut,
                           size_t n, const ec_calibration *cal,
                           const ec_compass_out *out, size_t *n_ok);

/**
 * Accelerometer-only tilt: roll and pitch in the frame's ranges (heading
 * unknown). NaN and EC_COMPASS_FREE_FALL or EC_COMPASS_NONFINITE for bad input
 * (NaN, infinity, |a| beyond EC_COMPASS_MAX_NORM, an unknown frame).
 */
/* Stack: <= 72 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_compass_status ec_compass_tilt(ec_frame frame, ec_vec3 accel_g,
                                  float *roll_deg, float *pitch_deg);

/**
 * ec_compass_tilt over n samples: accel is [n][3], roll, pitch, status [n].
 * @return EC_OK, EC_ERR_NULL or EC_ERR_FRAME
 */
/* Stack: <= 128 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_compass_tilt_batch(ec_frame frame, const float *accel_g, size_t n,
                                float *roll_deg, float *pitch_deg, uint8_t *status);

/** Short name of a per-sample status ("ok", "free_fall", ...), never NULL. */
const char *ec_compass_status_str(ec_compass_status status);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_COMPASS_H */
