"""The recorded logs of tests/data/real, shared by the tests that read them."""

import pathlib

import numpy as np

REAL = pathlib.Path(__file__).resolve().parents[1] / "data" / "real"
CK = REAL / "ck-explorer_acc_mag_log.csv"
BAZHIN = REAL / "bazhin_mag_out.txt"


def ck_rows():
    """(accel g, mag uT) of every row of the ck-explorer log."""
    d = np.loadtxt(CK, delimiter=",", skiprows=1)
    return d[:, :3], d[:, 3:] * 100.0  # g, gauss to uT


#: Two stretches of the ck-explorer log: its first 1750 rows turn the board
#: flat about the vertical (|a_z| > 0.93 |a| throughout); rows 1300-1399 hold
#: it almost still (accelerometer std 0.03 g). The whole log, a full sphere,
#: has an accepted calibration that shows neither stretch is calibrated.
CK_FLAT_PAN, CK_REST = slice(0, 1750), slice(1300, 1400)
