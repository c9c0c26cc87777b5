/* The note's fSixDOFSensorDrivers() on top of the core; see compat.h. */
#include "ecompass/compat.h"

#include <stdlib.h>

#include "ecompass/sim.h"

/* rand() / (RAND_MAX + 1) in float: no int overflow. */
static float rand_unit(void)
{
    return (float)rand() / ((float)RAND_MAX + 1.0f);
}

/* The note's (u - 0.5) * span for span 180 or 360, kept below the open
 * bound span / 2: the largest float32 below 90 is 90 - 2^-17,
 * below 180 it is 180 - 2^-16. */
static float centred(float span)
{
    const float a = (rand_unit() - 0.5f) * span;
    const float below = span > 180.0f ? 180.0f - 0x1p-16f : 90.0f - 0x1p-17f;
    return a > below ? below : a;
}

/* Truncation toward zero as the note's casts, saturated; a NaN
 * (not reachable from a checked configuration) gives 0, not a NaN cast. */
static int16 trunc_sat(float v)
{
    if (v >= 32767.0f) return 32767;
    if (v <= -32768.0f) return -32768;
    if (!(v == v)) return 0;
    return (int16)v;
}

ec_status ec_compat_six_dof_sensor_drivers(int32 iCoordSystem,
                                           struct SimulationModel *sim,
                                           struct AccelSensor *acc,
                                           struct MagSensor *mag)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_reading r;
    ec_status st;
    const ec_frame frame = (ec_frame)iCoordSystem;
    float phi, the, psi, yaw_hi;
    int i, j;
    if (!sim || !acc || !mag) return EC_ERR_NULL;
    if (iCoordSystem < NED || iCoordSystem > WIN8) return EC_ERR_FRAME;
    for (i = 0; i < 3; ++i) {
        if (!sim->fW[i]) return EC_ERR_NULL;
        for (j = 0; j < 3; ++j) cfg.soft_iron.m[i][j] = sim->fW[i][j];
    }
    cfg.hard_iron_ut.x = sim->fVx;
    cfg.hard_iron_ut.y = sim->fVy;
    cfg.hard_iron_ut.z = sim->fVz;
    cfg.field_ut = sim->fB;
    cfg.inclination_deg = sim->fDeltaDeg;
    st = ec_sim_check_config(frame, &cfg);
    if (st != EC_OK) return st;

    /* The note's ranges: NED -180 <= phi < 180, -90 <= theta < 90;
     * Android and Win8 -90 <= phi < 90, -180 <= theta < 180; 0 <= psi < 360. */
    if (iCoordSystem == NED) {
        phi = centred(360.0f);
        the = centred(180.0f);
    } else {
        phi = centred(180.0f);
        the = centred(360.0f);
    }
    psi = rand_unit() * 360.0f;
    yaw_hi = 360.0f - 0x1p-15f;
    if (psi > yaw_hi) psi = yaw_hi;

    st = ec_sim_sample(frame, &cfg, phi, the, psi, NULL, &r);
    if (st != EC_OK) return st;
    sim->fPhiDeg = r.roll_deg;
    sim->fTheDeg = r.pitch_deg;
    sim->fPsiDeg = r.yaw_deg;
    sim->fRhoDeg = r.heading_deg;
    acc->fGpx = r.accel_g[0];
    acc->fGpy = r.accel_g[1];
    acc->fGpz = r.accel_g[2];
    mag->fBpx = r.mag_ut[0];
    mag->fBpy = r.mag_ut[1];
    mag->fBpz = r.mag_ut[2];
    acc->iGpx = trunc_sat(acc->fGpx * FCOUNTSPERG);
    acc->iGpy = trunc_sat(acc->fGpy * FCOUNTSPERG);
    acc->iGpz = trunc_sat(acc->fGpz * FCOUNTSPERG);
    mag->iBpx = trunc_sat(mag->fBpx * FCOUNTSPERUT);
    mag->iBpy = trunc_sat(mag->fBpy * FCOUNTSPERUT);
    mag->iBpz = trunc_sat(mag->fBpz * FCOUNTSPERUT);
    return EC_OK;
}

void fSixDOFSensorDrivers(int32 iCoordSystem, struct SimulationModel *pthisSimulation,
                          struct AccelSensor *pthisAccel, struct MagSensor *pthisMag)
{
    (void)ec_compat_six_dof_sensor_drivers(iCoordSystem, pthisSimulation,
                                           pthisAccel, pthisMag);
}
