"""Disturbances on the command line: simulate
--linear-accel, --mag-transient and --hard-iron-step add what
docs/simulation.md defines and flag it per sample in a 'disturbed' column.
Expected values follow from the definitions (a rotation keeps lengths; the
hard-iron step is in the device frame), not from the code under test."""

import numpy as np
import pytest
from cli_run import assert_refused, run

BASE = [
    "simulate",
    "--frame",
    "ned",
    "--motion",
    "handheld",
    "--duration-s",
    "30",
    "--odr-hz",
    "20",
    "--seed",
    "5",
]


def _csv(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def _xyz(d, sensor, unit):
    return np.stack([d[f"{sensor}_{a}_{unit}"] for a in "xyz"], axis=1).astype(float)


def test_cli_disturbances_add_their_definition_and_are_flagged(capsys, tmp_path):
    plain, dist = tmp_path / "p.csv", tmp_path / "d.csv"
    assert run([*BASE, "-o", plain], capsys)[0] == 0
    code, _, err = run(
        [
            *BASE,
            "--linear-accel",
            "4,2,0.3,-0.4,0",
            "--linear-accel",
            "20,0.5,0,0,0.2",
            "--mag-transient",
            "10,4,0,20,0",
            "--hard-iron-step",
            "25,5,-3,1",
            "-o",
            dist,
        ],
        capsys,
    )
    assert code == 0, err
    p, d = _csv(plain), _csv(dist)
    assert "disturbed" in d.dtype.names and "disturbed" not in p.dtype.names
    t = d["t_s"]
    assert np.array_equal(t, p["t_s"]) and np.array_equal(d["heading_deg"], p["heading_deg"])
    lin1, lin2 = (t >= 4) & (t <= 6), (t >= 20) & (t <= 20.5)
    prof = np.where((t >= 10) & (t <= 14), 0.5 - 0.5 * np.cos(2 * np.pi * (t - 10) / 4), 0.0)
    step = t >= 25
    # the accelerometer: |R v| = |v| inside each window, nothing outside
    da = np.linalg.norm(_xyz(d, "accel", "g") - _xyz(p, "accel", "g"), axis=1)
    assert np.allclose(da[lin1], 0.5, atol=1e-5) and np.allclose(da[lin2], 0.2, atol=1e-5)
    assert np.all(da[~(lin1 | lin2)] < 1e-6)
    # the magnetometer: the step as given (device frame), then a transient of length prof |v|
    dm = (
        _xyz(d, "mag", "ut") - _xyz(p, "mag", "ut") - np.where(step[:, None], [5.0, -3.0, 1.0], 0.0)
    )
    assert np.allclose(np.linalg.norm(dm, axis=1), 20.0 * prof, atol=1e-4)
    want = (lin1 | lin2) * 1 + (prof > 0) * 2 + step * 4
    assert np.array_equal(d["disturbed"].astype(int), want)
    # the counts follow the disturbed readings (10 counts/uT)
    assert np.array_equal(_xyz(d, "mag", "counts"), np.rint(_xyz(d, "mag", "ut") * 10))


def test_cli_disturbed_file_is_read_by_the_other_commands(capsys, tmp_path):
    path = tmp_path / "d.csv"
    assert run([*BASE, "--mag-transient", "10,4,0,20,0", "-o", path], capsys)[0] == 0
    code, out, err = run(["heading", "--frame", "ned", path], capsys)
    assert code == 0 and out.count("\n") == 30 * 20 + 2, err


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--linear-accel", "-1,2,0,0,0"], "--linear-accel -1,2,0,0,0: start_s"),
        (["--linear-accel", "1,-2,0,0,0"], "duration_s"),
        (["--linear-accel", "1,2,0,0"], "5 comma-separated"),
        (["--hard-iron-step", "1,nan,0,0"], "--hard-iron-step"),
        (["--mag-transient", "1,1,0,0,1e5"], "--mag-transient 1,1,0,0,100000: vector"),
        (["--mag-transient", "1,1,0,x,0"], "--mag-transient"),
    ],
)
def test_cli_refuses_bad_disturbances(extra, fragment, capsys, tmp_path):
    out = tmp_path / "o.csv"
    assert_refused(run([*BASE, *extra, "-o", out], capsys), fragment)
    assert not out.exists()


def test_cli_disturbances_need_motion(capsys, tmp_path):
    out = tmp_path / "o.csv"
    assert_refused(
        run(
            ["simulate", "--frame", "ned", "--n", "10", "--linear-accel", "1,2,0,0,0", "-o", out],
            capsys,
        ),
        "--motion",
    )
    assert not out.exists()
