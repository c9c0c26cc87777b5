"""The heading error that sensor noise alone implies.

First-order error propagation through the tilt-compensated eCompass, for
white noise of RMS sigma_a (g, per accelerometer axis) and sigma_m (uT, per
magnetometer axis), isotropic, field B and inclination delta. Let the
estimated attitude be the true one turned by a small world-frame rotation
eps (north, east, down). Gravity fixes the tilt: eps_n = n_e, eps_e = -n_n,
the horizontal accelerometer noise in g. The field then fixes the rotation
about the vertical: the estimated east component of B must vanish, so
eps_d = eps_n tan(delta) - m_e / (B cos delta). The heading is the azimuth
of the device's heading axis, at elevation theta and azimuth psi; a
rotation eps moves it by eps_d + tan(theta) (eps_n cos psi + eps_e sin psi).
Hence

    sigma_psi^2 = (sigma_m / (B cos delta))^2
                + sigma_a^2 [(tan delta + tan theta cos psi)^2 + (tan theta sin psi)^2]

in radians, and averaged over psi: (sigma_m / B cos delta)^2 +
sigma_a^2 (tan^2 delta + tan^2 theta). The device's roll about its heading
axis does not enter. theta is the pitch in NED (the note's frames differ in
which axis is the heading axis; use that axis' elevation). A Monte Carlo
test checks it within 10 % (tests/python/test_sensors.py).

The heading axis of each frame (:func:`heading_axis`; checked against an
independent TRIAD in the tests): NED's heading is the azimuth of body x;
Windows 8's that of body y (of -y upside down, where its heading flips);
Android's is the azimuth of body x minus 90 deg (its roll, the middle
rotation, is about y, so x stays in the vertical plane of its yaw), so
the axis is x and its azimuth psi + 90. The elevation is the axis' up
component, which the accelerometer reads: gravity-positive NED and
Windows 8 read -up (G_r points down), acceleration-positive Android +up.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass.errors import InputError
from ecompass.geomag import coordinate  # a finite number in [lo, hi], or InputError


def expected_heading_rms_deg(
    accel_noise_g: float,
    mag_noise_ut: float,
    *,
    field_ut: float,
    inclination_deg: float,
    axis_elevation_deg: float = 0.0,
    heading_deg: float | None = None,
) -> float:
    """RMS heading error (deg) from white sensor noise alone, to first order.

    ``heading_deg`` None averages over headings; ``axis_elevation_deg`` is the
    heading axis' elevation (NED pitch). Refuses |elevation| >= 89 deg and
    |inclination| >= 89 deg, where the first order breaks down.
    """
    vals = {
        name: coordinate(v, lo, hi, name, "")
        for name, v, lo, hi in (
            ("accel_noise_g", accel_noise_g, 0.0, 1e6),
            ("mag_noise_ut", mag_noise_ut, 0.0, 1e6),
            ("field_ut", field_ut, 1e-9, 1e6),
            ("inclination_deg", inclination_deg, -89.0, 89.0),
            ("axis_elevation_deg", axis_elevation_deg, -89.0, 89.0),
        )
    }
    d = math.radians(vals["inclination_deg"])
    t = math.tan(math.radians(vals["axis_elevation_deg"]))
    mag = (vals["mag_noise_ut"] / (vals["field_ut"] * math.cos(d))) ** 2
    if heading_deg is None:
        acc = math.tan(d) ** 2 + t**2
    else:
        p = math.radians(float(heading_deg))
        acc = (math.tan(d) + t * math.cos(p)) ** 2 + (t * math.sin(p)) ** 2
    return math.degrees(math.sqrt(mag + vals["accel_noise_g"] ** 2 * acc))


# frame: (body axis, its azimuth minus the heading (deg), sign of the
# accelerometer's reading of the up direction)
_AXES = {"ned": (0, 0.0, -1.0), "win8": (1, 0.0, -1.0), "android": (0, 90.0, 1.0)}


def heading_axis(
    frame: str, accel_g: ArrayLike, heading_deg: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(elevation_deg, azimuth_deg) of the frame's heading axis for readings
    accel_g (n, 3) (noise-free, any scale) at headings heading_deg (n,)."""
    if frame not in _AXES:
        raise InputError(f"frame: unknown frame {frame!r}")
    axis, offset, up_sign = _AXES[frame]
    a = np.asarray(accel_g, np.float64)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    up = up_sign * a[:, axis]
    azimuth = np.asarray(heading_deg, np.float64) + offset
    if frame == "win8":  # upside down the heading follows -y
        flip = a[:, 2] > 0  # Windows 8 reads -1 g on z face up
        up = np.where(flip, -up, up)
    return np.degrees(np.arcsin(np.clip(up, -1, 1))), azimuth % 360.0


def expected_per_sample_deg(
    frame: str,
    accel_g: ArrayLike,
    heading_deg: ArrayLike,
    accel_noise_g: float,
    mag_noise_ut: float,
    *,
    field_ut: float,
    inclination_deg: float,
) -> NDArray[np.float64]:
    """The first-order heading RMS (deg) at each sample of a simulation in
    ``frame`` (its noise-free accelerometer readings and headings)."""
    elev, az = heading_axis(frame, accel_g, heading_deg)
    return np.array(
        [
            expected_heading_rms_deg(
                accel_noise_g,
                mag_noise_ut,
                field_ut=field_ut,
                inclination_deg=inclination_deg,
                axis_elevation_deg=float(np.clip(e, -89, 89)),
                heading_deg=float(h),
            )
            for e, h in zip(elev, az, strict=True)
        ]
    )
