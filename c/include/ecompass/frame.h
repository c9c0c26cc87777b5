/**
 * @file frame.h
 * @brief The note's three coordinate frames: rotation matrices (eq. 1-3),
 * reference vectors (eq. 4-9) and the compass heading rule (Table 1).
 *
 * R maps a vector given in the earth frame into the device frame.
 * Angles are in degrees: roll phi, pitch theta, yaw psi.
 *
 * | frame   | axes | flat reads | R                          | restricted angle |
 * |---------|------|------------|----------------------------|------------------|
 * | NED     | NED  | +1 g on z  | Rx(phi) Ry(theta) Rz(psi)  | pitch [-90, 90)  |
 * | Android | ENU  | +1 g on z  | Rx(theta) Ry(phi) Rz(psi), anticlockwise | roll [-90, 90) |
 * | Win8    | ENU  | -1 g on z  | Ry(phi) Rx(theta) Rz(psi)  | roll [-90, 90)   |
 */
#ifndef ECOMPASS_FRAME_H
#define ECOMPASS_FRAME_H

#include "ecompass/status.h"
#include "ecompass/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Coordinate frame. The values match the note's NED/ANDROID/WIN8 = 0/1/2. */
typedef enum {
    EC_FRAME_NED = 0,     /**< Aerospace/NED, gravity-positive */
    EC_FRAME_ANDROID = 1, /**< Android ENU, acceleration-positive */
    EC_FRAME_WIN8 = 2     /**< Windows 8 ENU, gravity-positive */
} ec_frame;

/**
 * Rotation matrix of eq. 1 (NED), 2 (Android) or 3 (Windows 8).
 * @param frame      coordinate frame
 * @param roll_deg   phi, degrees, finite
 * @param pitch_deg  theta, degrees, finite
 * @param yaw_deg    psi, degrees, finite
 * @param r_out      receives R (earth frame -> device frame)
 * @return EC_OK, EC_ERR_NULL, EC_ERR_FRAME or EC_ERR_ANGLE
 */
ec_status ec_frame_rotation(ec_frame frame, float roll_deg, float pitch_deg,
                            float yaw_deg, ec_mat3 *r_out);

/**
 * Accelerometer reading at rest with no rotation, in g (eq. 4, 6, 8).
 * @return EC_OK, EC_ERR_NULL or EC_ERR_FRAME
 */
ec_status ec_frame_gravity_ref(ec_frame frame, ec_vec3 *g_out);

/**
 * Geomagnetic vector with no rotation, in uT (eq. 5, 7, 9).
 * @param field_ut         B, uT, finite and > 0
 * @param inclination_deg  delta, degrees in [-90, 90]; negative = south
 * @return EC_OK, EC_ERR_NULL, EC_ERR_FRAME, EC_ERR_FIELD or EC_ERR_INCLINATION
 */
ec_status ec_frame_field_ref(ec_frame frame, float field_ut,
                             float inclination_deg, ec_vec3 *b_out);

/**
 * Compass heading rho from yaw psi (Table 1): psi in NED and Android,
 * 360 - psi in Windows 8; always wrapped into [0, 360), so 360 is reported 0.
 * @param yaw_deg      psi, degrees, finite, |psi| <= 1e5
 * @param heading_out  receives rho in [0, 360) deg
 * @return EC_OK, EC_ERR_NULL, EC_ERR_FRAME or EC_ERR_ANGLE
 */
ec_status ec_frame_heading(ec_frame frame, float yaw_deg, float *heading_out);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_FRAME_H */
