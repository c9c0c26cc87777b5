/**
 * @file magcal.h
 * @brief Hard- and soft-iron magnetic calibration: 4-, 7- and 10-element
 * fits, a geometric refinement, quality figures and acceptance.
 *
 * Model (note eq. 25): Bp = W Bc + V, so the calibrated field is
 * Bc = W^-1 (Bp - V) with |Bc| = B in every orientation.
 *
 * | model | unknowns                       | algebraic fit                       |
 * |-------|--------------------------------|-------------------------------------|
 * | 4     | V, B (W^-1 = I)                | linear least squares: b.b = 2 b.V + (B^2 - V.V) |
 * | 7     | V, B, diagonal W^-1            | smallest singular vector, 7 monomials  |
 * | 10    | V, B, symmetric W^-1           | smallest singular vector, 10 monomials |
 *
 * The samples are centred on their mean and scaled by their RMS radius for
 * conditioning; the design rows are folded one by one into a triangular
 * factor R with Givens rotations (an incremental QR, so memory does not
 * grow with n and the conditioning is that of the data, not of its square);
 * the 7/10-element solution is the smallest right singular vector of R, by
 * inverse iteration with triangular solves. W^-1 is the symmetric square
 * root of the fitted quadric, normalised to det W^-1 = 1 with the scale in B
 * (the companion software's convention), or to |Bc| = field_ut when a
 * reference field strength is given.
 *
 * Limit: magnetometer data determine W^-1 only up to a rotation. The fit
 * returns the symmetric W^-1; a soft-iron matrix with a rotational part
 * leaves a heading error equal to that rotation angle, which no calibration
 * from magnetometer data alone can remove.
 *
 * Refinement: Levenberg-Marquardt on | W^-1 (b - V) | - B from the algebraic
 * fit. It reduces the bias noise puts into algebraic fits. It runs only when
 * the algebraic fit's coverage is at least EC_MAGCAL_REFINE_MIN_COVERAGE_PCT
 * (a 10-element one under EC_MAGCAL_REFINE_MIN_COVERAGE_10_PCT is kept
 * only when it shows a collapse),
 * and is kept only if it lowers the cost and stays plausible (the centre
 * moves less than half a radius, the soft-iron eigenvalues change by less
 * than 2x): on partial coverage geometric fits slide toward a huge offset
 * and a tiny W^-1 that look perfect, and even bounded steps that way cost
 * heading accuracy.
 *
 * Memory: no heap, no globals; the caller owns the samples. Stack: about
 * 1.3 KB in the deepest call (ec_magcal_fit with refinement).
 */
#ifndef ECOMPASS_MAGCAL_H
#define ECOMPASS_MAGCAL_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/status.h"
#include "ecompass/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Coverage below which the geometric refinement is not attempted, %. */
#define EC_MAGCAL_REFINE_MIN_COVERAGE_PCT 70.0f
/** Coverage below which a 10-element refinement is kept only when it
 * shows a collapse (its coverage falls under the 10-element acceptance
 * bound of EC_MAGCAL_LIMITS_DEFAULT), %. Between 70 and 80 % the
 * refinement never improved a fit (full sphere N = 150: equal within 0.001
 * deg) and cost hand-held sets (never upside down, 70-76 % coverage) up to
 * 3x at 1 uT (N = 1000, 40 trials: median 0.50 deg refined, 0.28 not);
 * but a flat turn's algebraic fits read 70-80 % too, and only the
 * refinement's collapse shows them for what they are. */
#define EC_MAGCAL_REFINE_MIN_COVERAGE_10_PCT 80.0f

/** Calibration models; the value is the number of elements fitted (MATLAB
 * magcal's fitkind in brackets). */
typedef enum {
    EC_MAGCAL_MODEL_4 = 4,  /**< V and B, W^-1 = I ("eye") */
    EC_MAGCAL_MODEL_7 = 7,  /**< plus a diagonal W^-1 ("diag") */
    EC_MAGCAL_MODEL_10 = 10 /**< plus a symmetric W^-1 ("sym") */
} ec_magcal_model;

/** A fitted calibration. */
typedef struct {
    int32_t model;          /**< an ec_magcal_model (int32_t keeps the layout fixed) */
    ec_vec3 hard_iron_ut;   /**< V, uT */
    ec_mat3 inv_soft_iron;  /**< W^-1, symmetric */
    float field_ut;         /**< B, uT: the reference field when one was given */
    float fitted_field_ut;  /**< B the data imply (before any reference scaling), uT */
    float fit_error_pct;    /**< 50 sqrt(mean((|Bc|^2 - B^2)^2)) / B^2: ~ relative RMS error of |B|, % */
    int32_t refined;        /**< 1 if the geometric refinement was kept */
} ec_magcal_result;

/** Quality of a calibration on a set of samples. */
typedef struct {
    float coverage_pct;     /**< share of 100 equal-area sphere regions the measured directions b - V reach */
    float field_spread_pct; /**< 100 std(|Bc|) / mean(|Bc|) */
    float wobble_pct;       /**< centre of the best-fit sphere of Bc from the origin, % of B */
    float fit_error_pct;    /**< as in ec_magcal_result */
    float hard_iron_sigma_ut; /**< 1-sigma uncertainty of V from the fit's covariance, uT */
    float soft_iron_sigma;    /**< 1-sigma relative uncertainty of W^-1 */
    float heading_sigma_deg;  /**< heading uncertainty they imply for a horizontal field, deg */
} ec_magcal_figures;

/** Acceptance bounds; copy EC_MAGCAL_LIMITS_DEFAULT and edit. */
typedef struct {
    float min_field_ut, max_field_ut; /**< plausible B, uT (companion software: 10, 90) */
    float max_fit_error_pct;          /**< default 3 (companion software: 15) */
    float min_coverage_pct[3];        /**< per model 4, 7, 10 */
    uint32_t min_samples[3];          /**< per model 4, 7, 10 */
    float max_soft_iron_ratio;        /**< largest / smallest eigenvalue of W^-1 */
    float max_heading_sigma_deg;      /**< predicted heading uncertainty */
} ec_magcal_limits;

extern const ec_magcal_limits EC_MAGCAL_LIMITS_DEFAULT;

/* Internal state types, public only so that callers can own a job by value
 * (sizeof); treat their fields as private. */
typedef struct {
    const float *b;   /* [n][3] samples */
    size_t n;
    int32_t has_cal;  /* apply wi, v before use */
    float wi[9], v[3];
    float centre[3], scale;
} ec_magcal_sample_set;

typedef struct {
    float r[11][11]; /* upper-triangular factor */
    int32_t w;
} ec_magcal_qr_state;

/**
 * A fit with its quality figures, computed in bounded slices so that a
 * sensor loop can run it one ec_magcal_job_step() per period. Caller-owned,
 * about 1 KB; no pointers into itself, so it may be copied.
 */
typedef struct {
    int32_t model, phase; /* model: an ec_magcal_model */
    float field_ut;
    size_t next;
    ec_magcal_sample_set raw, cal;
    ec_magcal_qr_state q;
    float sum[3], acc;
    uint32_t occupied[4];
    float th[9], jtj[81], jtr[9];
    ec_magcal_result fit;
    ec_magcal_figures figures;
    ec_status status;
    /* set after start, or 0: end after the coverage pass when coverage is
     * below stop_below_coverage_pct, or after the uncertainty when the
     * heading sigma is above stop_above_sigma_deg (a refused fit: the
     * remaining figures unmeasured, NaN, and the sigmas +inf) */
    float stop_below_coverage_pct, stop_above_sigma_deg;
} ec_magcal_job;

/**
 * Start an algebraic fit of @p model to n samples plus its figures (as
 * ec_magcal_fit_algebraic() then ec_magcal_quality(); no refinement). The
 * samples must stay unchanged until the job is done.
 * @return EC_OK, or the input error (then the job is done with that status)
 */
/* Stack: <= 64 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_job_start(ec_magcal_job *job, ec_magcal_model model,
                              const float *mag_ut, size_t n, float field_ut);

/**
 * Advance the job by at most the work of @p max_samples visits of its
 * costliest pass (the 10-element fold, ~760 x86 and ~830 Cortex-M4F
 * instructions a visit), running the cheaper passes and stages that fit in
 * it, and at least one visit or stage; a step ends where the job becomes
 * decidable. @return 1 while running, 0 when done: then job->status,
 * job->fit and job->figures hold the result.
 */
/* Stack: <= 640 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
int ec_magcal_job_step(ec_magcal_job *job, size_t max_samples);

/**
 * Let the job fit the first @p n samples of its array, n at least the
 * current count, when the samples after the current count were appended
 * since the start (a buffer that only grows): possible until the fit is
 * solved, as the passes before it take samples in order, so a fit
 * running in slices need not leave out what arrived meanwhile. The centre
 * and scale the fit normalises by may then be those of the first samples
 * (any close ones serve), so the result is the one-shot fit of the n
 * samples within float rounding, not bit for bit (V within 1e-3 uT, a
 * heading sigma within 0.05 % in the tests). The new samples must stay
 * unchanged until the job is done.
 * @return 1 when the job now fits n samples, 0 (nothing changed) when it
 * is past its fold, done, n is smaller than its count, or a new sample is
 * not finite
 */
/* Stack: <= 16 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
int ec_magcal_job_extend(ec_magcal_job *job, size_t n);

/**
 * 1 once every figure that ec_magcal_reasons() reads is final (the fit, its
 * fit error, coverage and the sigmas; so a caller may decide on acceptance
 * then), 0 before; 1 when done. The field spread and wobble, reported
 * only, follow in later steps and read NaN until they are measured.
 */
/* Stack: <= 0 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
int ec_magcal_job_decidable(const ec_magcal_job *job);

/** Reasons a calibration is not accepted (bit flags). */
enum {
    EC_MAGCAL_TOO_FEW_SAMPLES = 1u << 0,
    EC_MAGCAL_LOW_COVERAGE = 1u << 1,
    EC_MAGCAL_FIELD_RANGE = 1u << 2,
    EC_MAGCAL_FIT_ERROR = 1u << 3,
    EC_MAGCAL_SOFT_IRON = 1u << 4,
    EC_MAGCAL_FIT_FAILED = 1u << 5,
    EC_MAGCAL_UNCERTAIN = 1u << 6,
    EC_MAGCAL_MODEL_TOO_SIMPLE = 1u << 7
};

/**
 * 1 when a 4- or 7-element fit with fit error @p lower_pct is too simple
 * for data whose 10-element fit error is @p ten_pct: lower > 1.5 ten + 0.3 %,
 * or sqrt(lower^2 - ten^2) > 1 %. With noise alone the three fit errors
 * agree within ~15 % at 30 samples; a soft iron the lower model cannot
 * express shows as a gap: the second test measures it beside the noise
 * (the two add in quadrature), 1 % of it with 1.2-1.7 deg of heading error.
 */
int ec_magcal_model_too_simple(float lower_pct, float ten_pct);

/**
 * The check a 4- or 7-element fit gets whether chosen or forced: ORs
 * EC_MAGCAL_MODEL_TOO_SIMPLE into @p why when ec_magcal_model_too_simple()
 * holds against the 10-element algebraic fit of the same samples. Adds
 * nothing for @p model 10, fewer than 10 samples, or samples no 10-element
 * ellipsoid fits.
 * @param mag_ut         [n][3] raw magnetometer, uT, finite (as fitted)
 * @param fit_error_pct  the lower fit's fit error on these samples, %
 * @return EC_OK, or EC_ERR_NULL (why, or mag_ut with n > 0)
 */
/* Stack: <= 1200 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_check_model(int32_t model, const float *mag_ut, size_t n,
                                float fit_error_pct, uint32_t *why);

/**
 * Algebraic fit of @p model (4, 7 or 10) to n samples.
 * @param mag_ut    [n][3] raw magnetometer, uT, finite
 * @param field_ut  reference |Bc| in uT, or 0 for det W^-1 = 1
 * @return EC_OK, EC_ERR_NULL, EC_ERR_MODEL (bad model), EC_ERR_NONFINITE,
 *         EC_ERR_FIELD (negative/non-finite field_ut), EC_ERR_TOO_FEW
 *         (n < model) or EC_ERR_DEGENERATE (no ellipsoid fits)
 */
/* Stack: <= 1120 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_fit_algebraic(ec_magcal_model model, const float *mag_ut, size_t n,
                                  float field_ut, ec_magcal_result *out);

/**
 * Geometric refinement of @p fit in place; keeps the input when the
 * refinement does not lower the cost or leaves the plausible region
 * (fit->refined tells which). @return as ec_magcal_fit_algebraic
 */
/* Stack: <= 1488 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_refine(const float *mag_ut, size_t n, float field_ut,
                           ec_magcal_result *fit);

/** Algebraic fit then refinement (when @p refine). */
/* Stack: <= 1520 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_fit(ec_magcal_model model, const float *mag_ut, size_t n,
                        float field_ut, int refine, ec_magcal_result *out);

/** Quality figures of @p fit on n samples. */
/* Stack: <= 1312 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_quality(const float *mag_ut, size_t n,
                            const ec_magcal_result *fit, ec_magcal_figures *q);

/**
 * Reasons (EC_MAGCAL_* bits) why @p fit with quality @p q from n samples
 * fails @p limits (NULL: the defaults); 0 means accepted. The field range
 * applies to fit->fitted_field_ut, the plausibility of the data.
 */
/* Stack: <= 240 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
uint32_t ec_magcal_reasons(const ec_magcal_result *fit, const ec_magcal_figures *q,
                           size_t n, const ec_magcal_limits *limits);

/** Name of one reason bit ("too_few_samples", ...), or "unknown". */
const char *ec_magcal_reason_str(uint32_t reason_bit);

/** The coverage figure's regions: 10 bands of equal height in z (equal
 * area, Archimedes) x 10 equal sectors in azimuth; region = 10 band +
 * sector, band 0 at z = -1, sector 0 at azimuth -180 deg. */
#define EC_MAGCAL_COVERAGE_BANDS 10
#define EC_MAGCAL_COVERAGE_SECTORS 10

/**
 * The regions coverage_pct counts: bit r of @p occupied (word r / 32) set
 * when a direction of b - V falls in region r. @p fit NULL (no calibration
 * yet): the directions about the samples' mean, which the hard iron
 * dominates. Zero and non-finite samples are skipped.
 * @return EC_OK; EC_ERR_NULL
 */
/* Stack: <= 128 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_coverage_map(const float *mag_ut, size_t n, const ec_magcal_result *fit,
                                 uint32_t occupied[4]);

/** Apply a calibration: bc = W^-1 (b - V) for n samples (may alias). */
/* Stack: <= 128 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_apply(const float *mag_ut, size_t n, const ec_magcal_result *fit,
                          float *calibrated_ut);

/** A live session resends a calibration to the board only when it moves
 * some kept sample's calibrated field direction by more than this, deg
 * (ec_magcal_direction_change_deg): at most 0.6 deg of heading at 65 deg
 * dip (0.25 / cos 65), while a board that stores the packet in flash is
 * not written on every fit round (later rounds move ~0.01 deg). */
#define EC_MAGCAL_RESEND_MIN_CHANGE_DEG 0.25f

/**
 * The largest angle, deg, between the calibrated field directions W^-1
 * (b - V) that @p a and @p b give to the same readings, over @p n samples:
 * how far a new calibration moves what the old one showed. Non-finite
 * samples, and samples either calibration maps to zero, are skipped.
 * @return EC_OK; EC_ERR_NULL; EC_ERR_ARGUMENT when no sample counts
 *         (*change_deg is then +inf)
 */
/* Stack: <= 128 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_magcal_direction_change_deg(const float *mag_ut, size_t n, const ec_magcal_result *a,
                                         const ec_magcal_result *b, float *change_deg);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_MAGCAL_H */
