"""ecompass: prove a tilt-compensated eCompass and its magnetic calibration
before the board exists.

The public API is Python; the kernels are the project's C99 core.
"""
from ecompass.csvio import SIM_COLUMNS
from ecompass.errors import InputError
from ecompass.frames import EULER_RANGES_DEG, FRAME_CODES
from ecompass.simulation import Simulation, simulate

__version__ = "0.1.0"

__all__ = ["EULER_RANGES_DEG", "FRAME_CODES", "InputError", "SIM_COLUMNS",
           "Simulation", "simulate", "__version__"]
