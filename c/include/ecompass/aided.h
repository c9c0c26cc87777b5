/**
 * @file aided.h
 * @brief Accelerometer-aided magnetic calibration: the dip-angle invariant.
 *
 * At rest the angle between gravity and the true field is the same in every
 * orientation (its complement is the inclination). A correct calibration
 * makes a.Bc / (|a| |Bc|) constant; hard- and soft-iron errors make it vary
 * with orientation. So the accelerometer samples recorded with the
 * magnetometer constrain the calibration exactly where partial coverage
 * leaves the magnetometer-only fits free.
 *
 * dip_deg = asin(a.Bc / (|a| |Bc|)): the inclination for a gravity-positive
 * accelerometer (NED, Windows 8), its negative for Android's.
 *
 * The aided fit minimises, over the static samples, the field-magnitude
 * residual |L (b - V)| / B - 1 (all samples) and the dip residual
 * a^.(Q Bc^) - sin(dip), each weighted by its own RMS (so the weights follow
 * the two noise levels), with Levenberg-Marquardt from the magnetometer-only
 * algebraic fit. With fit_rotation it also fits a small rotation Q between
 * the accelerometer and magnetometer frames (the mounting misalignment):
 * the calibrated field in accelerometer axes is Q W^-1 (Bp - V).
 *
 * Names carry the module prefix ec_aided_; arguments come as in magcal.h:
 * inputs, then n, then configuration, then outputs.
 */
#ifndef ECOMPASS_AIDED_H
#define ECOMPASS_AIDED_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/magcal.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Dip figures of a data set. */
typedef struct {
    float dip_deg;      /**< mean dip over the static samples */
    float dip_std_deg;  /**< its spread (std) */
    uint32_t n_static;  /**< static samples used */
} ec_aided_dip;

/** Default static test: |a| within this of 1 g, g. */
#define EC_AIDED_STATIC_TOL_G 0.05f
/** Default static test: accelerometer std over the window below this, g. */
#define EC_AIDED_STATIC_MAX_STD_G 0.01f

/**
 * Mark static samples: |a| within tol_g of 1 g for every sample of a
 * centred window of 2 half_window + 1, and the accelerometer's std over the
 * window below max_std_g (defaults: EC_AIDED_STATIC_TOL_G, 3 for a
 * time-ordered log, EC_AIDED_STATIC_MAX_STD_G). A window holding a NaN, infinite or
 * overflowing (|a|^2 beyond float32) sample is never static, whatever the
 * tolerances.
 * @return EC_OK or EC_ERR_NULL
 */
ec_status ec_aided_static_detect(const float *accel_g, size_t n, float tol_g,
                                 uint32_t half_window, float max_std_g, uint8_t *is_static);

/** Half-window of the adaptive test for a time-ordered log: 7 samples. */
#define EC_AIDED_STATIC_HALF_WINDOW 3u
/** ec_aided_static_adapt: decide from the data whether the rows are ordered. */
#define EC_AIDED_STATIC_WINDOW_AUTO 0xFFFFFFFFu
/** Steadiness bound, in multiples of the window std that noise alone gives. */
#define EC_AIDED_STATIC_NOISE_FACTOR 1.5f

/** What ec_aided_static_adapt measured and used (units of the input). */
typedef struct {
    float gravity;        /**< the log's 1 g level: median |a| */
    float noise;          /**< accelerometer noise per axis (ordered logs; else 0) */
    float magnitude_tol;  /**< |a| within this of gravity: EC_AIDED_STATIC_TOL_G x gravity, or 3 noise */
    float max_std;        /**< steadiness bound on the window std (ordered logs; else 0) */
    float order_ratio;    /**< median step between rows / median distance of rows n/2 apart */
    uint32_t half_window; /**< the window used: 0 = the magnitude test alone */
    uint32_t n_static;    /**< samples marked static */
} ec_aided_static_info;

/**
 * Static samples by a test adapted to the log. The 1 g level is the median
 * |a| (an uncalibrated board reads 1.035 g; any unit works). A time-ordered
 * log (half_window > 0, or EC_AIDED_STATIC_WINDOW_AUTO and consecutive rows
 * much closer than distant ones: order_ratio < 0.3) also needs the
 * accelerometer steady over 2 half_window + 1 samples: window std within
 * EC_AIDED_STATIC_NOISE_FACTOR of what its own noise floor gives (the
 * noise from second differences, robust to slow motion), at most the
 * magnitude tolerance (which widens to 3 noise). Unordered pose sets get the magnitude
 * test alone. Non-finite rows are never static.
 * @param info optional (NULL): the figures measured
 * @return EC_OK; EC_ERR_NULL
 */
ec_status ec_aided_static_adapt(const float *accel, size_t n, uint32_t half_window,
                                uint8_t *is_static, ec_aided_static_info *info);

/**
 * Dip figures over the static samples (is_static NULL: all) of the field
 * calibrated by @p cal (NULL: the raw field), rotated by @p q (row-major
 * 3x3, NULL: identity). A sample whose accelerometer or calibrated field is
 * zero, NaN, infinite or overflows when squared is skipped (not counted).
 * @return EC_OK; EC_ERR_NULL; EC_ERR_TOO_FEW when no sample is left (then
 *         n_static is 0 and the figures NaN). @p out is written on both.
 */
ec_status ec_aided_dip_figures(const float *accel_g, const float *mag_ut,
                               const uint8_t *is_static, size_t n, const ec_magcal_result *cal,
                               const float q[9], ec_aided_dip *out);

/** The aided fit's result. */
typedef struct {
    ec_magcal_result fit;      /**< V, W^-1, B, fit error; refined = 1 when the aided fit was kept */
    float accel_to_mag_rotation[9]; /**< Q, row-major (identity unless fitted) */
    float rotation_deg;        /**< angle of Q */
    ec_aided_dip dip;          /**< with this calibration (and Q) */
    float heading_sigma_deg;   /**< predicted from the aided fit's covariance */
    int32_t aided;             /**< 1 if the aided solution was kept, 0 if it fell back */
    ec_aided_dip raw_dip;      /**< of the raw field (no calibration) over the same samples */
} ec_aided_result;

/**
 * Bounds of the aided acceptance (ec_aided_reasons); copy
 * EC_AIDED_BOUNDS_DEFAULT and edit. Both the offline calibration and the
 * online engine judge an aided fit by these.
 */
typedef struct {
    /** Static dip spread a correct calibration stays within, deg (2): noise
     *  of 0.005 g and 0.5 uT gives ~0.5 deg; several degrees mean a wrong
     *  calibration, a misaligned accelerometer or samples that are not static. */
    float max_dip_std_deg;
    /** The spread bound is at least this many times the dip noise of the
     *  data (the accelerometer's noise per axis over its 1 g level, in
     *  deg): a noisy accelerometer cannot show 2 deg (3). */
    float dip_noise_factor;
    /** Calibrated dip spread above the raw one by more than this, deg
     *  (0.01): the calibration makes the dip vary more than no calibration,
     *  which a correct one never does. */
    float max_dip_increase_deg;
    /** Under this coverage (% of the 100 regions) the predicted heading
     *  sigma must also be at most low_coverage_sigma_deg (40 %) ... */
    float low_coverage_pct;
    /** ... (0.65 deg): there the linearised sigma underestimated the error
     *  about 3x on the calibration benchmark's grid (60 deg caps at 1 uT and
     *  vehicle tilts: sigma 0.70-0.98 deg with 2.2-3.6 deg of heading
     *  error); with 0.65 none of its 558 accepts was false. */
    float low_coverage_sigma_deg;
} ec_aided_bounds;

/** The default bounds as an initialiser (for a struct that holds an
 * ec_aided_bounds, as ec_online_config does); EC_AIDED_BOUNDS_DEFAULT is it. */
#define EC_AIDED_BOUNDS_INIT {2.0f, 3.0f, 0.01f, 40.0f, 0.65f}
extern const ec_aided_bounds EC_AIDED_BOUNDS_DEFAULT;

/** Reason bit (beside the EC_MAGCAL_* ones, bits 0-7) of an aided fit whose
 * static dip spread exceeds ec_aided_dip_bound_deg. */
#define EC_AIDED_DIP_SPREAD_TOO_HIGH (1u << 9)
/** Reason bit of an aided fit whose calibration makes the static dip
 * spread exceed the raw field's by more than max_dip_increase_deg. */
#define EC_AIDED_DIP_SPREAD_INCREASED (1u << 10)

/**
 * The dip spread bound, deg: max(max_dip_std_deg, dip_noise_factor x the
 * dip noise), the dip noise being the angle accel_noise / gravity (rad,
 * small) in deg; both in the accelerometer's unit (ec_aided_static_info's
 * noise and gravity). A noise that is not finite and >= 0, or a gravity that is not
 * finite and > 0, contributes nothing (pose sets measure no noise: 0).
 * @p bounds NULL: EC_AIDED_BOUNDS_DEFAULT.
 */
float ec_aided_dip_bound_deg(float accel_noise, float gravity, const ec_aided_bounds *bounds);

/**
 * The aided acceptance: reasons (EC_MAGCAL_* and EC_AIDED_* bits) why the
 * aided fit @p a of @p model on n samples fails; 0 means accepted.
 *  - ec_magcal_reasons(a->fit, q, n, limits), but for its heading-sigma
 *    test and, when a->fit.model is 10, its coverage bound: the dip
 *    constraint stands in for the coverage a 10-element fit needs, while a
 *    4- or 7-element fit keeps it (the dip cannot show a model error: a
 *    sphere fits a patch of a tilted ellipsoid);
 *  - EC_MAGCAL_UNCERTAIN unless a->heading_sigma_deg (the aided sigma, +inf
 *    for a fit that fell back) is at most limits->max_heading_sigma_deg and,
 *    under low_coverage_pct of q->coverage_pct, at most low_coverage_sigma_deg;
 *  - EC_AIDED_DIP_SPREAD_INCREASED unless a->dip.dip_std_deg is at most
 *    a->raw_dip.dip_std_deg + max_dip_increase_deg;
 *  - EC_AIDED_DIP_SPREAD_TOO_HIGH unless a->dip.dip_std_deg is at most
 *    ec_aided_dip_bound_deg(accel_noise, gravity, bounds);
 *  - EC_MAGCAL_FIT_FAILED when a->fit.model is not @p model (no
 *    model-element ellipsoid fitted: the sphere it fell back to).
 * A NaN figure fails its test. @p q: the quality figures of a->fit on the
 * samples (its heading sigma is not read). @p limits NULL:
 * EC_MAGCAL_LIMITS_DEFAULT; @p bounds NULL: EC_AIDED_BOUNDS_DEFAULT.
 * @return the reason bits; EC_MAGCAL_FIT_FAILED when a or q is NULL
 */
/* Stack: <= 272 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
uint32_t ec_aided_reasons(int32_t model, const ec_aided_result *a, const ec_magcal_figures *q,
                          size_t n, float accel_noise, float gravity,
                          const ec_magcal_limits *limits, const ec_aided_bounds *bounds);

/** Name of one reason bit: the EC_AIDED_* ones ("dip_spread_too_high",
 * "dip_spread_increased"), else ec_magcal_reason_str's. */
const char *ec_aided_reason_str(uint32_t reason_bit);

/* Internal state of the aided fit in bounded slices (ec_online runs it one
 * step per sensor period), public only so that a caller can own one by value
 * (sizeof); treat the fields as private. */
#define EC_AIDED_MAX_PARAMS 13 /* c 3, L 6, k 1, omega 3 */
typedef struct {
    int32_t model, rot;
    int32_t fd;              /* 1: the Jacobian by central differences (the check) */
    int32_t np, nl;          /* all parameters; L parameters */
    const float *accel;      /* [n][3] rows, with st (NULL: all static) ... */
    const uint8_t *st;
    const int16_t *accel_q;  /* ... or [n][3] unit vectors x 32767, zero when not static */
    ec_magcal_sample_set s;
    float w1, w2;            /* 1 / sigma of each residual */
} ec_aided_problem;

typedef struct {
    ec_aided_problem p;
    int32_t phase, pass, round, it, fails, sphere_start;
    size_t next, n_static;
    float field_ut, mu, cost, acc, sq[2], sum[3], rms_th[2];
    uint32_t cnt[2], dip_m;
    float th[EC_AIDED_MAX_PARAMS], th0[EC_AIDED_MAX_PARAMS], trial[EC_AIDED_MAX_PARAMS];
    float jtr[EC_AIDED_MAX_PARAMS], jtr_t[EC_AIDED_MAX_PARAMS];
    float jtj[EC_AIDED_MAX_PARAMS * EC_AIDED_MAX_PARAMS], fac[EC_AIDED_MAX_PARAMS * EC_AIDED_MAX_PARAMS];
    ec_magcal_result alg;    /* the start: the fallback */
    ec_aided_dip alg_dip;
    ec_aided_result out;
    ec_status status;
} ec_aided_job;

/**
 * Fit @p model (4, 7, 10) with the dip constraint. Falls back to the
 * magnetometer-only algebraic fit (aided = 0) when the joint fit does not
 * converge to a plausible solution (centre within half a radius, W^-1
 * eigenvalues within 2x, |Q| under 10 deg, at least one static sample usable
 * under the new calibration). When no @p model ellipsoid fits the samples
 * the fit starts from the sphere; if it then falls back, fit.model is 4 (the
 * sphere it is), not @p model. A sample flagged static whose
 * accelerometer is unusable (zero, NaN, infinite, overflowing) counts as
 * not static: flagging it changes nothing.
 * @return EC_OK or the algebraic fit's error; EC_ERR_TOO_FEW with fewer than
 *         model usable static samples, or none left for the dip figures
 *         (then out->fit is the algebraic fit, aided = 0, out->dip as
 *         ec_aided_dip_figures gives it, heading_sigma_deg +inf).
 *         out->raw_dip is ec_aided_dip_figures of the raw field on the
 *         static samples, the reference of EC_AIDED_DIP_SPREAD_INCREASED.
 */
/* Stack: <= 3440 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_aided_fit(ec_magcal_model model, const float *mag_ut, const float *accel_g,
                       const uint8_t *is_static, size_t n, float field_ut, int fit_rotation,
                       ec_aided_result *out);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_AIDED_H */
