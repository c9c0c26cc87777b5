"""The core's trajectories (ecompass.motion through ec_motion_trajectory)
against the independent float64 reference tests/vectors/gen_motion.py:
every sample's rotation and body rate, every kind, two seeds."""

import pathlib
import sys

import numpy as np
import pytest

from ecompass import motion

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "vectors"))
from gen_motion import Motion, rates_dps  # noqa: E402


@pytest.mark.parametrize("seed", [1, 7])
@pytest.mark.parametrize("kind", motion.KINDS)
def test_core_trajectory_matches_the_reference(kind, seed):
    odr, duration, hold = 25.0, 40.0, 2.5
    tr = motion.trajectory(
        kind, duration_s=duration, odr_hz=odr, seed=seed, frame="android", hold_s=hold
    )
    ref = Motion(kind, len(tr), odr, hold, seed, frame="android").rotations()
    # float32 evaluation of the same definition: entries within 2e-5
    assert np.max(np.abs(tr.rotation - np.array(ref))) < 2e-5
    # rates (deg/s) from float32 steps: within 0.01 deg/s
    assert np.max(np.abs(tr.rate_dps - np.array(rates_dps(ref, odr)))) < 0.01
