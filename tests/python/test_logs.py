"""Reading real logs: column styles, units, delimiters, Raw:
lines, --columns, HAL options on every command, board conventions, and
the HAL answers that never mislead. Expected values are computed by hand
here (unit factors, remaps) or come from the simulator's ground truth."""

import json

import numpy as np
import pytest
from cli_run import run  # main(argv) with warnings as errors
from real_logs import BAZHIN, CK
from six_poses import pose_readings

import ecompass
from ecompass import hal
from ecompass.logs import read_log


def refused(code, err, *fragments):
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error: "), err
    for f in fragments:
        assert f in err, err


def sim_ned(n=60, seed=3, tilt=30.0):
    rng = np.random.default_rng(seed)
    return ecompass.simulate(
        "ned",
        roll_deg=rng.uniform(-tilt, tilt, n),
        pitch_deg=rng.uniform(-tilt, tilt, n),
        yaw_deg=rng.uniform(0, 360, n),
        inclination_deg=60.0,
        field_ut=48.0,
    )


def write(path, header, rows, delimiter=","):
    lines = ([delimiter.join(header)] if header else []) + [
        delimiter.join(f"{v:.9g}" for v in r) for r in rows
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def circ(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


# ---- the two real logs ------------------------------------------------------------


def test_real_logs_are_read_by_heading_calibrate_and_inspect(tmp_path, capsys):
    units = ["--accel-unit", "g", "--mag-unit", "gauss"]
    code, out, err = run(["heading", "--frame", "win8"] + units + [CK], capsys)
    rows = out.splitlines()
    assert code == 0 and len(rows) == 12001 and rows[0].startswith("roll_deg")
    assert "ax,ay,az in g" in err and "mx,my,mz in gauss" in err and len(err.splitlines()) == 1
    assert sum(r.endswith(",ok") for r in rows[1:]) == 12000
    code, out, err = run(["calibrate"] + units + [CK], capsys)
    cal = json.loads(out)
    assert code in (0, 1) and cal["n_dropped"] == 0
    # gauss x 100 = uT: the Earth's field is 22-67 uT (MotionCal's bounds);
    # read as uT (x 1) it would be 0.3, as mGauss 0.03
    assert 22.0 <= cal["fitted_field_ut"] <= 67.0
    code, out, err = run(["inspect", "--json"] + units + [CK], capsys)
    rep = json.loads(out)
    assert rep["rows"] == 12000 and rep["columns"]["mag"]["unit"] == "gauss"
    bz = ["--columns", "mag_x=1,mag_y=2,mag_z=3", "--mag-unit", "counts"]
    code, out, err = run(["calibrate"] + bz + [BAZHIN], capsys)
    assert code in (0, 1) and json.loads(out)["n_samples"] == 347
    code, out, err = run(["inspect", "--json"] + bz + [BAZHIN], capsys)
    assert json.loads(out)["rows"] == 347 and code in (0, 1)


def test_real_log_without_units_names_the_options(capsys):
    code, out, err = run(["calibrate", CK], capsys)
    refused(code, err, "ax,ay,az", "--accel-unit")
    code, out, err = run(["inspect", "--json", CK], capsys)
    rep = json.loads(out)
    assert code == 1 and rep["columns"]["accel"]["suggested"] == "g"
    assert rep["columns"]["mag"]["suggested"] == "gauss"
    assert "--accel-unit g" in rep["next_step"] and "--mag-unit gauss" in rep["next_step"]
    code, out, err = run(["heading", "--frame", "ned", BAZHIN], capsys)
    refused(code, err, "no header", "--columns")


# ---- header styles and units --------------------------------------------------------

STYLES = [  # accel names, mag names (each with its unit), factor g->written, uT->written
    (["accel_x_g", "accel_y_g", "accel_z_g"], ["mag_x_ut", "mag_y_ut", "mag_z_ut"], 1.0, 1.0),
    (
        ["Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)"],
        ["Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)"],
        1.0,
        1.0,
    ),
    (["ax", "ay", "az"], ["mx", "my", "mz"], None, None),
    (
        ["acc_x [m/s^2]", "acc_y [m/s^2]", "acc_z [m/s^2]"],
        ["mag_x [nT]", "mag_y [nT]", "mag_z [nT]"],
        9.80665,
        1000.0,
    ),
    (
        ["accX_mg", "accY_mg", "accZ_mg"],
        ["MagX_mGauss", "MagY_mGauss", "MagZ_mGauss"],
        1000.0,
        10.0,
    ),
    (
        ["AccX (m/s\u00b2)", "AccY (m/s\u00b2)", "AccZ (m/s\u00b2)"],
        ["magX (\u00b5T)", "magY (\u03bcT)", "magZ (microtesla)"],
        9.80665,
        1.0,
    ),
    (["ACC_X", "ACC_Y", "ACC_Z"], ["MAGX (gauss)", "MAGY (G)", "MAGZ (Gauss)"], None, 0.01),
]


@pytest.mark.parametrize("acc_names, mag_names, fa, fm", STYLES)
def test_header_styles_and_units(acc_names, mag_names, fa, fm, tmp_path):
    sim = sim_ned(20)
    fa_w, fm_w = fa or 1.0, fm or 1.0
    path = write(
        tmp_path / "log.csv",
        ["t"] + acc_names + mag_names,
        np.column_stack([np.arange(20) * 0.01, sim.accel_g * fa_w, sim.mag_ut * fm_w]),
    )
    log = read_log(
        str(path), path.read_text(), accel_unit=None if fa else "g", mag_unit=None if fm else "uT"
    )
    np.testing.assert_allclose(log.accel, sim.accel_g, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(log.mag, sim.mag_ut, rtol=1e-6, atol=1e-6)
    assert log.time_name == "t"


@pytest.mark.parametrize(
    "sensor, unit, written, expected",
    [
        ("accel", "g", 1.0, 1.0),
        ("accel", "m/s2", 9.80665, 1.0),
        ("accel", "mg", 250.0, 0.25),
        ("accel", "counts", 4096.0, 1.0),
        ("mag", "uT", 50.0, 50.0),
        ("mag", "nT", 50000.0, 50.0),
        ("mag", "mGauss", 1000.0, 100.0),
        ("mag", "mG", 480.0, 48.0),
        ("mag", "\u00b5T", 31.5, 31.5),
        ("mag", "microtesla", 2.0, 2.0),
        ("mag", "gauss", 0.5, 50.0),
        ("mag", "G", 0.25, 25.0),
        ("mag", "counts", 500.0, 50.0),
    ],
)
def test_unit_conversions_against_hand_values(sensor, unit, written, expected, tmp_path):
    other = {"accel": "mag", "mag": "accel"}[sensor]
    names = [f"{sensor}_{a}" for a in "xyz"] + [f"{other}_{a}" for a in "xyz"]
    path = tmp_path / "u.csv"
    path.write_text(",".join(names) + f"\n{written},0,0,0,0,1\n")
    units = {f"{sensor}_unit": unit, f"{other}_unit": "g" if other == "accel" else "uT"}
    log = read_log(str(path), path.read_text(), **units)
    assert getattr(log, sensor)[0, 0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("delimiter", [",", ";", "\t", "   ", " \t "])
def test_delimiters_comments_and_blank_lines(delimiter, tmp_path):
    sim = sim_ned(10)
    rows = np.column_stack([sim.accel_g, sim.mag_ut])
    body = [delimiter.join(["ax", "ay", "az", "mx", "my", "mz"]), "# a comment", ""]
    body += [delimiter.join(f"{v:.9g}" for v in r) for r in rows[:5]]
    body += ["  # another"] + [delimiter.join(f"{v:.9g}" for v in r) for r in rows[5:]]
    path = tmp_path / "d.txt"
    path.write_text("# logged by a board\n" + "\n".join(body) + "\n")
    log = read_log(str(path), path.read_text(), accel_unit="g", mag_unit="uT")
    assert log.n_rows == 10 and log.n_comments == 3
    np.testing.assert_allclose(log.mag, sim.mag_ut, rtol=1e-7)
    assert list(log.lines) == [5, 6, 7, 8, 9, 11, 12, 13, 14, 15]  # the file's own numbers


def test_empty_fields_are_nan_rows_dropped_and_counted(tmp_path, capsys):
    sim = ecompass.simulate("ned", n=300, seed=2, orientations="uniform", mag_noise_ut=0.2)
    lines = ["ax,ay,az,mx,my,mz"] + [
        ",".join(f"{v:.7g}" for v in r) for r in np.column_stack([sim.accel_g, sim.mag_ut])
    ]
    lines[5] = "0.1,0.2,0.9,1,,3"
    lines[9] = "0.1,0.2,0.9,,,"
    lines[12] = ",0.2,0.9,1,2,3"  # an empty accelerometer field: unused with --no-aided
    path = tmp_path / "e.csv"
    path.write_text("\n".join(lines) + "\n")
    u = ["--accel-unit", "g", "--mag-unit", "uT"]
    code, out, err = run(
        ["calibrate", "--no-aided", "-o", tmp_path / "c.json"] + u + [path], capsys
    )
    assert "2 rows with empty fields" in err and "2 rows dropped" in err
    assert json.loads((tmp_path / "c.json").read_text())["n_dropped"] == 2
    code, out, err = run(["heading", "--frame", "ned"] + u + [path], capsys)
    status = [r.rsplit(",", 1)[1] for r in out.splitlines()[1:]]
    assert code == 0 and status[4] == status[8] == status[11] == "nonfinite"
    assert status.count("nonfinite") == 3


def test_raw_lines_mixed_with_other_output(tmp_path, capsys):
    text = (
        "MotionCal sketch v1\r\nRaw:8192,-4096,0,1,2,3,500,-250,100\r\n"
        "Cal1:0,0,0,0,0,0,0,0,0,50\r\n"
        "garbage\r\nRaw:0,0,8192,0,0,0,0,0,-327\r\nRaw:1,2,3\r\n"
    )
    path = tmp_path / "serial.txt"
    path.write_text(text)
    log = read_log(str(path), text)
    # MotionCal: 8192 counts/g, 10 counts/uT
    np.testing.assert_allclose(log.accel, [[1.0, -0.5, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(log.mag, [[50.0, -25.0, 10.0], [0.0, 0.0, -32.7]])
    assert (log.n_rows, log.n_skipped, log.n_malformed) == (2, 3, 1)
    assert list(log.lines) == [2, 5]
    code, out, err = run(["heading", "--frame", "ned", path], capsys)
    assert code == 0 and len(out.splitlines()) == 3 and "3 other lines skipped" in err


def test_raw_lines_ending_in_cr_alone(tmp_path):
    # MotionCal's sketches end lines with CR only: one "line" per CR.
    text = "hello\rRaw:0,0,-8192,0,0,0,100,0,400\rRaw:0,8192,0,0,0,0,0,100,400\r"
    log = read_log("serial", text)
    np.testing.assert_allclose(log.accel, [[0, 0, -1], [0, 1, 0]])
    np.testing.assert_allclose(log.mag, [[10, 0, 40], [0, 10, 40]])
    assert (log.n_rows, log.n_skipped, list(log.lines)) == (2, 1, [2, 3])


def test_time_column_passes_through_to_heading(tmp_path, capsys):
    sim = sim_ned(5)
    path = tmp_path / "t.csv"
    stamps = ["0.000", "0.010", "0.020", "0.030", "0.040"]
    lines = [
        "Time (s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),Gyroscope X (deg/s),"
        "Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)"
    ]
    lines += [
        f"{t}," + ",".join(f"{v:.9g}" for v in np.r_[a, 7.0, m])
        for t, a, m in zip(stamps, sim.accel_g, sim.mag_ut, strict=True)
    ]
    path.write_text("\n".join(lines) + "\n")
    code, out, err = run(["heading", "--frame", "ned", path], capsys)
    rows = out.splitlines()
    assert code == 0 and rows[0].startswith("Time (s),roll_deg")
    assert [r.split(",")[0] for r in rows[1:]] == stamps
    heading = np.array([float(r.split(",")[4]) for r in rows[1:]])
    assert np.all(circ(heading, sim.heading_deg) < 1e-3)
    code, out, err = run(["inspect", "--json", path], capsys)
    assert json.loads(out)["time"]["sample_rate_hz"] == pytest.approx(100.0)


def test_columns_by_name_and_by_position(tmp_path, capsys):
    sim = sim_ned(8)
    rows = np.column_stack([sim.mag_ut, sim.accel_g])
    named = write(tmp_path / "n.csv", ["B1", "B2", "B3", "G1", "G2", "G3"], rows)
    bare = write(tmp_path / "b.csv", None, rows, " ")
    ref = run(
        [
            "heading",
            "--frame",
            "ned",
            "--accel-unit",
            "g",
            "--mag-unit",
            "uT",
            "--columns",
            "accel_x=G1,accel_y=G2,accel_z=G3,mag_x=B1,mag_y=B2,mag_z=B3",
            named,
        ],
        capsys,
    )
    pos = run(
        [
            "heading",
            "--frame",
            "ned",
            "--accel-unit",
            "g",
            "--mag-unit",
            "uT",
            "--columns",
            "accel_x=4,accel_y=5,accel_z=6,mag_x=1,mag_y=2,mag_z=3",
            bare,
        ],
        capsys,
    )
    assert ref[0] == pos[0] == 0 and ref[1] == pos[1]
    heading = np.array([float(r.split(",")[3]) for r in pos[1].splitlines()[1:]])
    assert np.all(circ(heading, sim.heading_deg) < 1e-3)


# ---- bad input: one line naming file, line and column, no output file ----------------


@pytest.mark.parametrize(
    "text, extra, fragments",
    [
        (
            "ax,ay,az,mx (furlong),my (furlong),mz (furlong)\n0,0,1,1,2,3\n",
            ["--accel-unit", "g"],
            ["FILE", "unknown mag unit 'furlong'"],
        ),
        (
            "ax,ay,az,mx,my,mz\n0,0,1,1,2,3\n",
            ["--accel-unit", "g", "--mag-unit", "parsec"],
            ["unknown mag unit 'parsec'"],
        ),
        (
            "ax,acc_x,ay,az,mx,my,mz\n0,0,0,1,1,2,3\n",
            ["--accel-unit", "g", "--mag-unit", "uT"],
            ["FILE", "ambiguous columns for accel_x", "'ax' (column 1)", "'acc_x' (column 2)"],
        ),
        (
            "ax,ay,az,mx,my,mz\n0,0,1,1,2,3\n",
            ["--accel-unit", "g", "--mag-unit", "uT", "--columns", "mag_x=Bx"],
            ["FILE", "no column 'Bx'"],
        ),
        (
            "# header follows\nax,ay,az,mx,my,mz\n0,0,1,1,2,3\n\n0,0,1,1,abc,3\n",
            ["--accel-unit", "g", "--mag-unit", "uT"],
            ["FILE", "line 5, column 5 ('my')", "'abc'"],
        ),
        (
            "1 2 3\n4 5 x\n",
            ["--columns", "accel_x=1,accel_y=2,accel_z=3,mag_x=1,mag_y=2,mag_z=3"],
            ["FILE", "column 1 is used for both"],
        ),
    ],
)
def test_bad_input_is_one_line_and_no_output(text, extra, fragments, tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    for command in (["heading", "--frame", "ned"], ["calibrate"], ["inspect"]):
        dest = tmp_path / "out"
        code, out, err = run(command + extra + ["-o", dest, path], capsys)
        refused(code, err, *[str(path) if f == "FILE" else f for f in fragments])
        assert not dest.exists() and out == ""


# ---- HAL options on every command; the board conventions table ----------------------


def board_readings(sensor_axes, accel, mag, flip_accel):
    """Readings of a board whose axes are ``sensor_axes`` in the simulated
    frame's terms (sensor x, y, z as signed frame axes, e.g. 'x', '-y', '-z'
    for an NWU board in NED terms); ``flip_accel`` when its accelerometer
    convention is the other one."""
    m = np.zeros((3, 3))
    for i, s in enumerate(sensor_axes):
        m[i, "xyz".index(s[-1])] = -1.0 if s.startswith("-") else 1.0
    acc = accel @ m.T
    return (-acc if flip_accel else acc), mag @ m.T


# (board, its axes in the frame's terms, other accelerometer convention than the
# frame's, frame, accel remap, mag remap): the rows of docs/logs.md's table.
# Android and Windows 8 axes: x right, y forward, z up; NED: forward, right, down.
BOARDS = [
    ("NED board, +1 g on z flat", ["x", "y", "z"], False, "ned", None, None),
    ("Android/ENU board, +1 g on z flat", ["x", "y", "z"], False, "android", None, None),
    ("Windows 8 board, -1 g on z flat", ["x", "y", "z"], False, "win8", None, None),
    (
        "z-up x-forward (x-io NWU), +1 g on z flat",
        ["y", "-x", "z"],
        False,
        "android",
        "-y,+x,+z",
        "-y,+x,+z",
    ),
    ("z-up x-forward, -1 g on z flat", ["y", "-x", "z"], False, "win8", "-y,+x,+z", "-y,+x,+z"),
    ("Android/ENU board read as NED", ["y", "x", "-z"], True, "ned", "-y,-x,+z", "+y,+x,-z"),
    ("z-up x-forward (NWU) read as NED", ["x", "-y", "-z"], True, "ned", "-x,+y,+z", "+x,-y,-z"),
    ("NED board read as Android", ["y", "x", "-z"], True, "android", "-y,-x,+z", "+y,+x,-z"),
]
#: rows whose board has the other frame family's standard axes: inspect's own
#: suggestion must be the table's remap
STANDARD_AXES = {"Android/ENU board read as NED", "NED board read as Android"}


@pytest.mark.parametrize(
    "board, axes, acc_pos, frame, acc_hal, mag_hal", BOARDS, ids=[b[0] for b in BOARDS]
)
def test_board_conventions_recover_the_heading(
    board, axes, acc_pos, frame, acc_hal, mag_hal, tmp_path, capsys
):
    rng = np.random.default_rng(11)
    sim = ecompass.simulate(
        frame,
        roll_deg=rng.uniform(-30, 30, 80),
        pitch_deg=rng.uniform(-30, 30, 80),
        yaw_deg=rng.uniform(0, 360, 80),
        inclination_deg=60.0,
    )
    acc, mag = board_readings(axes, sim.accel_g, sim.mag_ut, acc_pos)
    path = write(
        tmp_path / "b.csv",
        ["AccX (g)", "AccY (g)", "AccZ (g)", "MagX (uT)", "MagY (uT)", "MagZ (uT)"],
        np.column_stack([acc, mag]),
    )
    remap = (["--accel-hal", acc_hal] if acc_hal else []) + (
        ["--mag-hal", mag_hal] if mag_hal else []
    )
    code, out, err = run(["heading", "--frame", frame] + remap + [path], capsys)
    heading = np.array([float(r.split(",")[3]) for r in out.splitlines()[1:]])
    assert code == 0 and np.all(circ(heading, sim.heading_deg) < 1e-3), board
    if board in STANDARD_AXES:
        code, out, err = run(
            ["inspect", "--json", "--frame", frame, "--hemisphere", "north", path], capsys
        )
        assert json.loads(out)["convention"]["remap"] == {
            "accel_hal": acc_hal.split(","),
            "mag_hal": mag_hal.split(","),
        }


def test_z_up_board_with_the_wrong_frame(tmp_path, capsys):
    # An Android-convention board (z up, +1 g when flat) read as NED: inspect
    # names the mismatch and the remap; with the remap the headings are right.
    sim = ecompass.simulate(
        "ned",
        n=400,
        seed=5,
        orientations="uniform",
        inclination_deg=60.0,
        mag_noise_ut=0.2,
        accel_noise_g=0.002,
    )
    acc, mag = board_readings(
        ["y", "x", "-z"], sim.accel_g, sim.mag_ut, True
    )  # x right, y fwd, z up
    path = write(
        tmp_path / "z.csv",
        ["ax", "ay", "az", "mx", "my", "mz"],
        np.column_stack([acc, mag + [20.0, -10.0, 5.0]]),
    )
    u = ["--accel-unit", "g", "--mag-unit", "uT"]
    code, out, err = run(
        ["inspect", "--json", "--frame", "ned", "--hemisphere", "north"] + u + [path], capsys
    )
    rep = json.loads(out)
    conv = rep["convention"]
    assert code == 1 and not conv["agrees"] and conv["log_convention"] == "acceleration-positive"
    assert conv["remap"] == {"accel_hal": ["-y", "-x", "+z"], "mag_hal": ["+y", "+x", "-z"]}
    assert "--accel-hal -y,-x,+z --mag-hal +y,+x,-z" in conv["command"]
    assert not [c for c in rep["checks"] if c["name"] == "convention"][0]["ok"]
    code, out, err = run(
        ["inspect", "--frame", "ned", "--hemisphere", "north"] + u + [path], capsys
    )
    assert "convention" in out and "--frame android" in out
    cal = tmp_path / "cal.json"
    run(
        ["calibrate", "--no-aided", "-o", cal]
        + u
        + ["--accel-hal", "-y,-x,+z", "--mag-hal", "+y,+x,-z", path],
        capsys,
    )
    code, out, err = run(
        ["heading", "--frame", "ned", "--calibration", cal]
        + u
        + ["--accel-hal", "-y,-x,+z", "--mag-hal", "+y,+x,-z", path],
        capsys,
    )
    heading = np.array([float(r.split(",")[3]) for r in out.splitlines()[1:]])
    ok = np.abs(sim.pitch_deg) < 80  # away from gimbal lock, where heading is ill-defined
    assert code == 0 and np.percentile(circ(heading, sim.heading_deg)[ok], 95) < 1.0
    code, out, err = run(
        ["inspect", "--json", "--frame", "android", "--hemisphere", "north"] + u + [path], capsys
    )
    assert json.loads(out)["convention"]["agrees"]


def test_z_up_gravity_positive_board_read_as_ned_is_named_upside_down(tmp_path, capsys):
    # ck-explorer's kind of board: -1 g on z when flat (gravity-positive, z up).
    # The sign of a.B agrees with NED; the flat rows show that z points up.
    rng = np.random.default_rng(8)
    sim = ecompass.simulate(
        "ned",
        roll_deg=rng.uniform(-15, 15, 300),
        pitch_deg=rng.uniform(-15, 15, 300),
        yaw_deg=rng.uniform(0, 360, 300),
        inclination_deg=60.0,
    )
    acc, mag = board_readings(["y", "x", "-z"], sim.accel_g, sim.mag_ut, False)
    path = write(
        tmp_path / "w.csv", ["ax", "ay", "az", "mx", "my", "mz"], np.column_stack([acc, mag])
    )
    u = ["--accel-unit", "g", "--mag-unit", "uT"]
    code, out, err = run(
        ["inspect", "--json", "--frame", "ned", "--hemisphere", "north"] + u + [path], capsys
    )
    conv = json.loads(out)["convention"]
    assert code == 1 and not conv["agrees"] and conv["frame_as_is"] == "win8"
    assert conv["remap"] == {"accel_hal": ["+y", "+x", "-z"], "mag_hal": ["+y", "+x", "-z"]}
    code, out, err = run(
        ["heading", "--frame", "ned", "--accel-hal", "+y,+x,-z", "--mag-hal", "+y,+x,-z"]
        + u
        + [path],
        capsys,
    )
    heading = np.array([float(r.split(",")[3]) for r in out.splitlines()[1:]])
    assert np.all(circ(heading, sim.heading_deg) < 1e-3)
    code, out, err = run(
        ["inspect", "--json", "--frame", "win8", "--hemisphere", "north"] + u + [path], capsys
    )
    assert json.loads(out)["convention"]["agrees"]


def test_hal_json_from_hal_solve_is_taken_directly(tmp_path, capsys):
    poses = pose_readings("ned", ["+y", "-x", "+z"], ["-x", "-y", "+z"], 60.0, seed=4)
    lines = ["pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"]
    lines += [p + "," + ",".join(str(float(v)) for v in r) for p, r in poses.items()]
    (tmp_path / "p.csv").write_text("\n".join(lines) + "\n")
    hal_json = tmp_path / "hal.json"
    assert (
        run(["hal", "solve", "--frame", "ned", "-o", hal_json, tmp_path / "p.csv"], capsys)[0] == 0
    )
    sim = sim_ned(30)
    acc = hal.apply(["+y", "-x", "+z"], sim.accel_g, inverse=True)
    mag = hal.apply(["-x", "-y", "+z"], sim.mag_ut, inverse=True)
    path = write(
        tmp_path / "l.csv",
        ["accel_x_g", "accel_y_g", "accel_z_g", "mag_x_ut", "mag_y_ut", "mag_z_ut"],
        np.column_stack([acc, mag]),
    )
    code, out, err = run(["heading", "--frame", "ned", "--hal", hal_json, path], capsys)
    heading = np.array([float(r.split(",")[3]) for r in out.splitlines()[1:]])
    assert code == 0 and np.all(circ(heading, sim.heading_deg) < 1e-3)
    assert "mapped +y,-x,+z" in err
    code, out, err = run(
        ["heading", "--frame", "ned", "--hal", hal_json, "--mag-hal", "+x,+y,+z", path], capsys
    )
    refused(code, err, "--hal")


@pytest.mark.parametrize(
    "text, words",
    [
        ("{not json", ["not valid JSON", "at line 1"]),
        ("[" * 100000, ["nested too deeply"]),
        ("[1, 2]", ["expected a JSON object"]),
        ('{"accel": "+y,-x,+z", "mag": ["+x", "+y", "+z"]}', ["'ecompass hal solve'"]),
        (
            '{"accel": ["+q", "-x", "+z"], "mag": ["+x", "+y", "+z"]}',
            ["'accel': '+q' is not a signed channel"],
        ),
        ('{"accel": ["+x", "+y", "+z"], "mag": ["+x", "-x", "+z"]}', ["'mag':", "channel twice"]),
        (b"\xff\xfe\x00garbage", []),
    ],
)
@pytest.mark.parametrize(
    "command",
    [["heading", "--frame", "ned"], ["heading", "--frame", "ned", "--follow"], ["calibrate"]],
)
def test_a_bad_hal_file_is_one_line_naming_it(tmp_path, capsys, text, words, command):
    bad = tmp_path / "hal.json"
    if isinstance(text, bytes):
        bad.write_bytes(text)
    else:
        bad.write_text(text)
    sim = sim_ned(20)
    path = write(
        tmp_path / "l.csv",
        ["accel_x_g", "accel_y_g", "accel_z_g", "mag_x_ut", "mag_y_ut", "mag_z_ut"],
        np.column_stack([sim.accel_g, sim.mag_ut]),
    )
    code, out, err = run(command + ["--hal", bad, path], capsys)
    refused(code, err, str(bad), *words)
    assert "Traceback" not in err and "--accel-hal" not in err and "--mag-hal" not in err
    assert out == ""


@pytest.mark.parametrize("hal_args", ["options", "file"])
def test_every_log_option_reaches_the_streamed_heading_as_the_file_one(tmp_path, capsys, hal_args):
    """--columns, both units and the HAL mappings (given, or from --hal's
    file) are read alike by heading of a file and heading --follow (the
    live reader): a dropped option gives other angles or a refusal."""
    sim = sim_ned(40)
    accel_map, mag_map = ["+y", "-x", "+z"], ["-x", "-y", "+z"]
    acc = hal.apply(accel_map, sim.accel_g, inverse=True) * 1000.0  # mg
    mag = hal.apply(mag_map, sim.mag_ut, inverse=True) * 10.0  # mGauss
    path = write(tmp_path / "board.txt", None, np.column_stack([mag, acc]))
    argv = [
        "heading",
        "--frame",
        "ned",
        "--columns",
        "mag_x=1,mag_y=2,mag_z=3,accel_x=4,accel_y=5,accel_z=6",
        "--accel-unit",
        "mg",
        "--mag-unit",
        "mgauss",
    ]
    if hal_args == "options":
        argv += ["--accel-hal", ",".join(accel_map), "--mag-hal", ",".join(mag_map)]
    else:
        (tmp_path / "hal.json").write_text(json.dumps({"accel": accel_map, "mag": mag_map}))
        argv += ["--hal", tmp_path / "hal.json"]
    code, whole, err = run(argv + [path], capsys)
    assert code == 0, err
    heading = np.array([float(r.split(",")[3]) for r in whole.splitlines()[1:]])
    assert len(heading) == 40 and np.all(circ(heading, sim.heading_deg) < 1e-3)
    code, streamed, err = run(argv + ["--follow", path], capsys)
    assert code == 0 and streamed == whole, err


# ---- hal detect: never misleading ---------------------------------------------------


def detect_log(tmp_path, relative, coverage="uniform", seed=7):
    if coverage == "uniform":
        sim = ecompass.simulate(
            "ned",
            n=600,
            seed=seed,
            orientations="uniform",
            hard_iron_ut=(30, -20, 10),
            mag_noise_ut=0.3,
            accel_noise_g=0.003,
        )
    else:  # tilts within 5 deg: too little coverage for any calibration to be accepted
        # (10 deg is accepted by the aided fit, and rightly: 0.6 deg heading RMS),
        # yet the mappings' spreads differ 2.7x: no mapping is determined
        rng = np.random.default_rng(1)
        sim = ecompass.simulate(
            "ned",
            roll_deg=rng.uniform(-5, 5, 400),
            pitch_deg=rng.uniform(-5, 5, 400),
            yaw_deg=rng.uniform(0, 360, 400),
            hard_iron_ut=(30, -20, 10),
            mag_noise_ut=0.3,
            accel_noise_g=0.003,
            seed=3,
        )
    mag = hal.apply(relative, sim.mag_ut, inverse=True)
    return write(
        tmp_path / f"d{seed}.csv",
        ["accel_x_g", "accel_y_g", "accel_z_g", "mag_x_ut", "mag_y_ut", "mag_z_ut"],
        np.column_stack([sim.accel_g, mag]),
    )


def test_hal_detect_with_a_failed_calibration_is_not_determined(tmp_path, capsys):
    path = detect_log(tmp_path, ["+x", "+y", "+z"], coverage="cap10")
    code, out, err = run(["hal", "detect", path], capsys)
    res = json.loads(out)
    assert code == 1 and res["determined"] is False and res["mag"] is None
    assert not res["calibration_accepted"] and "not accepted" in res["reason"]
    assert res["candidate"] == ["+x", "+y", "+z"]  # the best guess, kept apart from "mag"
    code, out, err = run(["hal", "detect", "--format", "c", "-o", tmp_path / "m.h", path], capsys)
    assert code == 1 and not (tmp_path / "m.h").exists()


@pytest.mark.parametrize(
    "relative, proper",
    [
        (["-x", "+y", "+z"], False),  # one axis negated: a mirror, found as itself
        (["+x", "+y", "-z"], False),
        (["+y", "+x", "+z"], False),  # two axes swapped: a mirror
        (["-y", "+x", "+z"], True),  # a quarter turn: proper
    ],
)
def test_hal_detect_finds_a_negated_axis_and_names_a_mirror(relative, proper, tmp_path, capsys):
    path = detect_log(tmp_path, relative)
    code, out, err = run(["hal", "detect", "--frame", "ned", "--hemisphere", "north", path], capsys)
    res = json.loads(out)
    assert res["mag"] == relative and res["proper"] is proper and res["determined"]
    assert code == (0 if proper else 1)
    code, out, err = run(["hal", "detect", path], capsys)  # without the sign: both named
    res = json.loads(out)
    negated = [("-" if m[0] == "+" else "+") + m[1] for m in relative]
    assert res["proper"] is None and {tuple(res["mag"]), tuple(res["mirror_alternative"])} == {
        tuple(relative),
        tuple(negated),
    }
    code, out, err = run(["hal", "detect", "--frame", "ned", path], capsys)
    refused(code, err, "--frame and --hemisphere")


def test_hal_detect_with_the_other_accelerometer_convention_says_so(tmp_path, capsys):
    path = detect_log(tmp_path, ["+x", "+y", "+z"])  # a NED log, read as Android
    code, out, err = run(
        ["hal", "detect", "--frame", "android", "--hemisphere", "north", path], capsys
    )
    res = json.loads(out)
    assert code == 1 and res["mag"] == ["-x", "-y", "-z"] and res["proper"] is False
    assert "convention" in res["note"]


# ---- hal solve: swapped down/up labels named ---------------------------------------


def solve_csv(tmp_path, poses):
    lines = ["pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"]
    lines += [p + "," + ",".join(str(float(v)) for v in r) for p, r in poses.items()]
    path = tmp_path / "poses.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("axis", "xyz")
@pytest.mark.parametrize("which", ["both", "accel", "mag"])
def test_hal_solve_names_swapped_labels(axis, which, tmp_path, capsys):
    maps = (
        (["+x", "+y", "+z"], ["+x", "+y", "+z"])
        if which == "both"
        else (["+y", "-x", "+z"], ["+y", "-x", "+z"])
    )
    poses = pose_readings("ned", maps[0], maps[1], 60.0, seed=2)
    down, up = f"{axis}_down", f"{axis}_up"
    cols = {"both": slice(0, 6), "accel": slice(0, 3), "mag": slice(3, 6)}[which]
    d, u = poses[down].copy(), poses[up].copy()
    poses[down][cols], poses[up][cols] = u[cols], d[cols]
    code, out, err = run(["hal", "solve", "--frame", "ned", solve_csv(tmp_path, poses)], capsys)
    refused(
        code,
        err,
        "look swapped",
        "cannot tell which",
        *(f"relabelling {a}_down and {a}_up gives" for a in "xyz"),
    )
    if which != "both":
        assert err.startswith(f"ecompass: error: {which}:")


def test_command_options_are_a_typed_record_the_readers_take():
    """A command's log options are one ReadOptions: the file reader and the
    line parser read with it as with the same keywords given one by one, and
    the HAL mappings travel with it (for apply_hal / the parser)."""
    import argparse
    import dataclasses

    from ecompass import logs, sources

    args = argparse.Namespace(
        columns="accel_x=a1,accel_y=a2,accel_z=a3,mag_x=m1,mag_y=m2,mag_z=m3",
        accel_unit="g",
        mag_unit="uT",
        counts_per_g=None,
        counts_per_ut=None,
        accel_hal="+y,-x,+z",
        mag_hal=None,
        hal=None,
    )
    options = logs.command_options(args)
    assert isinstance(options, logs.ReadOptions) and dataclasses.is_dataclass(options)
    assert (options.accel_hal, options.mag_hal) == ("+y,-x,+z", None)
    text = "a1,a2,a3,m1,m2,m3\n0,0,1,20,0,-40\n0.5,0,0.8,18,3,-41\n"
    by_options = options.read("<t>", text, need=("accel", "mag"))
    by_keywords = read_log(
        "<t>",
        text,
        need=("accel", "mag"),
        columns={
            "accel_x": "a1",
            "accel_y": "a2",
            "accel_z": "a3",
            "mag_x": "m1",
            "mag_y": "m2",
            "mag_z": "m3",
        },
        accel_unit="g",
        mag_unit="uT",
    )
    np.testing.assert_array_equal(by_options.accel, by_keywords.accel)
    np.testing.assert_array_equal(by_options.mag, by_keywords.mag)
    parser = sources.LineParser("<t>", need=("accel", "mag"), options=options)
    assert parser.hal == ("+y,-x,+z", None)
    with pytest.raises(TypeError):
        sources.LineParser("<t>", options=options, accel_unit="g")
