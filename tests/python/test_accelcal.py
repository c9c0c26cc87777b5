"""Accelerometer calibration: the C core's
ec_accelcal through ecompass.calibrate_accel and the CLI, and what it
changes for the aided fit and the heading. Truths come from the simulation."""

import json
from pathlib import Path

import numpy as np
import pytest
from calib_peers import orientations, random_distortion
from scipy.spatial.transform import Rotation

import ecompass
from ecompass import _core
from ecompass.cli import main
from ecompass.errors import InputError

ROOT = Path(__file__).resolve().parents[2]


def _board(rng):
    """A board's accelerometer errors: r = A g + b, offset 0.03 g, scale
    +-3 %, symmetric cross-axis 1 %."""
    a = np.eye(3) + np.diag(rng.choice([-1.0, 1.0], 3) * 0.03)
    off = np.triu(rng.choice([-1.0, 1.0], (3, 3)) * 0.01, 1)
    return a + off + off.T, rng.choice([-1.0, 1.0], 3) * 0.03


def _six_poses(a, b, counts_per_g=1.0):
    poses = {}
    for k, axis in enumerate("xyz"):
        e = np.zeros(3)
        e[k] = 1.0
        poses[f"{axis}_down"] = (a @ e + b) * counts_per_g  # gravity-positive: +1 g down
        poses[f"{axis}_up"] = (-a @ e + b) * counts_per_g
    return poses


def test_accelerometer_errors_are_recovered_to_a_tenth():
    rng = np.random.default_rng(1)
    for seed in range(4):
        a, b = _board(rng)
        # a static session: 1000 poses (20 s at 50 Hz), 0.005 g of noise
        sim = ecompass.simulate(
            "ned", n=1000, seed=seed, orientations="uniform", accel_noise_g=0.005
        )
        cal = ecompass.calibrate_accel(sim.accel_g.astype(float) @ a.T + b)
        assert cal.accepted and cal.model == 10, cal.reasons
        ka = cal.gain @ a  # the identity when K undoes A
        assert np.max(np.abs(cal.offset_g - b)) <= 0.003
        assert np.max(np.abs(np.diag(ka) - 1)) <= 0.003
        assert np.max(np.abs(ka - np.diag(np.diag(ka)))) <= 0.001
        # model 7 leaves the cross-axis in
        seven = ecompass.calibrate_accel(sim.accel_g.astype(float) @ a.T + b, model=7)
        assert np.max(np.abs(seven.gain @ a - np.eye(3))) > 0.005


def test_six_poses_give_offset_and_scale(tmp_path, capsys):
    a, b = np.diag([1.03, 0.97, 1.02]), np.array([0.03, -0.03, 0.03])
    cal = ecompass.calibrate_accel(poses=_six_poses(a, b))
    assert cal.model == 6 and cal.accepted
    np.testing.assert_allclose(cal.offset_g, b, atol=1e-6)
    np.testing.assert_allclose(np.diag(cal.gain), 1 / np.diag(a), rtol=1e-5)
    # the file 'hal solve' reads, in counts
    lines = ["pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"]
    for pose, r in _six_poses(a, b, 4096.0).items():
        lines += [f"{pose},{r[0]:.3f},{r[1]:.3f},{r[2]:.3f},10,20,30"] * 2
    path = tmp_path / "poses.csv"
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "acc.json"
    assert main(["calibrate", "--sensor", "accel", str(path), "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["sensor"] == "accel" and data["model"] == 6
    np.testing.assert_allclose(data["offset_g"], b, atol=1e-5)
    capsys.readouterr()


def test_calibrated_accelerometer_recovers_the_mounting_rotation():
    """A hand-held log (tilt <= 75 deg) of a board with accelerometer errors
    and the magnetometer mounted 3 deg off: the fitted rotation absorbs the
    accelerometer's errors (> 1 deg off) unless the accelerometer is
    calibrated first (within 0.3 deg), from a static session or six poses."""
    rng = np.random.default_rng(7)
    for seed in range(3):
        v, w = random_distortion(rng, 200.0)
        m = Rotation.from_rotvec(rng.normal(size=3) / np.sqrt(3) * np.radians(3.0)).as_matrix()
        r, p, y = orientations("handheld", 400, rng, "ned")
        sim = ecompass.simulate(
            "ned",
            roll_deg=r,
            pitch_deg=p,
            yaw_deg=y,
            seed=seed,
            mag_noise_ut=0.3,
            accel_noise_g=0.005,
        )
        raw = (sim.mag_ut.astype(float) @ m) @ w.T + v
        a, b = _board(rng)
        acc = sim.accel_g.astype(float) @ a.T + b
        session = ecompass.simulate(
            "ned", n=300, seed=100 + seed, orientations="uniform", accel_noise_g=0.005
        )
        from_session = ecompass.calibrate_accel(session.accel_g.astype(float) @ a.T + b)
        from_poses = ecompass.calibrate_accel(poses=_six_poses(a, b))
        assert from_session.accepted and from_poses.accepted

        def rotation_error(raw=raw, acc=acc, m=m, **kw):
            cal = ecompass.calibrate(raw, accel=acc, model=10, fit_rotation=True, **kw)
            return np.degrees(
                np.linalg.norm(Rotation.from_matrix(cal.accel_to_mag_rotation @ m.T).as_rotvec())
            )

        assert rotation_error() > 1.0
        assert rotation_error(accel_calibration=from_session) <= 0.3
        assert rotation_error(accel_calibration=from_poses) <= 0.3


def test_heading_takes_the_accelerometer_calibration(tmp_path, capsys):
    rng = np.random.default_rng(3)
    a, b = _board(rng)
    test = ecompass.simulate("ned", n=500, seed=4, orientations="uniform")
    keep = np.abs(test.pitch_deg) < 80
    acc = test.accel_g.astype(float) @ a.T + b
    session = ecompass.simulate("ned", n=300, seed=5, orientations="uniform", accel_noise_g=0.005)
    acal = ecompass.calibrate_accel(session.accel_g.astype(float) @ a.T + b)

    def rms(att):
        d = (att.heading_deg - test.heading_deg + 180) % 360 - 180
        return np.sqrt(np.mean(d[keep] ** 2))

    without = rms(ecompass.attitude("ned", acc, test.mag_ut))
    with_cal = rms(ecompass.attitude("ned", acc, test.mag_ut, accel_calibration=acal))
    assert with_cal < 0.2 * without and with_cal < 0.3
    # the CLI: calibrate --sensor accel, then heading --accel-calibration
    session_csv, log_csv, acc_json = tmp_path / "s.csv", tmp_path / "log.csv", tmp_path / "acc.json"
    cols = "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut"
    np.savetxt(
        session_csv,
        np.column_stack([session.accel_g.astype(float) @ a.T + b, session.mag_ut]),
        delimiter=",",
        header=cols,
        comments="",
        fmt="%.9g",
    )
    np.savetxt(
        log_csv,
        np.column_stack([acc, test.mag_ut]),
        delimiter=",",
        header=cols,
        comments="",
        fmt="%.9g",
    )
    assert (
        main(
            [
                "calibrate",
                "--sensor",
                "accel",
                "--static-window",
                "0",
                str(session_csv),
                "-o",
                str(acc_json),
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert (
        main(["heading", "--frame", "ned", "--accel-calibration", str(acc_json), str(log_csv)]) == 0
    )
    rows = [line.split(",") for line in capsys.readouterr().out.splitlines()[1:]]
    heading = np.array([float(r[3]) for r in rows])
    d = (heading - test.heading_deg + 180) % 360 - 180
    assert np.sqrt(np.mean(d[keep] ** 2)) < 0.3


def test_a_failed_accelerometer_fit_writes_nothing(tmp_path, capsys):
    flat = np.column_stack(
        [np.cos(np.linspace(0, 6, 300)), np.sin(np.linspace(0, 6, 300)), np.zeros(300)]
    )
    cal = ecompass.calibrate_accel(flat, static_window=0)
    assert not cal.accepted and "fit_failed" in cal.reasons and not cal.usable
    json.loads(cal.to_json(), parse_constant=lambda t: pytest.fail(f"non-standard {t}"))
    path = tmp_path / "flat.csv"
    np.savetxt(path, flat, delimiter=",", header="accel_x_g,accel_y_g,accel_z_g", comments="")
    out = tmp_path / "acc.json"
    assert (
        main(["calibrate", "--sensor", "accel", "--static-window", "0", str(path), "-o", str(out)])
        == 1
    )
    assert not out.exists() and "no accelerometer calibration written" in capsys.readouterr().err
    with pytest.raises(ecompass.InputError):
        cal.save(out)
    with pytest.raises(ecompass.InputError):
        ecompass.calibrate_accel(flat, poses=_six_poses(np.eye(3), np.zeros(3)))


# --- exports: each file read back by the test's own parser

import re  # noqa: E402

import c_header  # noqa: E402

COLS = "accel_x_g,accel_y_g,accel_z_g"


def _session_csv(tmp_path, a, b, n=600, seed=11, tilt_deg=None):
    """A static session of the board r = A g + b (0.002 g noise), as a CSV;
    ``tilt_deg`` keeps the orientations within that tilt (a cap)."""
    if tilt_deg is None:
        sim = ecompass.simulate("ned", n=n, seed=seed, orientations="uniform", accel_noise_g=0.002)
    else:
        rng = np.random.default_rng(seed)
        sim = ecompass.simulate(
            "ned",
            roll_deg=rng.uniform(-tilt_deg, tilt_deg, n),
            pitch_deg=rng.uniform(-tilt_deg, tilt_deg, n),
            yaw_deg=rng.uniform(-180, 180, n),
            seed=seed,
            accel_noise_g=0.002,
        )
    path = tmp_path / "session.csv"
    np.savetxt(
        path,
        sim.accel_g.astype(float) @ a.T + b,
        delimiter=",",
        header=COLS,
        comments="",
        fmt="%.9g",
    )
    return path


def _run(args, capsys):
    code = main(args)
    return code, capsys.readouterr().err


def _c_values(header, tmp_path):
    """Compile a program that includes the exported header and prints every
    number the compiler read from it: the C compiler is the parser."""
    lines = c_header.printed(
        header,
        (
            '  printf("%d %u %u\\n", (int)EC_ACCEL_CAL.model, (unsigned)EC_ACCEL_CAL.n_samples,'
            " (unsigned)EC_ACCEL_CAL.reasons);\n"
            '  printf("%.9g %.9g %.9g\\n", EC_ACCEL_CAL.offset.x, EC_ACCEL_CAL.offset.y,'
            " EC_ACCEL_CAL.offset.z);\n"
            "  for (i = 0; i < 3; i++) for (j = 0; j < 3; j++)"
            ' printf("%.9g ", EC_ACCEL_CAL.gain.m[i][j]);\n'
            '  printf("\\n");\n'
            '  for (i = 0; i < 3; i++) printf("%.9g ", EC_ACCEL_OFFSET_G[i]);\n  printf("\\n");\n'
            "  for (i = 0; i < 3; i++) for (j = 0; j < 3; j++)"
            ' printf("%.9g ", EC_ACCEL_GAIN[i][j]);\n'
            '  printf("\\n");'
        ),
        tmp_path,
    )
    model, n, reasons = (int(x) for x in lines[0].split())
    nums = [np.array([float(x) for x in ln.split()]) for ln in lines[1:]]
    return model, n, reasons, nums[0], nums[1].reshape(3, 3), nums[2], nums[3].reshape(3, 3)


def _board_truth():
    a = np.array([[1.03, 0.01, 0.0], [0.01, 0.97, -0.01], [0.0, -0.01, 1.02]])
    return a, np.array([0.03, -0.03, 0.02])


@pytest.mark.needs_cc
def test_accel_c_header_compiles_and_holds_the_calibration(tmp_path, capsys):
    a, b = _board_truth()
    log = _session_csv(tmp_path, a, b)
    out_json, out_h = tmp_path / "acc.json", tmp_path / "acc.h"
    assert (
        _run(
            [
                "calibrate",
                "--sensor",
                "accel",
                "--static-window",
                "0",
                str(log),
                "-o",
                str(out_json),
            ],
            capsys,
        )[0]
        == 0
    )
    assert (
        _run(
            [
                "calibrate",
                "--sensor",
                "accel",
                "--static-window",
                "0",
                "--format",
                "c",
                str(log),
                "-o",
                str(out_h),
            ],
            capsys,
        )[0]
        == 0
    )
    model, n, reasons, off, gain, off_arr, gain_arr = _c_values(out_h, tmp_path)
    ref = json.loads(out_json.read_text())
    assert model == ref["model"] == 10 and n == ref["n_samples"] and reasons == 0
    f32 = np.float32
    assert np.array_equal(f32(off), f32(ref["offset_g"])) and np.array_equal(off_arr, off)
    assert np.array_equal(f32(gain), f32(ref["gain"])) and np.array_equal(gain_arr, gain)
    # against the board itself: K undoes A, b is its offset (0.002 g noise)
    assert np.max(np.abs(off - b)) < 0.003 and np.max(np.abs(gain @ a - np.eye(3))) < 0.003


def test_accel_fusion_export_applies_as_fusion_does(tmp_path, capsys):
    a, b = _board_truth()
    log = _session_csv(tmp_path, a, b)
    out = tmp_path / "acc_fusion.h"
    assert (
        _run(
            [
                "calibrate",
                "--sensor",
                "accel",
                "--static-window",
                "0",
                "--format",
                "fusion",
                str(log),
                "-o",
                str(out),
            ],
            capsys,
        )[0]
        == 0
    )
    text = out.read_text()

    def initialiser(name):
        body = re.search(rf"\b{name}\s*=\s*\{{([^}}]*)\}}", text).group(1)
        return np.array([float(x.strip().rstrip("f")) for x in body.split(",")])

    m = initialiser("accelerometerMisalignment").reshape(3, 3)
    s, o = initialiser("accelerometerSensitivity"), initialiser("accelerometerOffset")
    # FusionCalibrationInertial: M (s o (r - o)), on readings of the board at rest
    g = np.array([[0, 0, 1], [1, 0, 0], [0, -1, 0], [0.6, 0.0, 0.8]], float)
    calibrated = ((g @ a.T + b) - o) * s @ m.T
    np.testing.assert_allclose(calibrated, g, atol=0.003)


def test_accel_ardupilot_export_per_axis_and_cross_axis_refused(tmp_path, capsys):
    a, b = np.diag([1.03, 0.97, 1.02]), np.array([0.03, -0.03, 0.02])
    log = _session_csv(tmp_path, a, b)
    out = tmp_path / "acc.parm"
    assert (
        _run(
            [
                "calibrate",
                "--sensor",
                "accel",
                "--static-window",
                "0",
                "--model",
                "7",
                "--format",
                "ardupilot",
                str(log),
                "-o",
                str(out),
            ],
            capsys,
        )[0]
        == 0
    )
    params = dict(
        line.split() for line in out.read_text().splitlines() if line and not line.startswith("#")
    )
    assert set(params) == {f"INS_ACC{k}_{a}" for k in ("OFFS", "SCAL") for a in "XYZ"}
    offs = np.array([float(params[f"INS_ACCOFFS_{a}"]) for a in "XYZ"])
    scal = np.array([float(params[f"INS_ACCSCAL_{a}"]) for a in "XYZ"])
    # ArduPilot: (r - INS_ACCOFFS) * INS_ACCSCAL in m/s^2 (9.80665 per g)
    np.testing.assert_allclose(offs / 9.80665, b, atol=0.003)
    np.testing.assert_allclose(scal, 1 / np.diag(a), atol=0.003)
    # six poses (model 6): offset and scale exact, the natural ArduPilot calibration
    poses = tmp_path / "poses.csv"
    poses.write_text(
        "pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z\n"
        + "".join(
            f"{p},{r[0]:.4f},{r[1]:.4f},{r[2]:.4f},10,20,30\n"
            for p, r in _six_poses(a, b, 4096.0).items()
        )
    )
    out6 = tmp_path / "acc6.parm"
    assert (
        _run(
            [
                "calibrate",
                "--sensor",
                "accel",
                "--format",
                "ardupilot",
                str(poses),
                "-o",
                str(out6),
            ],
            capsys,
        )[0]
        == 0
    )
    p6 = {
        k: float(v)
        for k, v in (
            line.split()
            for line in out6.read_text().splitlines()
            if line and not line.startswith("#")
        )
    }
    np.testing.assert_allclose([p6[f"INS_ACCOFFS_{a}"] for a in "XYZ"], 9.80665 * b, atol=1e-4)
    np.testing.assert_allclose([p6[f"INS_ACCSCAL_{a}"] for a in "XYZ"], 1 / np.diag(a), rtol=1e-5)
    # model 10 has cross-axis terms ArduPilot has no parameter for: refused, nothing written
    out10 = tmp_path / "acc10.parm"
    code, err = _run(
        [
            "calibrate",
            "--sensor",
            "accel",
            "--static-window",
            "0",
            "--model",
            "10",
            "--format",
            "ardupilot",
            str(log),
            "-o",
            str(out10),
        ],
        capsys,
    )
    assert code == 2 and not out10.exists()
    assert len(err.strip().splitlines()) == 1 and "ardupilot" in err and "cross-axis" in err


def test_accel_matlab_export_refused_naming_the_format(tmp_path, capsys):
    a, b = _board_truth()
    log = _session_csv(tmp_path, a, b)
    out = tmp_path / "acc.m"
    code, err = _run(
        ["calibrate", "--sensor", "accel", "--format", "matlab", str(log), "-o", str(out)], capsys
    )
    assert code == 2 and not out.exists()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--format matlab" in lines[0] and "magnetometer" in lines[0]


@pytest.mark.needs_cc
def test_unaccepted_accel_export_refused_without_force_marked_with_it(tmp_path, capsys):
    a, b = _board_truth()
    log = _session_csv(tmp_path, a, b, tilt_deg=30.0)  # a cap: too little coverage
    out = tmp_path / "acc.h"
    code, err = _run(
        [
            "calibrate",
            "--sensor",
            "accel",
            "--static-window",
            "0",
            "--format",
            "c",
            str(log),
            "-o",
            str(out),
        ],
        capsys,
    )
    assert code == 1 and not out.exists() and "--force" in err, err
    for fmt in ("c", "fusion"):
        path = tmp_path / f"acc.{fmt}"
        assert (
            _run(
                [
                    "calibrate",
                    "--sensor",
                    "accel",
                    "--static-window",
                    "0",
                    "--format",
                    fmt,
                    "--force",
                    str(log),
                    "-o",
                    str(path),
                ],
                capsys,
            )[0]
            == 1
        )
        first = path.read_text().splitlines()[0]
        assert "NOT ACCEPTED" in first and "insufficient_coverage" in first
    # the header still compiles; its reasons field carries the coverage bit
    reasons = _c_values(tmp_path / "acc.c", tmp_path)[2]
    assert reasons & (1 << 1)  # EC_ACCELCAL_LOW_COVERAGE in accelcal.h


@pytest.mark.parametrize("model, poses", [("4", False), ("eye", False), ("10", True)])
def test_accel_model_option_refuses_what_it_cannot_fit(tmp_path, capsys, model, poses):
    """--model reaches the accelerometer fit (it was ignored): 4 is no
    accelerometer model, and six poses give model 6 only."""
    a, b = _board_truth()
    if poses:
        path = tmp_path / "poses.csv"
        rows = [
            f"{p},{r[0]:.4f},{r[1]:.4f},{r[2]:.4f},10,20,30"
            for p, r in _six_poses(a, b, 4096.0).items()
        ]
        path.write_text("pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z\n" + "\n".join(rows) + "\n")
    else:
        path = _session_csv(tmp_path, a, b)
    out = tmp_path / "acc.json"
    code, err = _run(
        ["calibrate", "--sensor", "accel", "--model", model, str(path), "-o", str(out)], capsys
    )
    assert code == 2 and not out.exists()
    assert len(err.strip().splitlines()) == 1 and f"--model {model}" in err, err


def test_accel_model_7_leaves_the_cross_axis_out(tmp_path, capsys):
    a, b = _board_truth()
    log = _session_csv(tmp_path, a, b)
    out = tmp_path / "acc.json"
    assert _run(
        [
            "calibrate",
            "--sensor",
            "accel",
            "--static-window",
            "0",
            "--model",
            "diag",
            str(log),
            "-o",
            str(out),
        ],
        capsys,
    )[0] in (0, 1)
    gain = np.array(json.loads(out.read_text())["gain"])
    assert json.loads(out.read_text())["model"] == 7
    assert np.all(gain[~np.eye(3, dtype=bool)] == 0)  # per-axis scale only


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(counts_per_g="x"), "counts_per_g"),  # was a TypeError from np.isfinite
        (dict(counts_per_g=[1.0, 2.0]), "counts_per_g"),
        (dict(counts_per_g=0.0), "counts_per_g"),
        (dict(accel=np.ones((40, 3)) * 1j), "complex"),
        (dict(accel=[["a", "b", "c"]] * 40), "accel"),
        (dict(accel=np.ones((40, 4))), "shape"),
    ],
)
def test_calibrate_accel_refuses_bad_arguments_by_name(kwargs, words):
    """The accelerometer calibration reads its arrays with the
    magnetometer's reader (magcal.sensor_array): every refusal an
    InputError naming the argument."""
    args = dict(accel=np.ones((40, 3)))
    args.update(kwargs)
    accel = args.pop("accel")
    with pytest.raises(InputError, match=words):
        ecompass.calibrate_accel(accel, **args)


def _regions(v):
    """The regions of 100 equal-area ones (10 bands of equal height in z, 10
    sectors of 36 deg) that the directions of the rows of v reach."""
    u = np.asarray(v, np.float64) / np.linalg.norm(v, axis=1, keepdims=True)
    band = np.clip(np.floor((u[:, 2] + 1.0) * 5.0), 0, 9).astype(int)
    sector = np.clip(
        np.floor((np.degrees(np.arctan2(u[:, 1], u[:, 0])) + 180.0) / 36.0), 0, 9
    ).astype(int)
    return len(set((10 * band + sector).tolist()))


def test_coverage_counts_the_gravity_directions_as_measured():
    # A board that never moves, every row static: its readings reach one or
    # two regions, whatever a fit to its noise makes of them.
    n = 400
    sim = ecompass.simulate(
        "ned",
        roll_deg=np.full(n, 20.0),
        pitch_deg=np.full(n, 10.0),
        yaw_deg=np.zeros(n),
        accel_noise_g=0.002,
        seed=4,
    )
    cal = ecompass.calibrate_accel(sim.accel_g, static_window=0)
    assert cal.n_samples == n and not cal.accepted
    assert cal.coverage_pct == _regions(sim.accel_g) <= 2
    assert "insufficient_coverage" in cal.reasons


def test_coverage_of_a_flat_turn_is_its_few_gravity_directions():
    from real_logs import CK_FLAT_PAN, ck_rows

    acc, _ = ck_rows()
    pan = acc[CK_FLAT_PAN]
    cal = ecompass.calibrate_accel(pan)
    assert _regions(pan) <= 10  # every row of the turn: flat, a_z < -0.93 |a|
    assert cal.coverage_pct <= _regions(pan) and "insufficient_coverage" in cal.reasons


def test_magnetometer_coverage_counts_the_field_directions_about_the_hard_iron():
    # A flat turn: the field's directions form one cone, 20 regions. A
    # diagonal soft-iron fit to them stretches the corrected directions
    # over much of the sphere; the coverage is of what was measured.
    rng = np.random.default_rng(1)
    n = 400
    hard = np.array([40.0, -25.0, 60.0])
    sim = ecompass.simulate(
        "ned",
        roll_deg=rng.normal(0, 3, n),
        pitch_deg=rng.normal(0, 3, n),
        yaw_deg=np.linspace(0, 720, n),
        hard_iron_ut=tuple(hard),
        soft_iron=(1.1, 0.05, 0, 0.05, 0.9, 0, 0, 0, 1),
        mag_noise_ut=0.3,
        seed=3,
    )
    truth = _regions(sim.mag_ut - hard)
    assert truth <= 25
    for model in (4, 7, 10):
        cal = ecompass.calibrate(sim.mag_ut, model=model)
        assert not cal.accepted
        assert cal.coverage_pct == _regions(sim.mag_ut - cal.hard_iron_ut)
        # below every model's coverage bound (40 % for the 10-element one)
        assert cal.coverage_pct < 40, (model, cal.coverage_pct, truth)


def test_a_fit_whose_offset_overflows_is_a_failed_fit_not_an_inf():
    """Samples with two outliers (3e9 and 2.6e10 g among unit vectors)
    whose scaled fit is finite but whose offset, scaled back, overflows
    float32: the core reports fit_failed with NaN, as its contract says,
    never an infinite offset under a plain refusal. The input is the
    fuzz seed that found it (fuzz/corpus/accelcal, ec_accelcal_fit's byte
    layout: a head byte, then float32 triples)."""
    seed = (ROOT / "fuzz" / "corpus" / "accelcal" / "fit_overflowing_offset").read_bytes()
    model = 7 if seed[0] & 2 else 10
    n = min((len(seed) - 1) // 12, 64)
    samples = np.frombuffer(seed[1 : 1 + 12 * n], dtype="<f4").reshape(n, 3)
    assert np.abs(samples).max() > 1e10  # the outlier that overflows
    rec = _core.accelcal_fit(model, np.ascontiguousarray(samples, dtype=np.float32))
    assert rec.status == _core.EC_OK
    offset, gain = np.array(rec.offset), np.array(rec.gain)
    if rec.reasons & _core.EC_ACCELCAL_FIT_FAILED:
        assert np.isnan(offset).all() and np.isnan(gain).all()
    else:
        assert np.isfinite(offset).all() and np.isfinite(gain).all()
