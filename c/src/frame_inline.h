/*
 * Per-frame building blocks shared by the simulation and the eCompass.
 * Internal header. The rotation entries are the note's eq. 1-3 written in the
 * sines and cosines of roll (sr, cr), pitch (sp, cp) and yaw (sy, cy).
 */
#ifndef ECOMPASS_FRAME_INLINE_H
#define ECOMPASS_FRAME_INLINE_H

#include "ecompass/frame.h"
#include "mathf_inline.h"

#define EC__MAX_ABS_ANGLE_DEG 1.0e5f

static inline int ec__frame_valid(ec_frame frame)
{
    return frame == EC_FRAME_NED || frame == EC_FRAME_ANDROID ||
           frame == EC_FRAME_WIN8;
}

static inline int ec__angle_valid(float a_deg)
{
    /* Also false for NaN. */
    return a_deg >= -EC__MAX_ABS_ANGLE_DEG && a_deg <= EC__MAX_ABS_ANGLE_DEG;
}

/* R, row-major in r[9], from the sines and cosines of the Euler angles. */
static inline void ec__rotation_sc(ec_frame frame, float sr, float cr,
                                   float sp, float cp, float sy, float cy,
                                   float r[9])
{
    if (frame == EC_FRAME_NED) { /* eq. 1: Rx(phi) Ry(theta) Rz(psi) */
        r[0] = cp * cy;
        r[1] = cp * sy;
        r[2] = -sp;
        r[3] = cy * sp * sr - cr * sy;
        r[4] = cr * cy + sp * sr * sy;
        r[5] = cp * sr;
        r[6] = cr * cy * sp + sr * sy;
        r[7] = cr * sp * sy - cy * sr;
        r[8] = cp * cr;
    } else if (frame == EC_FRAME_ANDROID) { /* eq. 2, anticlockwise */
        r[0] = cr * cy;
        r[1] = -cr * sy;
        r[2] = sr;
        r[3] = cp * sy + cy * sr * sp;
        r[4] = cy * cp - sr * sy * sp;
        r[5] = -cr * sp;
        r[6] = -cy * cp * sr + sy * sp;
        r[7] = cp * sr * sy + cy * sp;
        r[8] = cr * cp;
    } else { /* eq. 3, Windows 8: Ry(phi) Rx(theta) Rz(psi) */
        r[0] = cr * cy - sr * sp * sy;
        r[1] = cr * sy + cy * sr * sp;
        r[2] = -sr * cp;
        r[3] = -cp * sy;
        r[4] = cp * cy;
        r[5] = sp;
        r[6] = cy * sr + cr * sy * sp;
        r[7] = sr * sy - cr * cy * sp;
        r[8] = cr * cp;
    }
}

/* Sign of the z reading when flat (eq. 4, 6, 8): G_r = (0, 0, sign). */
static inline float ec__gravity_sign(ec_frame frame)
{
    return frame == EC_FRAME_WIN8 ? -1.0f : 1.0f;
}

/* Heading rule of Table 1, wrapped into [0, 360). */
static inline float ec__heading_deg(ec_frame frame, float yaw_deg)
{
    return ec__wrap360(frame == EC_FRAME_WIN8 ? 360.0f - yaw_deg : yaw_deg);
}

#endif /* ECOMPASS_FRAME_INLINE_H */
