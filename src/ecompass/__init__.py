"""ecompass: prove a tilt-compensated eCompass and its magnetic calibration
before the board exists.

The public API is Python; the kernels are the project's C99 core.
"""

from ecompass.accelcal import AccelCalibration, calibrate_accel
from ecompass.calibration import Calibration, load_calibration
from ecompass.compass import STATUS_NAMES, Attitude, attitude, heading, tilt
from ecompass.csvio import SIM_COLUMNS
from ecompass.errors import InputError
from ecompass.exports import export
from ecompass.frames import EULER_RANGES_DEG, FRAME_CODES
from ecompass.geomag import GeoField, geomag
from ecompass.magcal import CalibrationResult, calibrate, dip_figures
from ecompass.online import OnlineCalibrator
from ecompass.scenarios import Scenario, Thresholds, default_suite, load_suite
from ecompass.sensors import SensorModel
from ecompass.simulation import Simulation, simulate
from ecompass.validate import ValidationReport, validate

try:  # the one version is the VERSION file, through the installed metadata
    from importlib.metadata import version as _dist_version

    __version__ = _dist_version("ecompass")
except Exception:  # imported from a tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "AccelCalibration",
    "Attitude",
    "calibrate_accel",
    "Calibration",
    "CalibrationResult",
    "calibrate",
    "export",
    "EULER_RANGES_DEG",
    "FRAME_CODES",
    "InputError",
    "OnlineCalibrator",
    "Scenario",
    "Thresholds",
    "ValidationReport",
    "default_suite",
    "dip_figures",
    "load_suite",
    "validate",
    "SIM_COLUMNS",
    "STATUS_NAMES",
    "Simulation",
    "attitude",
    "load_calibration",
    "simulate",
    "tilt",
    "heading",
    "GeoField",
    "geomag",
    "SensorModel",
    "__version__",
]
