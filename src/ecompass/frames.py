"""The note's three coordinate frames (section 2.1, Table 1), by name.

| frame   | axes x,y,z | accel when flat | R (earth -> device)                       | heading   |
|---------|------------|-----------------|-------------------------------------------|-----------|
| ned     | N, E, D    | +1 g on z       | Rx(roll) Ry(pitch) Rz(yaw)                | yaw       |
| android | E, N, U    | +1 g on z       | Rx(pitch) Ry(roll) Rz(yaw), anticlockwise | yaw       |
| win8    | E, N, U    | -1 g on z       | Ry(roll) Rx(pitch) Rz(yaw)                | 360 - yaw |

Their Euler ranges (EULER_RANGES_DEG):

| frame   | roll (deg)  | pitch (deg) | yaw (deg) |
|---------|-------------|-------------|-----------|
| ned     | [-180, 180) | [-90, 90)   | [0, 360)  |
| android | [-90, 90)   | [-180, 180) | [0, 360)  |
| win8    | [-90, 90)   | [-180, 180) | [0, 360)  |
"""

from __future__ import annotations

from ecompass import _core
from ecompass.errors import InputError

#: Frame names and their C enum values (ec_frame; the note's NED/ANDROID/WIN8).
FRAME_CODES = {
    "ned": _core.EC_FRAME_NED,
    "android": _core.EC_FRAME_ANDROID,
    "win8": _core.EC_FRAME_WIN8,
}

#: Half-open Euler ranges of the simulation, (lo, hi) in degrees (Table 1).
EULER_RANGES_DEG = {
    "ned": {"roll": (-180.0, 180.0), "pitch": (-90.0, 90.0), "yaw": (0.0, 360.0)},
    "android": {"roll": (-90.0, 90.0), "pitch": (-180.0, 180.0), "yaw": (0.0, 360.0)},
    "win8": {"roll": (-90.0, 90.0), "pitch": (-180.0, 180.0), "yaw": (0.0, 360.0)},
}

#: Orientation sampling modes and their C enum values (ec_orient_mode).
ORIENTATION_CODES = {"euler": _core.EC_ORIENT_EULER, "uniform": _core.EC_ORIENT_UNIFORM}


def frame_code(frame: str) -> int:
    """The C enum value of a frame name ('ned', 'android' or 'win8')."""
    if isinstance(frame, str) and frame.lower() in FRAME_CODES:
        return FRAME_CODES[frame.lower()]
    raise InputError(f"frame: unknown frame {frame!r} (expected ned, android or win8)")


def orientation_code(mode: str) -> int:
    """The C enum value of an orientation mode ('euler' or 'uniform')."""
    if isinstance(mode, str) and mode.lower() in ORIENTATION_CODES:
        return ORIENTATION_CODES[mode.lower()]
    raise InputError(f"orientations: unknown mode {mode!r} (expected euler or uniform)")
