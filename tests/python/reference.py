"""Independent float64 reference for the tests: rotations composed from the
passive elementary rotations of Table 1, never from the code under test."""

import numpy as np

G_SIGN = {"ned": 1.0, "android": 1.0, "win8": -1.0}


def _elem(axis: int, deg: np.ndarray) -> np.ndarray:
    """Passive rotations about x (0), y (1) or z (2), shape (n, 3, 3)."""
    a = np.radians(np.asarray(deg, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    r = np.zeros(a.shape + (3, 3))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    r[..., axis, axis] = 1.0
    r[..., i, i] = c
    r[..., j, j] = c
    r[..., i, j] = s
    r[..., j, i] = -s
    return r


def rotation(frame: str, roll, pitch, yaw) -> np.ndarray:
    """R mapping earth-frame vectors into the device frame, (n, 3, 3)."""
    if frame == "ned":
        return _elem(0, roll) @ _elem(1, pitch) @ _elem(2, yaw)
    if frame == "android":  # anticlockwise: transposed elementary rotations
        return (
            _elem(0, -np.asarray(pitch)) @ _elem(1, -np.asarray(roll)) @ _elem(2, -np.asarray(yaw))
        )
    if frame == "win8":
        return _elem(1, roll) @ _elem(0, pitch) @ _elem(2, yaw)
    raise ValueError(frame)


def field_ref(frame: str, b_ut: float, incl_deg: float) -> np.ndarray:
    d = np.radians(incl_deg)
    if frame == "ned":
        return b_ut * np.array([np.cos(d), 0.0, np.sin(d)])
    return b_ut * np.array([0.0, np.cos(d), -np.sin(d)])


def readings(frame, roll, pitch, yaw, b_ut=50.0, incl_deg=50.0, w=None, v=(0, 0, 0)):
    """(accel_g, mag_ut) of eq. 10-25 in float64."""
    r = rotation(frame, roll, pitch, yaw)
    accel = r[..., :, 2] * G_SIGN[frame]
    bc = r @ field_ref(frame, b_ut, incl_deg)
    w = np.eye(3) if w is None else np.asarray(w, dtype=np.float64).reshape(3, 3)
    return accel, bc @ w.T + np.asarray(v, dtype=np.float64)
