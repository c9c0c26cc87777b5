/**
 * @file compat.h
 * @brief Source compatibility with the application note's listing (section 3).
 *
 * Code written against the note's fSixDOFSensorDrivers() links unchanged.
 * It behaves as the note's function does: random Euler angles from rand() in
 * the frame's ranges, the readings of eq. 10-25, counts by truncation toward
 * zero with FCOUNTSPERG and FCOUNTSPERUT. Three defects of the listing are
 * fixed:
 *  1. (RAND_MAX + 1) overflows int where RAND_MAX == INT_MAX (glibc, newlib):
 *     the divisor is computed in float.
 *  2. float rounding could give psi == 360 or an angle at its open bound:
 *     every angle is kept inside its half-open range.
 *  3. the (int16) casts were undefined out of range: they saturate.
 * The physics is the core's (ec_sim_sample), so the floats equal the modern
 * API's on the same angles bit for bit. Modern counts round to nearest; these
 * truncate, as the note's casts do.
 */
#ifndef ECOMPASS_COMPAT_H
#define ECOMPASS_COMPAT_H

#include <stdint.h>

#include "ecompass/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef int16_t int16;
typedef int32_t int32;

#define NED 0
#define ANDROID 1
#define WIN8 2

/* sensor specific: MAG3110 and FXOS8700 provide 10 counts / uT */
#define FCOUNTSPERUT 10.0F
/* sensor specific: MMA8451 and FXOS8700 provide 4096 counts / g in 2g mode */
#define FCOUNTSPERG 4096.0F

/** The note's simulation model (section 3.2). */
struct SimulationModel {
    float fVx;       /**< hard iron x, uT */
    float fVy;       /**< hard iron y, uT */
    float fVz;       /**< hard iron z, uT */
    float *fW[3];    /**< soft iron matrix rows */
    float fB;        /**< geomagnetic field strength, uT */
    float fDeltaDeg; /**< inclination, deg */
    float fPhiDeg;   /**< roll, deg (output) */
    float fTheDeg;   /**< pitch, deg (output) */
    float fPsiDeg;   /**< yaw, deg (output) */
    float fRhoDeg;   /**< compass heading, deg (output) */
};

/** The note's accelerometer reading. */
struct AccelSensor {
    int16 iGpx, iGpy, iGpz; /**< counts */
    float fGpx, fGpy, fGpz; /**< g */
};

/** The note's magnetometer reading. */
struct MagSensor {
    int16 iBpx, iBpy, iBpz; /**< counts */
    float fBpx, fBpy, fBpz; /**< uT */
};

/**
 * The note's function. Draws three rand() values (roll, pitch, yaw, in that
 * order). With an invalid model (NULL pointer, unknown frame, non-finite or
 * out-of-range value, singular W) it writes nothing; use the checked form to
 * learn why.
 */
void fSixDOFSensorDrivers(int32 iCoordSystem, struct SimulationModel *pthisSimulation,
                          struct AccelSensor *pthisAccel, struct MagSensor *pthisMag);

/** fSixDOFSensorDrivers() with its status returned; nothing is drawn or written on error. */
ec_status ec_compat_six_dof_sensor_drivers(int32 iCoordSystem,
                                           struct SimulationModel *pthisSimulation,
                                           struct AccelSensor *pthisAccel,
                                           struct MagSensor *pthisMag);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_COMPAT_H */
