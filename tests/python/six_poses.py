"""Simulated readings of a board in the six HAL poses (note 4.2-4.3) and
the tilted pose, for the tests of hal solve, its live session and the log
readers. Angles come from the device axes in earth coordinates (SciPy's
rotations), independently of the code under test."""

import numpy as np
from scipy.spatial.transform import Rotation

import ecompass
from ecompass import hal

# Earth axes (in each frame's earth coordinates): north and down.
NORTH = {"ned": [1, 0, 0], "android": [0, 1, 0], "win8": [0, 1, 0]}
DOWN = {"ned": [0, 0, 1], "android": [0, 0, -1], "win8": [0, 0, -1]}


def pose_angles(frame, pose):
    """Euler angles of a pose: product axis a down (or up) and a second axis
    north (note 4.2-4.3: a pose and its opposite differ by a 180 deg turn
    about the north axis), from the device axes in earth coordinates."""
    a = "xyz".index(pose[0])
    b = 1 if a == 0 else 0  # x poses keep y north, y and z poses keep x north
    axes = np.zeros((3, 3))
    axes[a] = np.array(DOWN[frame]) * (1 if pose.endswith("down") else -1)
    axes[b] = NORTH[frame]
    c = 3 - a - b
    axes[c] = np.cross(axes[(c + 1) % 3], axes[(c + 2) % 3])  # right-handed
    return axes_angles(frame, axes)


def tilt_angles(frame):
    """Euler angles of the tilted pose: product x and z both 45 deg below
    horizontal, y pointing south (right-handed: x = (E + D)/sqrt 2, z = (D - E)/sqrt 2)."""
    down, north = np.array(DOWN[frame], float), np.array(NORTH[frame], float)
    east = np.cross(down, north)
    axes = np.array([(east + down) / np.sqrt(2), -north, (down - east) / np.sqrt(2)])
    return axes_angles(frame, axes)


def axes_angles(frame, axes):
    """The frame's (roll, pitch, yaw) of a device whose axes (rows) are
    given in earth coordinates."""
    r = axes  # rows: device axes in earth coordinates -> R earth->device
    seq, order, signs = {
        "ned": ("ZYX", (2, 1, 0), (1, 1, 1)),
        "android": ("ZYX", (2, 0, 1), (-1, -1, -1)),
        "win8": ("ZXY", (2, 1, 0), (1, 1, 1)),
    }[frame]
    with _quiet():
        e = Rotation.from_matrix(r.T).as_euler(seq, degrees=True)
    yaw, mid, outer = e * signs
    if frame == "android":
        return mid, outer, yaw  # roll is the middle (about y), pitch the outer
    return outer, mid, yaw


class _quiet:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore")

    def __exit__(self, *exc):
        self._w.__exit__(*exc)


def pose_readings(frame, accel_map, mag_map, incl, seed, tilt=False):
    """{pose: raw counts (accel, mag)} of the six poses (and "tilt": the
    tilted pose, when ``tilt``) of a board with these mappings."""
    names = list(hal.POSES) + (["tilt"] if tilt else [])
    angles = np.array([tilt_angles(frame) if p == "tilt" else pose_angles(frame, p) for p in names])
    sim = ecompass.simulate(
        frame,
        roll_deg=angles[:, 0],
        pitch_deg=angles[:, 1],
        yaw_deg=angles[:, 2],
        inclination_deg=incl,
        hard_iron_ut=(300, -250, 180),
        accel_noise_g=0.01,
        mag_noise_ut=0.5,
        seed=seed,
        accel_hal=accel_map,
        mag_hal=mag_map,
    )
    return {p: np.r_[sim.accel_counts[i], sim.mag_counts[i]] for i, p in enumerate(names)}
