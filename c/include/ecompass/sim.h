/**
 * @file sim.h
 * @brief Accelerometer and magnetometer simulation (note sections 2 and 3).
 *
 * For each orientation (roll, pitch, yaw) in the chosen frame:
 *   accel_g = R G_r                      (eq. 10-15, g)
 *   mag_ut  = W R B_r + V                (eq. 16-25, uT)
 * optional white Gaussian noise is added, then both are quantised to int16
 * counts: round to nearest (ties to even), saturated to [-32768, 32767] and
 * flagged, never wrapped.
 *
 * Orientations are either given, or drawn from the orientation stream of an
 * ec_sim_rng (see rng.h), 3 uniforms per sample in the order u_roll, u_pitch,
 * u_yaw:
 * - EC_ORIENT_EULER: each angle uniform over the frame's half-open range
 *   (note section 2.6 and Table 1); angle = lo + span * u, kept below hi.
 * - EC_ORIENT_UNIFORM: Haar-uniform over all rotations. The Haar density in
 *   Tait-Bryan angles is |cos(middle angle)| d(outer) d(middle) d(inner), so
 *   the middle rotation of the frame's sequence is drawn as asin(2u - 1)
 *   (NED pitch, Android roll) and the other two stay uniform. In Windows 8
 *   the middle angle (pitch) spans [-180, 180): v = 4u, k = (v >= 2),
 *   p = asin(v - 2k - 1), pitch = k ? 180 - p : p, wrapped to [-180, 180).
 * Noise uses the separate noise stream: when any sigma > 0, three normal
 * pairs per sample, (n0..n5); accel += sigma_a (n0, n1, n2), mag += sigma_m
 * (n3, n4, n5). Orientations therefore do not depend on the noise settings.
 *
 * Memory: no heap, no globals; the caller owns every array. Stack use is a
 * few hundred bytes. The batch functions work in blocks of EC_SIM_BLOCK
 * samples: pass 1 draws (sequential generator), pass 2 computes the physics
 * in a branch-free loop that compilers vectorise.
 */
#ifndef ECOMPASS_SIM_H
#define ECOMPASS_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/frame.h"
#include "ecompass/rng.h"
#include "ecompass/status.h"
#include "ecompass/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest |angle| the simulation accepts, deg (float32 resolution there ~0.008 deg). */
#define EC_SIM_MAX_ABS_ANGLE_DEG 1.0e5f

/** Orientation sampling modes. */
typedef enum {
    EC_ORIENT_EULER = 0,  /**< uniform in each Euler angle (the note's sampling) */
    EC_ORIENT_UNIFORM = 1 /**< Haar-uniform over SO(3) */
} ec_orient_mode;

/** Simulation parameters. Copy EC_SIM_CONFIG_DEFAULT and edit. */
typedef struct {
    float field_ut;        /**< geomagnetic field strength B, uT, > 0 */
    float inclination_deg; /**< inclination delta, deg in [-90, 90]; < 0 south */
    ec_vec3 hard_iron_ut;  /**< hard iron V, uT, device frame */
    ec_mat3 soft_iron;     /**< soft iron W (invertible), dimensionless */
    float counts_per_g;    /**< accelerometer scale, counts/g, > 0 */
    float counts_per_ut;   /**< magnetometer scale, counts/uT, > 0 */
    float accel_noise_g;   /**< accelerometer noise sigma, g, >= 0 */
    float mag_noise_ut;    /**< magnetometer noise sigma, uT, >= 0 */
} ec_sim_config;

/** B = 50 uT, delta = 50 deg, V = 0, W = I, 4096 counts/g, 10 counts/uT, no noise. */
extern const ec_sim_config EC_SIM_CONFIG_DEFAULT;

/** The two generator streams of the simulation (32 bytes). */
typedef struct {
    ec_rng orient; /**< orientation draws */
    ec_rng noise;  /**< noise draws */
} ec_sim_rng;

/** One simulated sample. */
typedef struct {
    float roll_deg, pitch_deg, yaw_deg; /**< orientation, deg */
    float heading_deg;                  /**< compass heading rho, [0, 360) deg */
    float accel_g[3];                   /**< accelerometer, g, device frame */
    float mag_ut[3];                    /**< magnetometer, uT, device frame */
    int16_t accel_counts[3];            /**< accelerometer counts */
    int16_t mag_counts[3];              /**< magnetometer counts */
    uint8_t saturated;                  /**< 1 if any count was clamped */
} ec_sim_reading;

/** Caller-owned output arrays for n samples; none may be NULL. */
typedef struct {
    float *roll_deg;       /**< [n] deg */
    float *pitch_deg;      /**< [n] deg */
    float *yaw_deg;        /**< [n] deg */
    float *heading_deg;    /**< [n] deg, [0, 360) */
    float *accel_g;        /**< [n][3] g */
    float *mag_ut;         /**< [n][3] uT */
    int16_t *accel_counts; /**< [n][3] */
    int16_t *mag_counts;   /**< [n][3] */
    uint8_t *saturated;    /**< [n] 0 or 1 */
} ec_sim_out;

/**
 * Seed both streams from one 64-bit seed: SplitMix64 started at @p seed gives
 * four outputs; the first two seed the orientation stream, the last two the
 * noise stream. @return EC_OK or EC_ERR_NULL
 */
/* Stack: <= 56 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sim_rng_seed(ec_sim_rng *rng, uint64_t seed);

/**
 * Check a configuration: finite B > 0, delta in [-90, 90], finite V,
 * W finite and not singular (|det W| >= 1e-6 times the product of its row
 * norms), scales finite and > 0, noise finite and >= 0.
 * @return EC_OK or the first failing EC_ERR_*
 */
ec_status ec_sim_check_config(ec_frame frame, const ec_sim_config *config);

/**
 * Simulate n samples at given orientations.
 * @param roll_deg, pitch_deg, yaw_deg  [n] deg, finite, |a| <= EC_SIM_MAX_ABS_ANGLE_DEG;
 *        they may alias out->roll_deg etc.
 * @param rng  used for noise only; may be NULL when both sigmas are 0
 * @return EC_OK; on any error nothing is written
 */
/* Stack: <= 400 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sim_batch_angles(ec_frame frame, const ec_sim_config *config,
                              const float *roll_deg, const float *pitch_deg,
                              const float *yaw_deg, size_t n,
                              ec_sim_rng *rng, const ec_sim_out *out);

/**
 * Simulate n samples at random orientations drawn in @p mode.
 * Drawing n samples in one call or in several consecutive calls with the
 * same @p rng gives identical results.
 * @return EC_OK; on any error nothing is written and @p rng is unchanged
 */
/* Stack: <= 400 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sim_batch_random(ec_frame frame, const ec_sim_config *config,
                              ec_orient_mode mode, size_t n, ec_sim_rng *rng,
                              const ec_sim_out *out);

/** One sample at a given orientation (the batch function with n = 1). */
/* Stack: <= 480 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sim_sample(ec_frame frame, const ec_sim_config *config,
                        float roll_deg, float pitch_deg, float yaw_deg,
                        ec_sim_rng *rng, ec_sim_reading *reading);

/** One sample at a random orientation (the batch function with n = 1). */
/* Stack: <= 464 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_sim_random_sample(ec_frame frame, const ec_sim_config *config,
                               ec_orient_mode mode, ec_sim_rng *rng,
                               ec_sim_reading *reading);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_SIM_H */
