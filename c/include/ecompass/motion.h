/**
 * @file motion.h
 * @brief Motion as time series: seeded trajectories at an output data rate,
 * with the body angular rate.
 *
 * Sample k is at t_k = k / odr_hz (float32). Each trajectory is a sequence
 * of rotations R_k (reference -> body, the simulation's G_p = R G_r) built
 * from the passive elementary rotations Rx, Ry, Rz of sim.h composed as
 * E(r, p, y) = Rx(r) Ry(p) Rz(y) (degrees). Draws come from a motion stream
 * of the seed: xoshiro128+ seeded from SplitMix64 outputs o7, o8 (o1..o4 are
 * the simulation's, o5, o6 the sensor stream's), uniforms u as rng.h says.
 *
 * A wave W(a; lo, hi) is (a / 3) sum_{j=1..3} sin(phi_j(k)): each of its
 * three components draws f = lo + (hi - lo) u (Hz, float32) then a raw
 * 32-bit word w; its phase in 2^-32 cycles is exact integer arithmetic,
 * phi_q(k) = (w & 0xFFFFFF00) + k * s (mod 2^32) with s = (uint32)(x 2^32),
 * x = f / odr_hz - floor(f / odr_hz), and phi = 360 * (phi_q >> 8) 2^-24 deg
 * (so long runs lose no phase and random access costs nothing).
 *
 * - STATIC: roll0 = -180 + 360 u, pitch0 = -90 + 180 u, yaw0 = -180 + 360 u;
 *   R_k = E(roll0, pitch0, yaw0).
 * - HANDHELD: roll = W(58; 0.02, 0.15) + W(0.2; 8, 12), pitch the same,
 *   yaw = yaw0 + W(170; 0.005, 0.03) + W(0.2; 8, 12), drawn in that order
 *   with yaw0 = -180 + 360 u before the yaw waves; R = E(roll, pitch, yaw).
 *   |roll|, |pitch| <= 58.2 deg, so the tilt stays below 74 deg.
 * - VEHICLE: yaw0 = -180 + 360 u, roll = W(4; 0.05, 0.3), pitch the same;
 *   10 s segments, odd ones turning by 90 deg: yaw = yaw0 + 90 (q + c f),
 *   q the signed quarter turns completed (mod 4), f = (t - 10 s) / 10 in the
 *   turning segment s, its sign c = -1 if u < 0.5 else +1, drawn when the
 *   segment starts.
 * - DANCE (calibration dance): az, a wave component with lo = hi =
 *   8 / (n - 1) cycles per sample in place of f / odr_hz and its phase word
 *   the first draw (so az = az0 + 2880 v, az0 = 360 u, with exact phase),
 *   then a spin wave component, lo = hi = 0.1 Hz (its uniform drawn and
 *   unused); with v = k / (n - 1) (float32):
 *   z = 0.99 - 1.98 v, s = sqrt(1 - z^2), the reference
 *   vertical's body direction d = (s cos az, s sin az, z) (an equal-area
 *   spiral of 8 loops pole to pole); R = T Rz(spin) with T the smallest
 *   rotation taking e_z to d (axis (-sin az, cos az, 0), cos = z, sin = s).
 * - SIX_POSE: the note's HAL procedure (4.2-4.3): x down, x up, y down,
 *   y up, z down, z up, y north in the x poses and x north in the others,
 *   so that a pose and its opposite differ by a 180 deg turn about north:
 *   in NED P_j = E(-90, -90, 0), E(90, 90, 0), E(90, 0, 0), E(-90, 0, 0),
 *   E(0, 0, 0), E(180, 0, 0); in Android and Windows 8 (east, north, up)
 *   P_j C, C = [[0, 1, 0], [1, 0, 0], [0, 0, -1]] (N = y, E = x, D = -z).
 *   Each held hold_s, joined by 1 s turns at a constant rate about the axis
 *   of P_{j+1} P_j^T (a 180 deg turn about the axis whose largest component
 *   is positive); no draws; pose j = (int)(t / (hold_s + 1)) in float32.
 *
 * The body rate of step k is the constant rate turning R_k into R_{k+1}:
 * R_{k+1} R_k^T = exp(-[w_k dt]x), w_k in deg/s; the last sample repeats the
 * one before. The frame's roll, pitch and yaw are the eCompass solve of the
 * exact readings R_k G_r and R_k B_r (B = 1, delta = 50 deg), so that the
 * simulation at those angles reproduces R_k.
 *
 * Memory: no heap, no globals; the caller owns nothing but the outputs.
 */
#ifndef ECOMPASS_MOTION_H
#define ECOMPASS_MOTION_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/frame.h"
#include "ecompass/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The trajectory kinds. */
typedef enum {
    EC_MOTION_STATIC = 0,
    EC_MOTION_SIX_POSE = 1,
    EC_MOTION_DANCE = 2,
    EC_MOTION_HANDHELD = 3,
    EC_MOTION_VEHICLE = 4
} ec_motion_kind;

/** One past the largest ec_motion_kind. */
#define EC_MOTION_KIND_COUNT 5

/** The kind's name ("static", "six-pose", "calibration-dance", "handheld",
 * "vehicle"), "unknown" for any other value: the names the Python layer and
 * the CLI use. */
const char *ec_motion_kind_str(ec_motion_kind kind);

/** Largest odr_hz and hold_s accepted. */
#define EC_MOTION_MAX_RATE_HZ 1.0e6f
#define EC_MOTION_MAX_HOLD_S 1.0e5f

/** Output arrays of n samples; rotation may be NULL. */
typedef struct {
    float *roll_deg, *pitch_deg, *yaw_deg; /**< [n] the frame's angles */
    float *rate_dps;                       /**< [n][3] body angular rate, deg/s */
    float *rotation;                       /**< [n][3][3] R_k row-major, or NULL */
} ec_motion_out;

/**
 * Generate a whole trajectory.
 * @param kind    an ec_motion_kind
 * @param frame   the frame of the output angles
 * @param n       samples, >= 2 (SIX_POSE needs 6 (hold_s + 1) odr_hz of them
 *                to show every pose; the caller checks)
 * @param odr_hz  output data rate, finite, in (0, EC_MOTION_MAX_RATE_HZ]
 * @param hold_s  SIX_POSE: seconds per pose, finite, in (0, EC_MOTION_MAX_HOLD_S]
 *                (checked for every kind)
 * @param seed    the simulation's 64-bit seed
 * @param out     the outputs
 * @return EC_OK, EC_ERR_NULL, EC_ERR_FRAME, EC_ERR_MOTION_KIND,
 *         EC_ERR_CONFIG (n, odr_hz or hold_s), with nothing written; or
 *         EC_ERR_NUMERIC if an eCompass solve of an exact reading failed
 *         (not reachable: gravity and the 50 deg field are never parallel)
 */
/* Stack: <= 768 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_motion_trajectory(ec_motion_kind kind, ec_frame frame, uint32_t n, float odr_hz,
                               float hold_s, uint64_t seed, const ec_motion_out *out);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_MOTION_H */
