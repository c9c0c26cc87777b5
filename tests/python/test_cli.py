"""The CLI in-process (main(argv)), and the C example against it."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import ecompass
from ecompass.cli import main
from ecompass.csvio import read_columns

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_to_stdout_matches_the_api(capsys):
    code, out, err = run(
        [
            "simulate",
            "--frame",
            "android",
            "--n",
            "50",
            "--seed",
            "3",
            "--orientations",
            "uniform",
            "--hard-iron-ut",
            "-10,20,-30.5",
        ],
        capsys,
    )
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == ",".join(ecompass.SIM_COLUMNS)
    assert len(lines) == 51
    sim = ecompass.simulate(
        "android", n=50, seed=3, orientations="uniform", hard_iron_ut=(-10, 20, -30.5)
    )
    data = np.loadtxt(lines[1:], delimiter=",")
    # %.9g round-trips float32 exactly.
    np.testing.assert_array_equal(data[:, 7:10].astype(np.float32), sim.mag_ut)
    np.testing.assert_array_equal(data[:, 13:16], sim.mag_counts)


def test_file_output_round_trips_through_the_reader(tmp_path, capsys):
    out = tmp_path / "sim.csv"
    code, _, err = run(
        [
            "simulate",
            "--frame",
            "win8",
            "--n",
            "1000",
            "--seed",
            "5",
            "--soft-iron",
            "1.1,0.05,0,0.05,0.9,0,0,0,1",
            "--mag-noise-ut",
            "0.3",
            "-o",
            str(out),
        ],
        capsys,
    )
    assert code == 0 and err == ""
    cols = read_columns(out, ecompass.SIM_COLUMNS)
    sim = ecompass.simulate(
        "win8", n=1000, seed=5, mag_noise_ut=0.3, soft_iron=[1.1, 0.05, 0, 0.05, 0.9, 0, 0, 0, 1]
    )
    for name, values in sim.columns().items():
        np.testing.assert_array_equal(cols[name].astype(values.dtype), values, err_msg=name)
    assert [p.name for p in tmp_path.iterdir()] == ["sim.csv"]  # no temp file left


def test_angles_file(tmp_path, capsys):
    angles = tmp_path / "poses.csv"
    angles.write_text("pose,roll_deg,pitch_deg,yaw_deg\nflat,0,0,0\nnorth_up,0,90,0\n")
    code, out, _ = run(["simulate", "--frame", "ned", "--angles", str(angles)], capsys)
    assert code == 0
    data = np.loadtxt(out.splitlines()[1:], delimiter=",")
    np.testing.assert_allclose(data[0, 4:7], [0, 0, 1])
    np.testing.assert_allclose(data[1, 4:7], [-1, 0, 0], atol=1e-7)  # nose up: -sin(theta)


BAD = [
    (["simulate", "--frame", "xyz", "--n", "3"], "--frame"),
    (["simulate", "--frame", "ned"], "--n --angles"),
    (["simulate", "--frame", "ned", "--n", "x"], "--n"),
    (["simulate", "--frame", "ned", "--n", "-4"], "--n"),
    (["simulate", "--frame", "ned", "--n", "3", "--field-ut", "1e"], "--field-ut"),
    (["simulate", "--frame", "ned", "--n", "3", "--hard-iron-ut", "1,2"], "--hard-iron-ut"),
    (["simulate", "--frame", "ned", "--n", "3", "--hard-iron-ut", "1,b,2"], "--hard-iron-ut"),
    (["simulate", "--frame", "ned", "--n", "3", "--soft-iron", "1,0,0,0,1,0,0,0"], "--soft-iron"),
    (["simulate", "--frame", "ned", "--n", "3", "--soft-iron", "1,0,0,1,0,0,0,0,1"], "soft_iron"),
    (["simulate", "--frame", "ned", "--n", "3", "--inclination-deg", "120"], "inclination"),
    (["simulate", "--frame", "ned", "--n", "3", "--field-ut", "nan"], "--field-ut"),
    (["simulate", "--frame", "ned", "--n", "3", "--seed", "-1"], "seed"),
    (["simulate", "--frame", "ned", "--n", "3", "--orientations", "haar"], "--orientations"),
    (["bogus"], "invalid choice"),
]


@pytest.mark.parametrize("argv, fragment", BAD)
def test_bad_input_one_line_exit_2_no_file(argv, fragment, tmp_path, capsys):
    out = tmp_path / "out.csv"
    code, stdout, err = run(argv + ["-o", str(out)] if argv[0] == "simulate" else argv, capsys)
    assert code == 2
    assert stdout == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "command, scale",
    [
        ("heading", ["--counts-per-g", "0"]),
        ("heading", ["--counts-per-ut", "-10"]),
        ("calibrate", ["--counts-per-ut", "0"]),
        ("calibrate", ["--counts-per-g", "nan"]),
    ],
)
def test_bad_counts_scale_is_refused_not_defaulted(command, scale, tmp_path, capsys):
    # A counts-only log: the scale is what turns it into g and uT, so 0 must
    # not silently become the default (it did, through `or 4096.0`).
    sim = ecompass.simulate("ned", n=40, seed=2, orientations="uniform")
    log = tmp_path / "counts.csv"
    names = [f"{s}_{a}_counts" for s in ("accel", "mag") for a in "xyz"]
    data = np.column_stack([sim.accel_counts, sim.mag_counts])
    log.write_text(",".join(names) + "\n" + "\n".join(",".join(map(str, r)) for r in data) + "\n")
    out = tmp_path / "out"
    argv = [command] + (["--frame", "ned"] if command == "heading" else []) + scale
    code, stdout, err = run(argv + [str(log), "-o", str(out)], capsys)
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and scale[0] in err
    assert not out.exists()


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("", "empty file"),
        ("roll_deg,pitch_deg\n1,2\n", "missing column 'yaw_deg'"),
        ("roll_deg,pitch_deg,yaw_deg\n", "no data rows"),
        ("roll_deg,pitch_deg,yaw_deg\n1,2,3\n4,x,6\n", "x"),
        ("roll_deg,pitch_deg,yaw_deg\n1,2,3\n4,5\n", "line 3: 2 fields"),
        ("roll_deg,pitch_deg,yaw_deg\n1,nan,3\n", "pitch_deg[0]"),
    ],
)
def test_bad_angles_file(content, fragment, tmp_path, capsys):
    angles = tmp_path / "a.csv"
    angles.write_text(content)
    out = tmp_path / "out.csv"
    out.write_text("precious")
    code, stdout, err = run(
        ["simulate", "--frame", "ned", "--angles", str(angles), "-o", str(out)], capsys
    )
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err
    assert out.read_text() == "precious"  # an existing file is never clobbered on error
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "out.csv"]


def test_missing_angles_file(tmp_path, capsys):
    code, _, err = run(
        ["simulate", "--frame", "ned", "--angles", str(tmp_path / "nope.csv")], capsys
    )
    assert code == 2 and "no such file" in err


def test_help_has_examples(capsys):
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--help"])
    assert info.value.code == 0
    assert "examples:" in capsys.readouterr().out


C_BUILD = os.environ.get("ECOMPASS_C_BUILD")


@pytest.mark.skipif(not C_BUILD, reason="set ECOMPASS_C_BUILD to the CMake build (make test does)")
@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
@pytest.mark.parametrize("mode", ["euler", "uniform"])
def test_c_and_python_give_identical_output(frame, mode, capsys):
    """Same seed, same bytes: the CMake-built C library and the Python extension."""
    exe = ROOT / C_BUILD / "examples" / "c" / "simulate_demo"
    c_out = subprocess.run(
        [str(exe), "300", "77", frame, mode], check=True, capture_output=True, text=True
    ).stdout
    code, py_out, _ = run(
        ["simulate", "--frame", frame, "--n", "300", "--seed", "77", "--orientations", mode], capsys
    )
    assert code == 0
    assert c_out == py_out


def _sim_csv(tmp_path, frame="ned", **kw):
    path = tmp_path / "sim.csv"
    ecompass.simulate(frame, n=200, seed=8, **kw).to_csv(path)
    return path


def test_heading_matches_the_api_and_truth(tmp_path, capsys):
    path = _sim_csv(tmp_path, "android", orientations="uniform")
    code, out, err = run(["heading", "--frame", "android", str(path)], capsys)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == "roll_deg,pitch_deg,yaw_deg,heading_deg,inclination_deg,field_ut,status"
    rows = [line.split(",") for line in lines[1:]]
    assert all(r[-1] == "ok" for r in rows) and len(rows) == 200
    heading = np.array([float(r[3]) for r in rows])
    sim = read_columns(path, ["heading_deg"])
    d = np.abs(heading - sim["heading_deg"]) % 360
    assert np.minimum(d, 360 - d).max() < 0.01


def test_heading_from_counts_with_calibration_and_declination(tmp_path, capsys):
    v, w = [120, -60, 30], np.diag([1.2, 0.9, 1.0])
    sim = ecompass.simulate("win8", n=100, seed=9, hard_iron_ut=v, soft_iron=w)
    counts = tmp_path / "counts.csv"
    cols = sim.columns()
    names = [n for n in ecompass.SIM_COLUMNS if n.endswith("_counts")]
    np.savetxt(
        counts,
        np.column_stack([cols[n] for n in names]),
        fmt="%d",
        delimiter=",",
        header=",".join(names),
        comments="",
    )
    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps({"hard_iron_ut": v, "inv_soft_iron": np.linalg.inv(w).tolist()}))
    out = tmp_path / "out.csv"
    code, _, err = run(
        [
            "heading",
            "--frame",
            "win8",
            "--calibration",
            str(cal),
            "--declination-deg",
            "7.5",
            str(counts),
            "-o",
            str(out),
        ],
        capsys,
    )
    assert code == 0 and err == ""
    got = read_columns(out, ["heading_deg", "true_heading_deg"])
    d = np.abs(got["heading_deg"] - sim.heading_deg) % 360
    assert np.minimum(d, 360 - d).max() < 0.5  # quantised counts
    d = np.abs(got["true_heading_deg"] - got["heading_deg"] - 7.5) % 360
    assert np.minimum(d, 360 - d).max() < 1e-3


def test_heading_marks_bad_rows(tmp_path, capsys):
    path = tmp_path / "in.csv"
    path.write_text(
        "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n"
        "0,0,1,30,0,40\n0,0,0,30,0,40\nnan,0,1,30,0,40\n0,0,1,0,0,40\n"
    )
    code, out, _ = run(["heading", "--frame", "ned", str(path)], capsys)
    assert code == 0
    rows = [line.split(",") for line in out.splitlines()[1:]]
    assert [r[-1] for r in rows] == ["ok", "free_fall", "nonfinite", "field_parallel"]
    assert rows[0][3] == "0"
    assert all(v == "nan" for r in rows[1:] for v in r[:-1])


@pytest.mark.parametrize(
    "content, extra, fragment",
    [
        (
            "accel_x_g,accel_y_g,mag_x_ut,mag_y_ut,mag_z_ut\n1,2,3,4,5\n",
            [],
            "missing columns accel_x_g",
        ),
        ("accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n1,2,3,4,5,x\n", [], "x"),
        (
            "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n0,0,1,1,0,1\n",
            ["--calibration", "CAL"],
            "not valid JSON",
        ),
        (
            "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n0,0,1,1,0,1\n",
            ["--declination-deg", "400"],
            "declination",
        ),
    ],
)
def test_heading_bad_input(content, extra, fragment, tmp_path, capsys):
    path = tmp_path / "in.csv"
    path.write_text(content)
    cal = tmp_path / "cal.json"
    cal.write_text("{not json")
    out = tmp_path / "out.csv"
    argv = ["heading", "--frame", "ned"] + [str(cal) if a == "CAL" else a for a in extra]
    code, stdout, err = run(argv + [str(path), "-o", str(out)], capsys)
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err
    assert not out.exists()


def _cal_input(tmp_path, **kw):
    path = tmp_path / "sim.csv"
    ecompass.simulate("ned", n=300, seed=4, orientations="uniform", **kw).to_csv(path)
    return path


def test_calibrate_writes_json_and_exit_0_when_accepted(tmp_path, capsys):
    path = _cal_input(tmp_path, hard_iron_ut=(40, -25, 60), mag_noise_ut=0.3)
    out = tmp_path / "cal.json"
    code, stdout, err = run(["calibrate", str(path), "-o", str(out)], capsys)
    assert code == 0 and stdout == ""
    assert "accepted" in err and len(err.strip().splitlines()) == 1
    data = json.loads(out.read_text())
    # aided by the accelerometer columns: auto takes the lowest static dip spread
    assert data["accepted"] and data["aided"] and data["n_samples"] == 300
    np.testing.assert_allclose(data["hard_iron_ut"], [40, -25, 60], atol=0.3)
    # the heading command applies it
    code, stdout, _ = run(
        ["heading", "--frame", "ned", "--calibration", str(out), str(path)], capsys
    )
    assert code == 0 and all(line.endswith(",ok") for line in stdout.splitlines()[1:])


def test_calibrate_exit_1_when_not_accepted_and_reasons_given(tmp_path, capsys):
    path = tmp_path / "flat.csv"
    ecompass.simulate(
        "ned",
        roll_deg=np.zeros(200),
        pitch_deg=np.zeros(200),
        yaw_deg=np.linspace(0, 359, 200),
        hard_iron_ut=(30, 0, 0),
        mag_noise_ut=0.3,
        seed=1,
    ).to_csv(path)
    code, stdout, _ = run(["calibrate", str(path)], capsys)
    assert code == 1
    data = json.loads(stdout)
    assert not data["accepted"] and data["reasons"]


def test_calibrate_counts_and_formats(tmp_path, capsys):
    path = _cal_input(tmp_path, hard_iron_ut=(100, 20, -30))
    text = path.read_text().splitlines()
    header = text[0].split(",")
    keep = [i for i, h in enumerate(header) if h.startswith("mag_") and h.endswith("_counts")]
    counts = tmp_path / "counts.csv"
    counts.write_text("\n".join(",".join(line.split(",")[i] for i in keep) for line in text) + "\n")
    code, stdout, _ = run(["calibrate", "--model", "4", str(counts)], capsys)
    assert code == 0
    assert abs(json.loads(stdout)["hard_iron_ut"][0] - 100) < 0.1  # 0.1 uT counts
    for fmt, marker in [
        ("c", "ec_calibration EC_CAL"),
        ("fusion", "softIronMatrix"),
        ("matlab", "A = ["),
        ("ardupilot", "COMPASS_OFS_X"),
    ]:
        code, stdout, _ = run(["calibrate", "--format", fmt, str(path)], capsys)
        assert code == 0 and marker in stdout, fmt


@pytest.mark.skipif(not C_BUILD, reason="needs the CMake build (make test)")
@pytest.mark.needs_cc
def test_c_header_export_compiles_and_calibrates(tmp_path, capsys):
    path = _cal_input(tmp_path, hard_iron_ut=(40, -25, 60))
    header = tmp_path / "ec_cal.h"
    assert run(["calibrate", "--format", "c", str(path), "-o", str(header)], capsys)[0] == 0
    prog = tmp_path / "use.c"
    prog.write_text(
        '#include <stdio.h>\n#include "ec_cal.h"\n'
        "int main(void) {\n"
        "    ec_vec3 a = {0.0f, 0.0f, 1.0f}, m = {40.0f + 32.139f, -25.0f, 60.0f + 38.302f};\n"
        "    ec_attitude att;\n"
        "    if (ec_compass_solve(EC_FRAME_NED, a, m, &EC_CAL, &att) != EC_COMPASS_OK) return 1;\n"
        '    printf("%.3f\\n", (double)att.heading_deg);\n    return 0;\n}\n'
    )
    exe = tmp_path / "use"
    lib = ROOT / C_BUILD / "libecompass.a"
    subprocess.run(
        [
            "cc",
            "-std=c99",
            "-Wall",
            "-Werror",
            f"-I{ROOT / 'c' / 'include'}",
            f"-I{tmp_path}",
            str(prog),
            str(lib),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
    )
    heading = float(subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout)
    assert min(heading, 360 - heading) < 0.05  # flat, facing north


@pytest.mark.parametrize(
    "content, extra, fragment",
    [
        ("mag_x_ut,mag_y_ut\n1,2\n", [], "missing columns mag_x_ut"),
        ("mag_x_ut,mag_y_ut,mag_z_ut\n1,2,3\n", ["--model", "10"], "needs 10"),
        ("mag_x_ut,mag_y_ut,mag_z_ut\n1,2,3\n", ["--model", "5"], "--model"),
        ("mag_x_ut,mag_y_ut,mag_z_ut\n1,2,x\n", [], "x"),
        ("mag_x_ut,mag_y_ut,mag_z_ut\n1,2,3\n", ["--format", "xml"], "--format"),
    ],
)
def test_calibrate_bad_input(content, extra, fragment, tmp_path, capsys):
    path = tmp_path / "in.csv"
    path.write_text(content)
    out = tmp_path / "cal.json"
    code, stdout, err = run(["calibrate"] + extra + [str(path), "-o", str(out)], capsys)
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err
    assert not out.exists()


def test_calibrate_refuses_a_forced_model_the_data_show_too_simple(tmp_path, capsys):
    """--model 7 on a hand-held log (tilt <= 75 deg, 0.5 uT) with
    off-diagonal soft iron: the diagonal fit passes every other bound, but
    leaves 3.2 deg of heading RMS on independent orientations. The default
    (aided) run must not accept it (exit 0): both paths refuse it like
    any refused fit: exit 1,
    the reason named, the forced numbers in the JSON with model 10 beside
    them, and no firmware export without --force."""
    from calib_peers import heading_rms_deg, scenario

    sc = scenario(
        "handheld",
        1000,
        np.random.default_rng([77, 2]),
        v_max_ut=300.0,
        noise_ut=0.5,
        w_scale=0.1,
        w_offdiag=0.05,
    )
    log = tmp_path / "handheld.csv"
    rows = np.column_stack([sc.accel_g, sc.mag_ut])
    log.write_text(
        "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n"
        + "".join(",".join(f"{x:.9g}" for x in r) + "\n" for r in rows)
    )
    for extra in ([], ["--no-aided"]):
        code, out, err = run(["calibrate", "--model", "7", *extra, str(log)], capsys)
        data = json.loads(out)
        assert code == 1 and data["model"] == 7 and not data["accepted"]
        assert "model_too_simple" in data["reasons"]
        assert [c["model"] for c in data["candidates"]][0] == 10
        assert (
            heading_rms_deg(
                "ned",
                sc.hard_iron_ut,
                sc.soft_iron,
                data["hard_iron_ut"],
                data["inv_soft_iron"],
                np.random.default_rng(1),
            )
            > 2.0
        )
        assert any("model_too_simple" in line for line in err.splitlines())
        assert "closest to acceptance: model 10" in err
    header = tmp_path / "ec_cal.h"
    code, out, err = run(
        ["calibrate", "--model", "7", "--format", "c", "-o", str(header), str(log)], capsys
    )
    assert code == 1 and not header.exists() and out == ""
    assert len(err.splitlines()) == 1 and "model_too_simple" in err
    code, _, err = run(
        ["calibrate", "--model", "7", "--format", "c", "--force", "-o", str(header), str(log)],
        capsys,
    )
    assert code == 1 and "NOT ACCEPTED (model_too_simple)" in header.read_text()
