#include "ecompass/status.h"

const char *ec_status_str(ec_status status)
{
    switch (status) {
    case EC_OK: return "ok";
    case EC_ERR_NULL: return "required pointer is NULL";
    case EC_ERR_FRAME: return "unknown frame";
    case EC_ERR_NONFINITE: return "non-finite input";
    case EC_ERR_FIELD: return "field strength must be finite and > 0 uT";
    case EC_ERR_INCLINATION: return "inclination must lie in [-90, 90] deg";
    case EC_ERR_SOFT_IRON: return "soft-iron matrix W is singular or non-finite";
    case EC_ERR_HARD_IRON: return "hard-iron vector V is non-finite";
    case EC_ERR_SCALE: return "counts per g and per uT must be finite and > 0";
    case EC_ERR_NOISE: return "noise sigma must be finite and >= 0";
    case EC_ERR_MODE: return "unknown orientation mode";
    case EC_ERR_ANGLE: return "angle is non-finite or too large";
    case EC_ERR_TOO_FEW: return "fewer samples than the model needs";
    case EC_ERR_DEGENERATE: return "the samples determine no ellipsoid";
    case EC_ERR_MODEL: return "unknown calibration model (expected 4, 7 or 10)";
    case EC_ERR_CONFIG: return "configuration field outside its documented range";
    case EC_ERR_STORAGE: return "storage too small for the configured capacity";
    case EC_ERR_NO_CALIBRATION: return "no calibration yet";
    case EC_ERR_BLOB: return "saved calibration blob is corrupt or implausible";
    case EC_ERR_HAL_MAP: return "not a signed permutation of the axes";
    case EC_ERR_STATE: return "corrupt engine or job state";
    case EC_ERR_ARGUMENT: return "argument outside its documented range";
    case EC_ERR_UNDETERMINED: return "the log hardly turns: the data cannot tell the answers apart";
    case EC_ERR_MOTION_KIND: return "unknown motion kind";
    case EC_ERR_NUMERIC: return "an exact internal computation failed (a defect of the core)";
    }
    return "unknown status";
}
