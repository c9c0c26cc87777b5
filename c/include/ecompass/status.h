/**
 * @file status.h
 * @brief Explicit error channel of the ecompass C core.
 *
 * Every function that can fail returns an ec_status; results go out through
 * out-parameters. EC_OK is 0 so that `if (st) ...` reads naturally.
 */
#ifndef ECOMPASS_STATUS_H
#define ECOMPASS_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/** Status codes. Each means one thing; the numbering is part of the ABI
 * (stable: new codes are only appended; Python reads them as constants). */
typedef enum {
    EC_OK = 0,                /**< success */
    EC_ERR_NULL = 1,          /**< a required pointer was NULL */
    EC_ERR_FRAME = 2,         /**< unknown coordinate frame */
    EC_ERR_NONFINITE = 3,     /**< NaN or infinity in an input */
    EC_ERR_FIELD = 4,         /**< field strength not finite or not > 0 */
    EC_ERR_INCLINATION = 5,   /**< inclination outside [-90, 90] deg */
    EC_ERR_SOFT_IRON = 6,     /**< soft-iron matrix W singular or non-finite */
    EC_ERR_HARD_IRON = 7,     /**< hard-iron vector V non-finite */
    EC_ERR_SCALE = 8,         /**< counts per g / per uT not finite or not > 0 */
    EC_ERR_NOISE = 9,         /**< noise sigma negative or non-finite */
    EC_ERR_MODE = 10,         /**< unknown orientation sampling mode */
    EC_ERR_ANGLE = 11,        /**< angle non-finite or beyond EC_SIM_MAX_ABS_ANGLE_DEG */
    EC_ERR_TOO_FEW = 12,      /**< fewer samples than the model has parameters */
    EC_ERR_DEGENERATE = 13,   /**< the data determine no ellipsoid (e.g. all in a plane) */
    EC_ERR_MODEL = 14,        /**< unknown calibration model (not 4, 7 or 10) */
    EC_ERR_CONFIG = 15,       /**< a configuration field outside its documented range */
    EC_ERR_STORAGE = 16,      /**< caller-provided storage too small */
    EC_ERR_NO_CALIBRATION = 17, /**< nothing to save or use: no calibration yet */
    EC_ERR_BLOB = 18,         /**< saved blob corrupt, from another version, or implausible */
    EC_ERR_HAL_MAP = 19,      /**< not a signed permutation of the three axes */
    EC_ERR_STATE = 20,        /**< corrupt engine or job state (unknown phase) */
    EC_ERR_ARGUMENT = 21,     /**< an argument outside its documented range */
    EC_ERR_UNDETERMINED = 22, /**< the data cannot tell the answers apart (a log that hardly turns) */
    EC_ERR_MOTION_KIND = 23,  /**< unknown motion kind (ec_motion_kind) */
    EC_ERR_NUMERIC = 24       /**< an exact internal computation broke down: a defect of the core */
} ec_status;

/** One past the largest status code (for tables and range checks). */
#define EC_STATUS_COUNT 25

/** Short, static, human-readable description of a status (never NULL). */
const char *ec_status_str(ec_status status);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_STATUS_H */
