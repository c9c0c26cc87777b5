/**
 * @file online.h
 * @brief Online magnetic calibration for firmware: a direction-binned
 * measurement buffer, periodic time-sliced fits, acceptance with fit-error
 * aging, detection of a changed magnetic environment, and a CRC-checked
 * flash blob.
 *
 * Use from a sensor loop, one call of each per sample:
 *
 *     ec_online_update_accel(&e, mag_ut, accel_g, t_s); // store (bounded cost);
 *                                         // ec_online_update without an accelerometer
 *     ec_online_step(&e, &event);         // one slice of fit work, if any
 *
 * Buffer. The caller owns the state and EC_ONLINE_STORAGE_BYTES(capacity)
 * bytes of sample storage; there is no heap. A sample is binned by the
 * direction of its calibrated field (before the first calibration, or after
 * a change of environment, by its direction from the buffer's mean: the raw
 * direction is dominated by the hard iron) into at most capacity equal-area
 * regions of the sphere (b bands of equal height in z x s sectors, s ~ 2b;
 * 11 x 23 for 256):
 *  - a sample within min_distance_ut (L1) of a stored sample in its region
 *    or of one of the last EC_ONLINE_RECENT stored is not stored twice (so
 *    sensor noise of a still device adds nothing);
 *  - until the buffer is full every other sample is appended (so the first
 *    fit comes after some hundred updates, not after one sample per region);
 *  - when full, a sample replaces one in its region, or, in a new
 *    region, retires the oldest sample of a region holding several, so
 *    coverage is never given up.
 * So a device held still cannot fill the buffer with one direction. The
 * binning needs no accelerometer. With one, a static sample (see
 * ec_online_update_accel) is stored with its gravity direction.
 *
 * Fits. Every fit_interval updates (back to back while there is no
 * current calibration; once min_samples[0] samples are stored) a round
 * tries the 10-, 7- and 4-element models whose minimum sample count is met,
 * highest first, each as an ec_magcal_job run the cost of slice_samples
 * visits of its costliest pass per step, on a snapshot of the buffer taken
 * when the round starts (the buffer keeps collecting meanwhile; samples
 * appended while the round's first fit is still folding join its snapshot).
 * A candidate is decided in the step after its acceptance figures are known
 * (ec_magcal_job_decidable); an accepted one's field spread and wobble,
 * reported only, are measured in the steps after (NaN until then,
 * figures_pending set). A lower model whose
 * coverage bound the round's 10-element fit missed is skipped, and a fit
 * refused on coverage or on its heading sigma ends there (its remaining
 * figures unmeasured) unless the aided fit may follow it. When the
 * 10-element fit is refused and the snapshot holds at least
 * limits.min_samples[2] static samples, the accelerometer-aided fit
 * (aided.h; no mounting rotation) follows it, judged by the offline
 * calibration's aided acceptance, ec_aided_reasons under limits and the
 * aided bounds: the dip constraint stands in for the 10-element coverage
 * bound, its predicted heading sigma must meet the bound (and 0.65 deg
 * under 40 % coverage), its static dip spread must not exceed the raw
 * field's nor ec_aided_dip_bound_deg of the accelerometer noise the
 * engine measured (accel_noise_g of ec_online_state). A candidate
 * is accepted when ec_magcal_reasons() finds nothing (with a predicted
 * heading sigma bound of 0.5 deg by default), the lower models are not too
 * simple for the round's 10-element fit, and either there is no current
 * calibration, or the current one is stale, or the candidate's fit error is
 * at most the current calibration's aged fit error, or it is a higher
 * model, or its predicted heading uncertainty is lower (fit errors are
 * noise-dominated once the model is right). Aging adds age_pct_per_day to the current
 * fit error per day, so a calibration is eventually refreshed.
 *
 * Changed environment. A running mean (window change_window) of
 * | |W^-1 (b - V)| / B - 1 | over incoming samples above change_misfit_pct
 * means the calibration no longer fits (the device moved to another mount,
 * a magnet came near): the buffer is cleared, the calibration is marked
 * stale (still reported, replaced by the next acceptable fit) and collection
 * restarts. Aging alone would take days.
 *
 * Cost, the documented bound (x86 instructions per call, callgrind, checked
 * by bench/bench_online.py at capacity 256 and slice 24, on a full-motion
 * stream and on a hand-held one with the accelerometer):
 *   ec_online_update <= 6000 (the region scan: ~5 per stored sample, the
 *                       duplicate test in the region, the misfit monitor),
 *   ec_online_step   <= 20000 (at most slice_samples visits of the costliest
 *                       pass, ~760-1140 instructions each with the aided
 *                       fit's J^T J at half the visits, more visits of the
 *                       cheaper passes, or one solve stage).
 * Memory: sizeof(ec_online) (~3.6 KB with the aided fit's state) +
 * EC_ONLINE_STORAGE_BYTES(capacity) (11 KB for 256) + about 1 KB of stack.
 */
#ifndef ECOMPASS_ONLINE_H
#define ECOMPASS_ONLINE_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/aided.h"
#include "ecompass/magcal.h"
#include "ecompass/motioncal.h"
#include "ecompass/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Bytes of sample storage for @p capacity samples: the buffer (float[3]
 * field, int16[3] accelerometer direction, uint32 stamp, uint16 region), a
 * snapshot of field and direction that a fit reads while the buffer keeps
 * collecting, and a uint16 count per region. 44 bytes per sample: 11 KB for 256. */
#define EC_ONLINE_STORAGE_BYTES(capacity) ((size_t)(capacity) * 44u)

/** Last stored samples that a new one is checked against for a duplicate
 * (besides those in its region). */
#define EC_ONLINE_RECENT 8u

/** Accelerometer samples in the static test of ec_online_update_accel. */
#define EC_ONLINE_STATIC_WINDOW 5u

/** Static windows the accelerometer noise estimate averages over (a running
 * mean, then an exponential one of this length): at 100 Hz, ~40 s of rest.
 * Noise along gravity is what |a| shows, the per-axis noise of an isotropic
 * accelerometer. Windows whose std exceeds static_max_std_g are not static,
 * so a noise near that bound reads low: the bound widens less than the
 * offline calibration's, never more. */
#define EC_ONLINE_NOISE_WINDOWS 4096u

/** Largest |component| of a sample ec_online_update takes, uT: 20x the
 * full scale of common MEMS magnetometers (~5000 uT), and small enough that
 * squares and sums over a full buffer stay finite in float32. */
#define EC_ONLINE_MAX_ABS_UT 1.0e5f

/** Tolerance on det W^-1 = 1 (the online fits' normalisation) for a
 * restored blob; float32 fits land within ~1e-6 of 1. */
#define EC_ONLINE_DET_TOLERANCE 1.0e-3f

/** Size of the persisted calibration blob, bytes. */
#define EC_ONLINE_BLOB_BYTES 76u

/** Engine settings; copy EC_ONLINE_CONFIG_DEFAULT and edit. */
typedef struct {
    uint16_t capacity;         /**< stored samples, 16..4096 (default 256) */
    uint16_t slice_samples;    /**< sample visits per step, >= 1 (default 24) */
    uint16_t min_samples[3];   /**< stored samples before trying 4, 7, 10 elements:
                                    >= 4, 7, 10 and <= capacity (40, 80, 100) */
    uint16_t change_window;    /**< samples in the running misfit, >= 1 (default 50) */
    uint32_t fit_interval;     /**< updates between fit rounds, >= 1 (default 200) */
    float min_distance_ut;     /**< L1 distance under which a sample is a duplicate,
                                    finite >= 0 (5 uT) */
    float age_pct_per_day;     /**< fit-error aging, finite >= 0 (1 % per day) */
    float update_rate_hz;      /**< clock when update() gets no time, finite > 0 (100 Hz) */
    float change_misfit_pct;   /**< running misfit that means a changed environment,
                                    finite > 0 (10 %) */
    float static_tol_g;        /**< static: |a| within this of 1 g, 0 < tol < 1 (0.05 g) */
    float static_max_std_g;    /**< static: std of |a| over EC_ONLINE_STATIC_WINDOW
                                    samples at most this, finite > 0 (0.015 g) */
    ec_aided_bounds aided;     /**< aided acceptance (EC_AIDED_BOUNDS_DEFAULT): max_dip_std_deg
                                    finite > 0, dip_noise_factor and max_dip_increase_deg
                                    finite >= 0, low_coverage_pct 0..100,
                                    low_coverage_sigma_deg finite > 0 */
    ec_magcal_limits limits;   /**< acceptance bounds (EC_MAGCAL_LIMITS_DEFAULT): finite,
                                    0 < min field < max field, fit error > 0, coverage
                                    0..100, soft-iron ratio >= 1, heading sigma > 0 */
} ec_online_config;

extern const ec_online_config EC_ONLINE_CONFIG_DEFAULT;

/** Reason bit (beside the EC_MAGCAL_* ones) of a candidate that passed
 * acceptance but was not better than the current calibration. */
#define EC_ONLINE_NOT_BETTER (1u << 8)

/** What a step decided. */
typedef enum {
    EC_ONLINE_NONE = 0,     /**< nothing decided (collecting, or a fit in progress) */
    EC_ONLINE_ACCEPTED = 1, /**< a new calibration was accepted */
    EC_ONLINE_REJECTED = 2, /**< a fit round ended with no acceptable candidate */
    EC_ONLINE_RESET = 3     /**< a changed environment cleared the buffer */
} ec_online_event;

/** One past the largest ec_online_event. */
#define EC_ONLINE_EVENT_COUNT 4

/** The event's name ("none", "accepted", "rejected", "reset"), "unknown"
 * for any other value. */
const char *ec_online_event_str(ec_online_event event);

/** The engine (caller-owned; about 3.6 KB plus the sample storage).
 * Every field is private: its layout may change in any release. Read the
 * calibration with ec_online_calibration() and the counters and flags with
 * ec_online_get_state(); change the engine only through the functions below.
 * (The struct is declared here so that the caller can own it without a heap.) */
typedef struct {
    ec_online_config cfg;
    float *mag;        /* [capacity][3] */
    float *snap;       /* [capacity][3] what the running fit reads */
    int16_t *accq;     /* [capacity][3] accelerometer unit vector x 32767, 0 = not static */
    int16_t *snapq;    /* [capacity][3] its snapshot */
    uint16_t *occ;     /* [capacity] stored samples per region */
    uint32_t round_count, round_static; /* samples, static ones, in the snapshot */
    uint32_t n_static; /* static samples stored */
    float acc_ring[EC_ONLINE_STATIC_WINDOW]; /* |a| */
    uint32_t acc_head, acc_run;
    /* mean sample variance of |a| over the static windows (the
     * accelerometer's noise per axis, squared), of acc_noise_n windows
     * (at most EC_ONLINE_NOISE_WINDOWS) */
    float acc_noise_var;
    uint32_t acc_noise_n;
    uint16_t recent[EC_ONLINE_RECENT]; /* slots of the last samples stored */
    uint32_t recent_head;
    uint32_t bands, sectors; /* the region grid */
    uint32_t *stamp;   /* [capacity] update count when stored */
    uint16_t *region;  /* [capacity] */
    uint32_t count, clock, last_round, cal_clock;
    float sum[3];      /* sum of stored samples */
    float time_s, cal_time_s, misfit;
    int32_t have_cal, stale, fitting, round_next, round_models[3];
    float round_ten_error_pct, round_ten_coverage_pct;
    ec_magcal_result cal;
    ec_magcal_figures cal_figures;
    int32_t cal_figures_known; /* 0 after a restore: the figures are "unknown" */
    ec_magcal_job job;
    ec_aided_job ajob;  /* the aided fit after a refused 10-element one */
    int32_t aided_running, cal_aided, last_aided;
    /* the accepted calibration's field spread and wobble, reported only,
     * are still being measured by job (decided on before, to accept sooner) */
    int32_t figures_pending;
    /* the job reached its decision in the last step: 1 with figures to
     * come, 2 done; decided on in the next step, which has room for it */
    int32_t job_ready;
    int32_t last_event, last_model;
    uint32_t last_reasons, n_accepted, n_rejected, n_resets;
} ec_online;

/** What an application reads of the engine (ec_online_get_state). */
typedef struct {
    int32_t has_calibration;   /**< a calibration is current: accepted, restored or adopted */
    int32_t stale;             /**< the change monitor found that it no longer fits the
                                    samples: a new calibration is due, the old one is not used */
    int32_t fitting;           /**< a fit round is in progress (ec_online_step has work) */
    int32_t calibration_aided; /**< the current calibration came from the accelerometer-aided fit */
    int32_t figures_known;     /**< 0 after a restore or adopt: its quality figures were not measured */
    uint32_t stored_samples;   /**< samples in the buffer */
    uint32_t static_samples;   /**< of them, those stored with a gravity direction */
    uint32_t updates;          /**< samples offered since init (wraps at 2^32) */
    int32_t last_model;        /**< model of the last candidate decided on (0 before any) */
    int32_t last_aided;        /**< that candidate came from the aided fit */
    uint32_t last_reasons;     /**< its refusal reasons: EC_MAGCAL_* and EC_AIDED_* bits, or
                                    EC_ONLINE_NOT_BETTER; 0 when it was accepted */
    uint32_t n_accepted;       /**< calibrations accepted since init */
    uint32_t n_rejected;       /**< fit rounds that ended with no acceptable candidate */
    uint32_t n_resets;         /**< buffers cleared by a changed environment */
    float calibration_time_s;  /**< sample time at which the current calibration was taken */
    /** accelerometer noise per axis, g, of the static windows (0 before any); it
     * widens the aided dip spread bound */
    float accel_noise_g;
} ec_online_state;

/**
 * Check a configuration against the ranges documented in ec_online_config.
 * @param problem  if not NULL, set to a static string naming the first bad
 *                 field and its range (e.g. "capacity: 16..4096"), or NULL
 * @return EC_OK, EC_ERR_NULL, or EC_ERR_CONFIG
 */
/* Stack: <= 24 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_check_config(const ec_online_config *cfg, const char **problem);

/**
 * Initialise with caller storage of at least EC_ONLINE_STORAGE_BYTES(cfg->capacity)
 * bytes, aligned for float (cfg NULL: EC_ONLINE_CONFIG_DEFAULT).
 * @return EC_OK, EC_ERR_NULL, EC_ERR_CONFIG for a bad config (see
 * ec_online_check_config), or EC_ERR_STORAGE when storage is too small
 */
/* Stack: <= 52 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_init(ec_online *e, const ec_online_config *cfg, void *storage,
                         size_t storage_bytes);

/**
 * Copy the initialised engine @p src, its buffer, snapshot and running fit, into @p dst with
 * its own storage (at least EC_ONLINE_STORAGE_BYTES(src->cfg.capacity) bytes,
 * aligned for float, not overlapping src's): the engine holds pointers into
 * its storage, so a plain struct copy would share src's. The two then run
 * independently. @return EC_OK, EC_ERR_NULL, or EC_ERR_STORAGE (dst unchanged)
 */
/* Stack: <= 40 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_copy(ec_online *dst, const ec_online *src, void *storage,
                         size_t storage_bytes);

/**
 * Offer one magnetometer sample (uT, raw) taken at @p t_s seconds (a
 * negative t_s means "one update period after the last"). Non-finite samples
 * are refused with EC_ERR_NONFINITE, samples with a component beyond
 * +-EC_ONLINE_MAX_ABS_UT with EC_ERR_ARGUMENT; either changes nothing. May
 * detect a changed environment (then ec_online_step reports EC_ONLINE_RESET).
 */
/* Stack: <= 128 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_update(ec_online *e, const float mag_ut[3], float t_s);

/**
 * ec_online_update with the accelerometer sample @p accel_g (g, the
 * magnetometer's axes after the HAL; NULL: none) taken with it. A sample is
 * static when this and the EC_ONLINE_STATIC_WINDOW - 1 accelerometer
 * samples before it read |a| within static_tol_g of 1 g with a std of |a|
 * of at most static_max_std_g (turning keeps |a|, accelerating changes it); a static sample is stored with its gravity
 * direction, and a round whose 10-element fit is refused then tries the
 * accelerometer-aided fit (aided.h, no mounting rotation) when the
 * snapshot holds at least limits.min_samples[2] static samples. A
 * non-finite accelerometer sample makes the sample not static (never an
 * error). So a device that is never turned upside down (hand-held, a
 * vehicle) gets a calibration.
 */
/* Stack: <= 128 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_update_accel(ec_online *e, const float mag_ut[3], const float *accel_g,
                                 float t_s);

/** One slice of fit work; *event (may be NULL) tells what was decided. */
/* Stack: <= 992 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_step(ec_online *e, ec_online_event *event);

/** Clear the buffer (after a disturbance or a mechanical change); the calibration stays. */
/* Stack: <= 32 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_clear(ec_online *e);

/** Aged fit error of the current calibration, %, or +inf without one (or when stale). */
float ec_online_aged_error_pct(const ec_online *e);

/**
 * Serialise the current calibration: little-endian, magic "ECMC", version
 * 1, model, V, W^-1, B, fitted B, fit error, CRC-32 (IEEE 802.3) of the
 * preceding 72 bytes. @return EC_OK, EC_ERR_NULL, or EC_ERR_NO_CALIBRATION without a calibration
 */
/* Stack: <= 44 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_save(const ec_online *e, uint8_t blob[EC_ONLINE_BLOB_BYTES]);

/**
 * Restore a calibration from a blob; a blob with a wrong magic, version,
 * length, CRC, model or a non-finite value is refused (EC_ERR_BLOB), and so
 * is one whose contents the engine could not have accepted: a component of
 * V beyond EC_ONLINE_MAX_ABS_UT, W^-1 not symmetric positive definite, with
 * |det W^-1 - 1| > EC_ONLINE_DET_TOLERANCE or an eigenvalue ratio above
 * limits.max_soft_iron_ratio, a W^-1 its model cannot have (4: not s I;
 * 7: an off-diagonal entry), B or fitted B outside [limits.min_field_ut,
 * limits.max_field_ut], or a fit error outside
 * [0, limits.max_fit_error_pct]. Refused, nothing changes. The restored
 * calibration is current and not stale; its figures are unknown
 * (cal_figures_known = 0): the sigmas are +inf (unbounded, so any candidate
 * that passes acceptance with a finite heading sigma replaces it), coverage,
 * field spread and wobble NaN (not measured); its fit error is the blob's.
 */
/* Stack: <= 336 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_restore(ec_online *e, const uint8_t blob[EC_ONLINE_BLOB_BYTES]);

/**
 * Make a calibration received in MotionCal's packet (ec_motioncal_decode)
 * the current one, as ec_online_restore does a blob: the model is read from
 * the shape of W^-1 (off-diagonal entries: 10; a diagonal: 7; s I: 4), the
 * fitted B is B, and the fit error, which the packet does not carry, is
 * recorded as limits.max_fit_error_pct. Refused with EC_ERR_ARGUMENT,
 * nothing changed, when a calibration by the engine's bounds could not be
 * accepted (the checks of ec_online_restore: V, W^-1 symmetric positive
 * definite with det 1 within EC_ONLINE_DET_TOLERANCE and the soft-iron
 * ratio bound, B in the field bounds). The figures are unknown as after a
 * restore (sigmas +inf), so the engine's next accepted fit replaces it; the
 * change monitor watches it from the next sample on.
 * @return EC_OK, EC_ERR_NULL, or EC_ERR_ARGUMENT
 */
/* Stack: <= 328 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_adopt_motioncal(ec_online *e, const ec_motioncal_cal *cal);

/**
 * The current calibration (V, W^-1, B, fit error, model) and, when
 * @p figures is not NULL, its quality figures (coverage, spreads, sigmas;
 * +inf sigmas and NaN figures when not measured: figures_known of
 * ec_online_get_state). A stale calibration is still returned (stale tells).
 * @return EC_OK, EC_ERR_NULL (e or cal), or EC_ERR_NO_CALIBRATION with
 *         nothing written
 */
/* Stack: <= 16 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_calibration(const ec_online *e, ec_magcal_result *cal,
                                ec_magcal_figures *figures);

/** The engine's flags and counters (ec_online_state). @return EC_OK or EC_ERR_NULL */
/* Stack: <= 16 bytes on Cortex-M4F (-Os, deepest call path; make test-m4f checks) */
ec_status ec_online_get_state(const ec_online *e, ec_online_state *state);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_ONLINE_H */
