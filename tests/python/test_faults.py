"""The CLI fault suite ("never crash, never lie").

Every case the fault campaign found, then generated bad inputs (hypothesis,
derandomized: a failure replays as it is). The contract: no traceback, no
stray warning, exit 0, 1 or 2; exit 2 with exactly one line on stderr and
an existing output file left as it was. Commands run in-process through
``main(argv)`` with warnings turned into errors (a warning then surfaces as
an "internal error", exit 70); a subprocess only where a signal, a pipe or
the real standard output is the point.
"""

import json
import os
import pathlib
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
import warnings

import numpy as np
import pytest
from cli_run import assert_contract, assert_refused, run
from generated_inputs import PRECIOUS, TOML_VALUES, check_generated, toml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ecompass
from ecompass import InputError, hal

AXES_HEADER = "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut"
RAW_HEADER = "accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"
POSE_HEADER = "pose," + RAW_HEADER


def cli_subprocess(args, **kw):
    return subprocess.run(
        [sys.executable, "-W", "error", "-m", "ecompass", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        **kw,
    )


def _sim_csv(path, n=300, seed=3, **kw):
    ecompass.simulate("ned", n=n, seed=seed, orientations="uniform", **kw).to_csv(path)
    return path


def _with_cell(src, dst, line, column, value):
    """A copy of CSV ``src`` with one cell (line 1 = the header) replaced."""
    lines = pathlib.Path(src).read_text().splitlines()
    col = lines[0].split(",").index(column)
    cells = lines[line - 1].split(",")
    cells[col] = value
    lines[line - 1] = ",".join(cells)
    pathlib.Path(dst).write_text("\n".join(lines) + "\n")
    return dst


# ---- one line, not a traceback; resource-hungry requests refused ----------


def test_output_naming_a_directory_is_refused(tmp_path, capsys):
    (tmp_path / "keep").write_text(PRECIOUS)
    assert_refused(
        run(["simulate", "--frame", "ned", "--n", 5, "-o", tmp_path], capsys), "is a directory"
    )
    assert [p.name for p in tmp_path.iterdir()] == ["keep"]


def _unwritable_dirs(tmp_path):
    """Folders even root cannot make a file in: sysfs, and a "folder" that
    is a regular file."""
    dirs = [pathlib.Path("/sys")] if os.path.isdir("/sys/kernel") else []
    plain = tmp_path / "plain"
    plain.write_text("x")
    dirs.append(plain)
    return dirs


def test_output_where_nothing_can_be_written(tmp_path, capsys):
    for folder in _unwritable_dirs(tmp_path):
        target = folder / "ecompass-fault-test.csv"
        assert_refused(
            run(["simulate", "--frame", "ned", "--n", 5, "-o", target], capsys),
            str(target),
            "cannot write",
        )
        assert not target.exists()


def test_output_in_an_immutable_folder(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    if subprocess.run(["chattr", "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i not supported here")
    try:
        assert_refused(
            run(["simulate", "--frame", "ned", "--n", 5, "-o", folder / "x.csv"], capsys),
            "cannot write",
        )
    finally:
        subprocess.run(["chattr", "-i", str(folder)])
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "--frame", "ned", "--n", "10000000000000"], "--n"),  # was MemoryError
        (["simulate", "--frame", "ned", "--n", "9223372036854775808"], "--n"),  # was ValueError
        (["simulate", "--frame", "ned", "--n", "10000001"], "10000000"),  # the limit, named
        (["export-vectors", "--scenario", "ned-euler", "--n", "100000000"], "--n"),  # ran > 3 min
        (["validate", "--timeout-s", "nan", "--ecompass-cmd", "cat"], "--timeout-s"),
        (["validate", "--timeout-s", "inf", "--ecompass-cmd", "cat"], "--timeout-s"),
    ],
)
def test_huge_or_meaningless_numbers_refused_up_front(argv, fragment, capsys):
    start = time.monotonic()
    assert_refused(run(argv, capsys), fragment)
    assert time.monotonic() - start < 5


def _suite(tmp_path, body):
    path = tmp_path / "suite.toml"
    path.write_text(body)
    return path


SCENARIO = '[[scenario]]\nname = "s"\nkind = "ecompass"\nn = 20\n'


@pytest.mark.parametrize(
    "body, fragment",
    [
        ('[[scenario]]\nname = "s"\nhard_iron_ut = 5\n', "hard_iron_ut"),
        ('[[scenario]]\nname = "s"\ntags = 5\n', "tags"),
        ("[[scenario]]\nname = 5\n", "name"),
        ('defaults = 5\n[[scenario]]\nname = "s"\n', "defaults"),
        ('[[scenario]]\nname = "s"\ndegenerate = -5\n', "degenerate"),
        ('[[scenario]]\nname = "s"\nsoft_iron = [[1, 0, 0], [0, 1], [0, 0, 1]]\n', "soft_iron"),
        ('[[scenario]]\nname = "s"\nsoft_iron = [[1, 0, 0], [0, 0, 0], [0, 0, 1]]\n', "soft_iron"),
        ('[[scenario]]\nname = "s"\nfield_ut = "strong"\n', "field_ut"),
        ('[[scenario]]\nname = "s"\nfield_ut = -50\n', "field_ut"),
        ('[[scenario]]\nname = "s"\nseed = -1\n', "seed"),
        ('[[scenario]]\nname = "s"\nn = 2000000000\n', "n must be"),  # was OOM-killed at 23.7 GB
        ('[[scenario]]\nname = "s"\nn = 20\ndegenerate = 2000000000\n', "degenerate"),
        ("scenario = [1, 2]\n", "table"),
    ],
)
def test_suite_fields_of_wrong_type_or_range(body, fragment, tmp_path, capsys):
    assert_refused(
        run(["validate", "--suite", _suite(tmp_path, body)], capsys), "suite.toml", fragment
    )


@pytest.mark.parametrize("option", ["--calibration", "--accel-calibration"])
def test_calibration_json_nested_too_deep(option, tmp_path, capsys):
    cal = tmp_path / "deep.json"
    cal.write_text("[" * 100_000 + "]" * 100_000)
    log = tmp_path / "in.csv"
    log.write_text(AXES_HEADER + "\n0,0,1,30,0,40\n")
    assert_refused(
        run(["heading", "--frame", "ned", option, cal, log], capsys), "deep.json", "nested"
    )


NOT_UTF8 = "import sys; sys.stdin.read(); sys.stdout.buffer.write({!r})"


@pytest.mark.parametrize(
    "option, kind, payload",
    [
        ("--ecompass-cmd", "ecompass", b"heading_deg\n\xff\xfe\n"),
        ("--calibration-cmd", "calibration", b'{"hard_iron_ut": [0, 0, 0], "x": "\xff"}'),
        ("--calibration-cmd", "calibration", b"[" * 100_000 + b"]" * 100_000),
    ],
)
def test_external_command_printing_garbage_fails_its_scenario(
    option, kind, payload, tmp_path, capsys
):
    script = tmp_path / "algo.py"
    script.write_text(NOT_UTF8.format(payload))
    suite = _suite(tmp_path, f'[[scenario]]\nname = "s"\nkind = "{kind}"\nn = 20\n')
    code, out, err = run(
        ["validate", "--suite", suite, "--json", option, f"{sys.executable} {script}"], capsys
    )
    assert_contract(code, err)
    assert code == 1
    failure = json.loads(out)["scenarios"][0]["failures"][0]
    assert "malformed output" in failure


# ---- the output path is written, not replaced ------------------------------


def test_output_through_a_symlink_keeps_the_link(tmp_path, capsys):
    target = tmp_path / "real.csv"
    target.write_text(PRECIOUS)
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    assert run(["simulate", "--frame", "ned", "--n", 3, "-o", link], capsys)[0] == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text().startswith("roll_deg,")
    dangling = tmp_path / "dangling.csv"
    dangling.symlink_to(tmp_path / "new.csv")
    assert run(["simulate", "--frame", "ned", "--n", 3, "-o", dangling], capsys)[0] == 0
    assert dangling.is_symlink() and (tmp_path / "new.csv").read_text().startswith("roll_deg,")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "dangling.csv",
        "link.csv",
        "new.csv",
        "real.csv",
    ]


def test_output_dash_is_standard_output_and_empty_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(["simulate", "--frame", "ned", "--n", 2, "-o", "-"], capsys)
    assert code == 0 and len(out.splitlines()) == 3 and err == ""
    log = _sim_csv(tmp_path / "sim.csv", n=40)
    code, out, err = run(["calibrate", log, "-o", "-"], capsys)
    assert code in (0, 1) and "hard_iron_ut" in json.loads(out) and err == ""
    for argv in (["simulate", "--frame", "ned", "--n", 2], ["calibrate", log]):
        assert_refused(run(argv + ["-o", ""], capsys), "empty file name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.csv"]


def test_output_to_a_fifo_is_written_into_it(tmp_path, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    code = run(["simulate", "--frame", "ned", "--n", 4, "-o", fifo], capsys)[0]
    reader.join(60)  # a hang guard: it returns once the writer closed
    assert code == 0 and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert got and len(got[0].splitlines()) == 5
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]


def _char_device(path, minor):
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device node here: {exc}")


def test_output_to_character_devices_writes_through(tmp_path, capsys):
    # Our own /dev/null (1, 3) and /dev/full (1, 7): the real ones stay untouched.
    null, full = tmp_path / "null", tmp_path / "full"
    _char_device(null, 3)
    _char_device(full, 7)
    assert run(["simulate", "--frame", "ned", "--n", 3, "-o", null], capsys)[0] == 0
    assert_refused(
        run(["calibrate", _sim_csv(tmp_path / "sim.csv"), "-o", full], capsys), "No space left"
    )
    for dev in (null, full):
        assert stat.S_ISCHR(os.lstat(dev).st_mode), dev
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full", "null", "sim.csv"]


@pytest.mark.parametrize("name", ["/dev/stdout", "/proc/self/fd/1"])
def test_output_to_standard_output_by_name(name, tmp_path):
    # Redirected to a regular file: the bytes go into that same file (inode).
    out = tmp_path / "captured.csv"
    with open(out, "w") as f:
        inode = os.fstat(f.fileno()).st_ino
        proc = subprocess.run(
            [
                sys.executable,
                "-W",
                "error",
                "-m",
                "ecompass",
                "simulate",
                "--frame",
                "ned",
                "--n",
                "3",
                "-o",
                name,
            ],
            stdout=f,
            stderr=subprocess.PIPE,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 0 and proc.stderr == ""
    assert os.stat(out).st_ino == inode and len(out.read_text().splitlines()) == 4
    assert os.path.islink("/dev/stdout")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_signal_during_the_write_leaves_no_temporary_file(sig, tmp_path):
    out = tmp_path / "out.csv"
    out.write_text(PRECIOUS)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "ecompass",
            "simulate",
            "--frame",
            "ned",
            "--n",
            "3000000",
            "-o",
            str(out),
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not any(p.name.endswith(".tmp") for p in tmp_path.iterdir()):
            assert proc.poll() is None and time.monotonic() < deadline, "never started writing"
            time.sleep(0.01)
        proc.send_signal(sig)
        proc.wait(30)
    finally:
        proc.kill()
    assert proc.returncode == -sig  # ended by the signal, as without the handler
    assert "Traceback" not in proc.stderr.read()
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]
    assert out.read_text() == PRECIOUS


#: Asynchronous signals whose default action ends the process.
ENDING_SIGNALS = [
    signal.SIGTERM,
    signal.SIGHUP,
    signal.SIGQUIT,
    signal.SIGUSR1,
    signal.SIGUSR2,
    signal.SIGALRM,
]

# Runs the CLI with os.open wrapped: once the temporary file exists, and
# before its descriptor is returned, another thread sends the process a
# signal. Its Python handler then runs in the main thread right there: the
# moment a process-directed signal taken by a NumPy or OpenBLAS thread can
# reach, whatever the main thread blocks.
_SIGNAL_AT_CREATION = """
import os, signal, sys, threading
real_open = os.open
def open_then_signal(path, flags, *args, **kwargs):
    fd = real_open(path, flags, *args, **kwargs)
    if flags & os.O_CREAT and os.fspath(path).endswith(".tmp"):
        other = threading.Thread(target=os.kill, args=(os.getpid(), int(sys.argv[1])))
        other.start()
        other.join()
    return fd
os.open = open_then_signal
from ecompass.cli import main
sys.exit(main(sys.argv[2:]))
"""


def _no_core_dump():
    import resource

    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


@pytest.mark.parametrize("sig", ENDING_SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_signal_handled_as_the_temporary_file_is_created_removes_it(sig, tmp_path):
    out = tmp_path / "out.csv"
    out.write_text(PRECIOUS)
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            _SIGNAL_AT_CREATION,
            str(int(sig)),
            "simulate",
            "--frame",
            "ned",
            "--n",
            "10",
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_no_core_dump,
    )
    assert proc.returncode == -sig, proc.stderr
    assert "Traceback" not in proc.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]
    assert out.read_text() == PRECIOUS


def test_signals_at_random_moments_leave_the_old_file_or_the_whole_new_one(tmp_path):
    """Another process signals runs of an -o write at random moments of
    their life (start-up, simulation, file creation, writing, rename),
    drawn over the duration of a clean run measured here, under the
    machine's load of the moment (shortened when a run ends before its
    signal: the load fell): each run ends by the signal or succeeds,
    and leaves the old file or the complete new one, never a temporary file."""
    import random

    rng = random.Random(20261222)  # replayable draws
    argv = [
        sys.executable,
        "-m",
        "ecompass",
        "simulate",
        "--frame",
        "ned",
        "--n",
        "30000",
        "--seed",
        "5",
        "-o",
    ]
    reference = tmp_path / "reference.csv"
    start = time.monotonic()
    subprocess.run(argv + [str(reference)], check=True, timeout=300)
    took_s = time.monotonic() - start
    whole = reference.read_bytes()
    folder = tmp_path / "out"
    folder.mkdir()
    out = folder / "out.csv"
    ended = {0: 0, "signal": 0}
    for trial in range(2 * len(ENDING_SIGNALS)):
        sig = ENDING_SIGNALS[trial % len(ENDING_SIGNALS)]
        out.write_text(PRECIOUS)
        proc = subprocess.Popen(
            argv + [str(out)], stderr=subprocess.PIPE, text=True, preexec_fn=_no_core_dump
        )
        delay_s = rng.uniform(0.0, 1.2 * took_s)
        time.sleep(delay_s)
        proc.send_signal(sig)
        err = proc.communicate(timeout=300)[1]
        assert proc.returncode in (0, -sig), err
        assert "Traceback" not in err
        assert [p.name for p in folder.iterdir()] == ["out.csv"], (trial, sig)
        assert out.read_bytes() in (PRECIOUS.encode(), whole), (trial, sig)
        ended["signal" if proc.returncode else 0] += 1
        if proc.returncode == 0:  # it took less than delay_s: the load fell, so the draws do
            took_s = min(took_s, delay_s)
    assert ended["signal"] >= 1, ended  # the draws reached into the runs


# ---- ragged rows, duplicated columns, complex input -----------------------


@pytest.mark.parametrize(
    "command", [["heading", "--frame", "ned"], ["calibrate"], ["hal", "detect"]]
)
def test_decimal_comma_row_is_refused_with_its_line(command, tmp_path, capsys):
    src = _sim_csv(tmp_path / "sim.csv")
    lines = src.read_text().splitlines()
    lines[6] = lines[6].replace(".", ",", 1)  # line 7 of the file
    src.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    out.write_text(PRECIOUS)
    assert_refused(run(command + [src, "-o", out], capsys), "line 7", "18 fields", "17")
    assert out.read_text() == PRECIOUS


def test_short_and_long_rows_refused_in_hal_solve_and_angles(tmp_path, capsys):
    poses = tmp_path / "poses.csv"
    poses.write_text(POSE_HEADER + "\nx_down,1,0,0,5,1,1\nx_up,-1,0,0,-5,1,1,7\n")
    assert_refused(run(["hal", "solve", "--frame", "ned", poses], capsys), "line 3", "8 fields")
    angles = tmp_path / "angles.csv"
    angles.write_text("roll_deg,pitch_deg,yaw_deg\n1,2,3\n1,2,3,4\n")
    assert_refused(run(["simulate", "--frame", "ned", "--angles", angles], capsys), "line 3")


def test_duplicated_column_is_refused_by_name(tmp_path, capsys):
    src = _sim_csv(tmp_path / "sim.csv")
    text = src.read_text()
    src.write_text(text.replace("roll_deg", "mag_x_ut", 1))
    for command in (["heading", "--frame", "ned"], ["calibrate"]):
        assert_refused(run(command + [src], capsys), "'mag_x_ut'", "twice")


def test_complex_cells_refused(tmp_path, capsys):
    src = _with_cell(_sim_csv(tmp_path / "sim.csv"), tmp_path / "c.csv", 4, "mag_y_ut", "1+2j")
    for command in (["heading", "--frame", "ned"], ["calibrate"], ["hal", "detect"]):
        assert_refused(run(command + [src], capsys), "1+2j")


SIM = ecompass.simulate("ned", n=60, seed=1, orientations="uniform")
A, M = SIM.accel_g.astype(float), SIM.mag_ut.astype(float)
Z = np.complex128(1 + 1j)
COMPLEX_CALLS = {
    "accel": lambda: ecompass.attitude("ned", A + 1j, M),
    "mag": lambda: ecompass.attitude("ned", A, M * Z),
    "declination_deg": lambda: ecompass.attitude("ned", A, M, declination_deg=Z),
    "counts per unit": lambda: ecompass.attitude("ned", A, M, counts_per_ut=Z),
    "hard_iron_ut": lambda: ecompass.attitude(
        "ned", A, M, calibration={"hard_iron_ut": [Z, 0, 0], "inv_soft_iron": np.eye(3)}
    ),
    "accel ": lambda: ecompass.tilt("ned", A * Z),
    "mag_ut": lambda: ecompass.calibrate(M + 1j),
    " accel": lambda: ecompass.calibrate(M, accel=A * Z),
    "field_ut": lambda: ecompass.calibrate(M, field_ut=Z),
    "counts_per_ut": lambda: ecompass.calibrate(M, counts_per_ut=Z),
    "accel  ": lambda: ecompass.magcal.dip_figures(A * Z, M),
    "data": lambda: hal.apply("+y,-x,+z", A * Z),
    " mag_ut": lambda: hal.detect(A, M * Z),
    "pose 'x_down'": lambda: hal.solve("ned", {p: [Z, 0, 0, 0, 0, 0] for p in hal.POSES}),
    "soft_iron": lambda: ecompass.simulate("ned", n=3, soft_iron=np.eye(3) * Z),
    " hard_iron_ut": lambda: ecompass.simulate("ned", n=3, hard_iron_ut=[Z, 0, 0]),
    "inclination_deg": lambda: ecompass.simulate("ned", n=3, inclination_deg=Z),
    "roll_deg": lambda: ecompass.simulate("ned", roll_deg=[Z], pitch_deg=[0], yaw_deg=[0]),
}


@pytest.mark.parametrize("argument", list(COMPLEX_CALLS))
def test_complex_input_refused_naming_the_argument(argument):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match="complex") as info:
            COMPLEX_CALLS[argument]()
    assert argument.strip() in str(info.value)


# ---- beyond float32 is non-finite, like inf and NaN ------------------------


@pytest.mark.parametrize("value", ["1e39", "-3.5e38"])
def test_beyond_float32_dropped_like_inf_in_calibrate(value, tmp_path, capsys):
    src = _sim_csv(tmp_path / "sim.csv", hard_iron_ut=(20, 30, -10))
    outs = []
    for bad in (value, "inf", "nan"):
        path = _with_cell(src, tmp_path / f"{bad}.csv", 6, "mag_x_ut", bad)
        code, out, err = run(["calibrate", path], capsys)
        assert code == 0 and err == ""
        outs.append(json.loads(out))
    assert outs[0]["n_dropped"] == 1
    assert outs[0] == outs[1] == outs[2]


def test_beyond_float32_in_hal_detect_and_heading_like_inf(tmp_path, capsys):
    sim = ecompass.simulate(
        "ned",
        n=400,
        seed=5,
        orientations="uniform",
        hard_iron_ut=(50, 0, 0),
        mag_hal=["-y", "+x", "+z"],
        accel_hal=["+x", "+y", "+z"],
    )
    base = tmp_path / "log.csv"
    names = [f"{s}_{a}_counts" for s in ("accel", "mag") for a in "xyz"]
    cols = sim.columns()
    np.savetxt(
        base,
        np.column_stack([cols[n] for n in names]),
        fmt="%d",
        delimiter=",",
        header=RAW_HEADER,
        comments="",
    )
    results = []
    for bad in ("1e39", "inf"):
        path = _with_cell(base, tmp_path / f"d{bad}.csv", 9, "mag_z", bad)
        code, out, err = run(["hal", "detect", path], capsys)
        assert code == 0 and err == ""
        results.append(json.loads(out))
    assert results[0] == results[1] and results[0]["n_dropped"] == 1
    assert results[0]["mag"] == ["-y", "+x", "+z"]
    sim_csv = _sim_csv(tmp_path / "sim.csv")
    statuses = []
    for bad in ("1e39", "inf"):
        path = _with_cell(sim_csv, tmp_path / f"h{bad}.csv", 3, "accel_y_g", bad)
        code, out, err = run(["heading", "--frame", "ned", path], capsys)
        assert code == 0 and err == ""
        statuses.append(out.splitlines()[2].split(",")[-1])
    assert statuses == ["nonfinite", "nonfinite"]


@pytest.mark.parametrize("bad", ["1e39", "inf", "nan"])
def test_beyond_float32_in_hal_solve_refused_like_inf(bad, tmp_path, capsys):
    rows = {
        "x_down": (1, 0, 0, 5, 1, 1),
        "x_up": (-1, 0, 0, -5, 1, 1),
        "y_down": (0, 1, 0, 1, 5, 1),
        "y_up": (0, -1, 0, 1, -5, 1),
        "z_down": (0, 0, 1, 1, 1, 5),
        "z_up": (0, 0, -1, 1, 1, -5),
    }
    lines = [POSE_HEADER] + [p + "," + ",".join(map(str, v)) for p, v in rows.items()]
    lines[3] = lines[3].replace(",1,", f",{bad},", 1)  # a y_down reading
    path = tmp_path / "poses.csv"
    path.write_text("\n".join(lines) + "\n")
    assert_refused(run(["hal", "solve", "--frame", "ned", path], capsys), "'y_down'", "finite")


def test_no_warning_reaches_stderr_of_a_real_process(tmp_path):
    src = _with_cell(_sim_csv(tmp_path / "sim.csv"), tmp_path / "big.csv", 6, "mag_x_ut", "1e39")
    proc = cli_subprocess(["calibrate", src, "-o", tmp_path / "cal.json"])
    assert proc.returncode == 0
    assert len(proc.stderr.splitlines()) == 1 and "1 row dropped" in proc.stderr, proc.stderr


# ---- every number range-checked before the core ----------------------------


def _log(tmp_path):
    return _sim_csv(tmp_path / "sim.csv", n=60)


BAD_OPTIONS = [
    (["calibrate", "LOG"], "--static-window", ["-1", "4294967299", "10001", "1.5", "x"]),
    (["simulate", "--frame", "ned", "--n", "3"], "--seed", ["-1", str(2**64), "1e3"]),
    (["simulate", "--frame", "ned"], "--n", ["-1", "2.5", "1e3", str(2**63)]),
    (["simulate", "--frame", "ned", "--n", "3"], "--field-ut", ["nan", "inf", "0", "-5", "2e6"]),
    (["simulate", "--frame", "ned", "--n", "3"], "--inclination-deg", ["nan", "91", "-inf"]),
    (["simulate", "--frame", "ned", "--n", "3"], "--accel-noise-g", ["nan", "-0.1", "inf"]),
    (["simulate", "--frame", "ned", "--n", "3"], "--mag-noise-ut", ["nan", "-1", "inf"]),
    (["simulate", "--frame", "ned", "--n", "3"], "--counts-per-g", ["nan", "0", "inf"]),
    (["heading", "--frame", "ned", "LOG"], "--declination-deg", ["nan", "inf", "181"]),
    (["heading", "--frame", "ned", "LOG"], "--counts-per-ut", ["nan", "-1", "inf"]),
    (["calibrate", "LOG"], "--field-ut", ["nan", "0", "-50", "inf"]),
    (["validate"], "--timeout-s", ["nan", "inf", "0", "-1", "1e9"]),
    (["validate"], "--max-heading-rms-deg", ["nan", "-1"]),
    (["validate"], "--max-false-flags", ["-1", "1.5", "nan"]),
    (["validate"], "--min-degenerate-flagged-pct", ["101", "nan", "-1"]),
    (["export-vectors", "--scenario", "ned-euler"], "--n", ["0", "-1", "100000000"]),
]


@pytest.mark.parametrize(
    "argv, option, values", BAD_OPTIONS, ids=[f"{a[0]}{o}" for a, o, _ in BAD_OPTIONS]
)
def test_numeric_options_range_checked(argv, option, values, tmp_path, capsys):
    log = _log(tmp_path)
    argv = [str(log) if a == "LOG" else a for a in argv]
    for value in values:
        assert_refused(run(argv + [f"{option}={value}"], capsys), option, repr(value))


def test_limits_hold_in_the_api_too():
    from ecompass.scenarios import Scenario
    from ecompass.validate import validate
    from ecompass.vectors import export_header

    start = time.monotonic()
    with pytest.raises(InputError, match="n must be"):
        validate(suite=[Scenario("huge", n=2_000_000_000)])
    with pytest.raises(InputError, match="samples per call"):
        ecompass.simulate("ned", n=10**13)
    for bad in (0, 10**8, 2.5):
        with pytest.raises(InputError, match="n: expected an integer"):
            export_header(Scenario("s"), bad)
    with pytest.raises(InputError, match="mapping"):
        hal.apply(5, A)
    assert time.monotonic() - start < 5


@pytest.mark.parametrize("command", [["heading", "--frame", "ned"], ["calibrate"]])
@pytest.mark.parametrize("scale", ["--counts-per-g", "--counts-per-ut"])
def test_tiny_counts_scale_overflows_quietly(command, scale, tmp_path, capsys):
    # counts / 1e-300 is beyond float32 (and float64): non-finite, no warning
    sim = ecompass.simulate("ned", n=40, seed=2, orientations="uniform")
    log = tmp_path / "counts.csv"
    names = [f"{s}_{a}_counts" for s in ("accel", "mag") for a in "xyz"]
    np.savetxt(
        log,
        np.column_stack([sim.accel_counts, sim.mag_counts]),
        fmt="%d",
        delimiter=",",
        header=",".join(names),
        comments="",
    )
    code, out, err = run(command + [f"{scale}=1e-300", log], capsys)
    assert_contract(code, err)
    if command[0] == "heading":
        assert code == 0 and all(line.endswith(",nonfinite") for line in out.splitlines()[1:])
    else:
        assert code == 2 and "no usable rows" in err


def test_static_window_range_in_the_api():
    from ecompass._arrays import MAX_STATIC_WINDOW

    for bad in (-1, 2**32 + 3, 1.0, 2.5, True, MAX_STATIC_WINDOW + 1):
        with pytest.raises(InputError, match="static_window"):
            ecompass.calibrate(M, accel=A, static_window=bad)
        # the same check for every function taking the window (these two
        # truncated 2.5, took True as 1 and any size below 2**32)
        with pytest.raises(InputError, match="static_window"):
            ecompass.dip_figures(A, M, static_window=bad)
        with pytest.raises(InputError, match="static_window"):
            ecompass.calibrate_accel(A, static_window=bad)


# ---- hal detect never claims success on garbage ---------------------------


def test_hal_detect_constant_magnetometer_is_not_a_success(tmp_path, capsys):
    rng = np.random.default_rng(1)
    acc = np.column_stack(
        [rng.normal(0, 0.3, 200), rng.normal(0, 0.3, 200), 1 + rng.normal(0, 0.3, 200)]
    )
    path = tmp_path / "const.csv"
    np.savetxt(
        path,
        np.column_stack([acc, np.tile([30.0, 0, 40], (200, 1))]),
        delimiter=",",
        header=RAW_HEADER,
        comments="",
    )
    code, out, err = run(["hal", "detect", path], capsys)
    assert_contract(code, err)
    assert code == 1 and not json.loads(out)["determined"] and json.loads(out)["mag"] is None


def test_hal_detect_huge_finite_values_find_the_mapping():
    # Scaled by 1e30 the angles are the same, so is the answer (was IndexError).
    sim = ecompass.simulate("ned", n=400, seed=5, orientations="uniform", mag_noise_ut=0.2)
    relative = ["-y", "+x", "+z"]
    mag_raw = hal.apply(relative, sim.mag_ut, inverse=True).astype(float)
    identity = {"hard_iron_ut": [0, 0, 0], "inv_soft_iron": np.eye(3)}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = hal.detect(sim.accel_g * 1e30, mag_raw * 1e30, calibration=identity)
    assert result["mag"] == relative and result["determined"]


def test_hal_detect_two_zero_spreads_are_undetermined():
    # The field never changes direction relative to gravity: every mapping fits.
    acc = np.tile([0.0, 0.0, 1.0], (50, 1))
    mag = np.tile([20.0, 0.0, 40.0], (50, 1))
    result = hal.detect(
        acc, mag, calibration={"hard_iron_ut": [0, 0, 0], "inv_soft_iron": np.eye(3)}
    )
    assert not result["determined"] and result["mag"] is None and result["margin"] is None


def test_hal_detect_on_a_still_log_is_exit_1_with_strict_json(tmp_path, capsys):
    # A board that never moves: the core says undetermined; the CLI answers
    # exit 1 with standard JSON (no Infinity/NaN), and --format c writes nothing.
    rows = ["accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut"]
    rows += ["0,0,1,20,0,40"] * 50
    log = tmp_path / "still.csv"
    log.write_text("\n".join(rows) + "\n")
    code, out, err = run(["hal", "detect", str(log)], capsys)
    assert code == 1
    result = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))
    assert result["determined"] is False and result["mag"] is None and result["reason"]
    dest = tmp_path / "map.h"
    code, out, err = run(["hal", "detect", "--format", "c", "-o", str(dest), str(log)], capsys)
    assert code == 1 and not dest.exists() and len(err.splitlines()) == 1


# ---- the last-resort guard, interrupts, pipes -----------------------------------------


def test_an_unexpected_exception_is_one_line_and_exit_70(monkeypatch, capsys):
    def boom(*args, **kwargs):
        raise RuntimeError("synthetic\nfailure")

    monkeypatch.setattr("ecompass.cli_simulate.simulate", boom)
    code, out, err = run(["simulate", "--frame", "ned", "--n", 3], capsys)
    assert code == 70 and out == ""
    assert len(err.splitlines()) == 1 and "internal error: RuntimeError" in err and "report" in err


def test_keyboard_interrupt_is_one_line_and_exit_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("ecompass.cli_simulate.simulate", interrupted)
    code, out, err = run(["simulate", "--frame", "ned", "--n", 3], capsys)
    assert code == 130 and err == "ecompass: interrupted\n"


def test_memory_error_is_one_line(monkeypatch, capsys):
    def hungry(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr("ecompass.cli_simulate.simulate", hungry)
    assert_refused(run(["simulate", "--frame", "ned", "--n", 3], capsys), "memory")


def test_closed_pipe_is_quiet():
    proc = subprocess.Popen(
        [sys.executable, "-m", "ecompass", "simulate", "--frame", "ned", "--n", "200000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(60) == 0 and err == b""


def _ecompass_in(cwd, argv, redirect="", **kw):
    """The CLI as a shell runs it, with a redirection such as '<&-' or '>&-'
    (descriptors closed as a daemon or a cron job may start)."""
    return subprocess.run(
        [
            "sh",
            "-c",
            f'exec "$@" {redirect}',
            "sh",
            sys.executable,
            "-m",
            "ecompass",
            *map(str, argv),
        ],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        **kw,
    )


def _failing_cases(tmp_path):
    """(argv, the verdict's status) of commands that fail a check or refuse
    input after a start, in tmp_path."""
    one = _sim_csv(tmp_path / "one.csv", n=1)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text(_sim_csv(tmp_path / "sim.csv").read_text() + "1,2,3\n")
    suite = tmp_path / "suite.toml"
    suite.write_text(
        '[[scenario]]\nname = "s"\nkind = "ecompass"\nframe = "ned"\nn = 50\naccel_noise_g = 0.01\n'
    )
    return [
        (["validate", "--suite", suite, "--max-heading-rms-deg", "0"], 1),
        (["inspect", one], 1),
        (["heading", "--frame", "ned", "--follow", ragged], 2),
        (["simulate", "--frame", "ned", "--n", 100000], 0),
    ]


def test_a_closed_output_pipe_keeps_the_verdicts_status(tmp_path):
    """The reader gone before the first byte (``| head`` that has what it
    wanted, ``| grep -q``): the status is the one the same command gives
    with its output read to the end, and nothing is printed."""
    for argv, verdict in _failing_cases(tmp_path):
        read_all = subprocess.run(
            [sys.executable, "-m", "ecompass", *map(str, argv)],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert read_all.returncode == verdict, read_all.stderr
        reader, writer = os.pipe()
        os.close(reader)
        try:
            closed = subprocess.run(
                [sys.executable, "-m", "ecompass", *map(str, argv)],
                cwd=tmp_path,
                stdout=writer,
                stderr=subprocess.PIPE,
                text=True,
                timeout=120,
            )
        finally:
            os.close(writer)
        assert closed.returncode == verdict, (argv, closed.stderr)
        assert "Traceback" not in closed.stderr and "Exception ignored" not in closed.stderr
        assert closed.stderr == read_all.stderr, argv


CLOSED_STDIN_FORMS = [
    ["heading", "--frame", "ned", "-"],
    ["calibrate", "-"],
    ["calibrate", "--live", "-"],
    ["simulate", "--frame", "ned", "--angles", "-"],
    ["hal", "solve", "--frame", "ned", "-"],
    ["hal", "solve", "--live", "--frame", "ned", "-"],
    ["inspect", "-"],
]
CLOSED_STDOUT_FORMS = [
    ["simulate", "--frame", "ned", "--n", 10],
    ["heading", "--frame", "ned", "sim.csv"],
    ["heading", "--frame", "ned", "--follow", "sim.csv"],
    ["validate", "--only", "ecompass", "--frame", "ned"],
    ["calibrate", "--live", "sim.csv"],
    ["presets"],
]


@pytest.mark.parametrize(
    "argv, redirect, stream",
    [(a, "<&-", "input") for a in CLOSED_STDIN_FORMS]
    + [(a, ">&-", "output") for a in CLOSED_STDOUT_FORMS],
)
def test_a_closed_standard_stream_is_one_line_and_exit_2(argv, redirect, stream, tmp_path):
    _sim_csv(tmp_path / "sim.csv")
    done = _ecompass_in(tmp_path, argv, redirect)
    assert done.returncode == 2, done.stderr
    assert (
        done.stderr.splitlines() == [done.stderr.strip()]
        and done.stderr.startswith("ecompass: error: ")
        and f"standard {stream} is closed" in done.stderr
    )
    # with stderr closed too: the same status, and nothing anywhere
    quiet = _ecompass_in(tmp_path, argv, redirect + " 2>&-")
    assert quiet.returncode == 2 and quiet.stdout == "" and quiet.stderr == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.csv"]


def test_closed_standard_output_with_o_writes_the_file(tmp_path):
    done = _ecompass_in(tmp_path, ["simulate", "--frame", "ned", "--n", 10, "-o", "x.csv"], ">&-")
    assert done.returncode == 0 and done.stderr == ""
    assert len((tmp_path / "x.csv").read_text().splitlines()) == 11


def test_closed_stderr_keeps_diagnostics_out_of_the_output(tmp_path):
    """A log in another style gets one summary line on stderr; with stderr
    closed it is dropped, never written into the CSV on stdout."""
    lines = _sim_csv(tmp_path / "sim.csv").read_text().splitlines()
    (tmp_path / "upper.csv").write_text("\n".join([lines[0].upper()] + lines[1:]) + "\n")
    seen = _ecompass_in(tmp_path, ["heading", "--frame", "ned", "upper.csv"])
    assert seen.returncode == 0 and len(seen.stderr.splitlines()) == 1  # the summary exists
    done = _ecompass_in(tmp_path, ["heading", "--frame", "ned", "upper.csv"], "2>&-")
    assert done.returncode == 0 and done.stdout == seen.stdout
    assert done.stdout.startswith("roll_deg,")
    cal = _ecompass_in(tmp_path, ["calibrate", "upper.csv"], "2>&-")
    assert cal.returncode in (0, 1) and "hard_iron_ut" in json.loads(cal.stdout)


def test_validate_report_with_an_empty_name_is_refused_before_the_run(capsys):
    code, out, err = run(["validate", "--report", ""], capsys)
    assert_refused((code, out, err), "empty file name")
    assert out == ""  # refused up front: no scenario ran


@pytest.mark.parametrize(
    "target, fragment", [("folder", "is a directory"), ("missing/cal.json", "does not exist")]
)
def test_calibrate_live_checks_its_output_before_the_session(target, fragment, tmp_path):
    """The check comes before any sample is read: with a source that never
    ends (a pipe kept open) the command still ends, refusing the path."""
    (tmp_path / "folder").mkdir()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "ecompass",
            "calibrate",
            "--live",
            "-",
            "-o",
            str(tmp_path / target),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        code = proc.wait(timeout=120)  # a hang guard: the source stays open
    finally:
        proc.kill()
        proc.stdin.close()
    err = proc.stderr.read()
    assert code == 2 and err.splitlines() == [err.strip()] and fragment in err, err


def test_write_csv_refuses_columns_of_unequal_lengths_and_keeps_the_file(tmp_path):
    """A row takes one value of each column: columns of unequal lengths are
    a caller's error (ValueError), not a CSV cut to the shortest one, and the
    file already there stays as it was."""
    from ecompass.csvio import write_csv

    out = tmp_path / "out.csv"
    out.write_text(PRECIOUS)
    with pytest.raises(ValueError):
        write_csv(out, ["a", "b"], [np.arange(3.0), np.arange(2.0)], ["%g", "%g"])
    assert out.read_text() == PRECIOUS
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_output_through_proc_cwd_is_replaced_atomically(tmp_path):
    """/proc/self/cwd/NAME is an ordinary path to a regular file: replaced
    by rename (a new inode), as -o NAME is; only descriptor names
    (/proc/self/fd/N, /dev/fd/N, /dev/stdout) are written directly."""
    out = tmp_path / "out.csv"
    out.write_text(PRECIOUS)
    inode = out.stat().st_ino
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "ecompass",
            "simulate",
            "--frame",
            "ned",
            "--n",
            "5",
            "-o",
            "/proc/self/cwd/out.csv",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert out.stat().st_ino != inode and len(out.read_text().splitlines()) == 6
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]
    # a signal as the temporary file appears leaves the old file whole
    out.write_text(PRECIOUS)
    killed = subprocess.run(
        [
            sys.executable,
            "-c",
            _SIGNAL_AT_CREATION,
            str(int(signal.SIGTERM)),
            "simulate",
            "--frame",
            "ned",
            "--n",
            "5",
            "-o",
            "/proc/self/cwd/out.csv",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert killed.returncode == -signal.SIGTERM, killed.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"] and out.read_text() == PRECIOUS


@pytest.mark.parametrize(
    "user, owner, mode, shell_writes",
    [
        ("nobody", "nobody", 0o444, False),  # the user's own read-only file
        ("nobody", "root", 0o644, False),  # another user's file in the user's folder
        ("nobody", "nobody", 0o644, True),
        ("nobody", "root", 0o666, True),  # another's, writable by all
        ("root", "nobody", 0o444, True),
    ],
)  # root passes permission bits, in the shell too
def test_output_is_refused_exactly_where_the_shells_redirection_is(user, owner, mode, shell_writes):
    """The shell is the oracle: ': > FILE' run as the same user on a twin
    file decides whether -o FILE may replace it."""
    import pwd
    import shutil

    if os.geteuid() != 0 or not shutil.which("setpriv"):
        pytest.skip("needs root and setpriv to act as another user")
    as_user = (
        [] if user == "root" else ["setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups"]
    )
    folder = pathlib.Path(tempfile.mkdtemp(prefix="ecompass-perm-"))
    try:
        nobody = pwd.getpwnam("nobody")
        os.chown(folder, nobody.pw_uid, nobody.pw_gid)
        os.chmod(folder, 0o755)
        for name in ("shell.csv", "ours.csv"):
            f = folder / name
            f.write_text(PRECIOUS)
            uid = 0 if owner == "root" else nobody.pw_uid
            os.chown(f, uid, 0 if owner == "root" else nobody.pw_gid)
            os.chmod(f, mode)
        shell = subprocess.run(
            as_user + ["sh", "-c", ': > "$1"', "sh", str(folder / "shell.csv")],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert (shell.returncode == 0) == shell_writes, shell.stderr
        ours = subprocess.run(
            as_user
            + [
                sys.executable,
                "-m",
                "ecompass",
                "simulate",
                "--frame",
                "ned",
                "--n",
                "5",
                "-o",
                str(folder / "ours.csv"),
            ],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=120,
        )
        if shell_writes:
            assert ours.returncode == 0, ours.stderr
            assert len((folder / "ours.csv").read_text().splitlines()) == 6
        else:
            assert ours.returncode == 2 and ours.stderr.splitlines() == [
                f"ecompass: error: {folder / 'ours.csv'}: cannot write (Permission denied)"
            ]
            assert (folder / "ours.csv").read_text() == PRECIOUS
        assert sorted(p.name for p in folder.iterdir()) == ["ours.csv", "shell.csv"]
    finally:
        shutil.rmtree(folder)


# ---- generated bad inputs ---------------------------------------------------------------

# Mostly numbers (a file must parse to reach the algorithms), some not.
GOOD_CELLS = st.floats(-100, 100).map(lambda v: f"{v:.6g}")
ODD_CELLS = st.sampled_from(
    [
        "0",
        "1e39",
        "-1e39",
        "3.4e38",
        "1e-45",
        "nan",
        "inf",
        "-inf",
        "1e30",
        "-1e30",
        "1e20",
        "4096",
        "32767",
        "-32768",
    ]
)
BAD_CELLS = st.sampled_from(
    ["1,5", "", " ", "x", "1+2j", "0x10", "1e", "--", "#", "1_0", "\xff", "9" * 400]
)
CELLS = st.one_of(GOOD_CELLS, GOOD_CELLS, GOOD_CELLS, ODD_CELLS, ODD_CELLS, BAD_CELLS)
POSE_CELLS = st.sampled_from(["x_down", "x_up", "y_down", "y_up", "z_down", "z_up", "q", ""])
HEADERS = {
    "heading": AXES_HEADER,
    "calibrate": AXES_HEADER,
    "calibrate4": "mag_x_ut,mag_y_ut,mag_z_ut",
    "detect": RAW_HEADER,
    "solve": POSE_HEADER,
    "inspect": "ax,ay,az,mx,my,mz",
    "xio": "Time (s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),"
    "Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)",
}
OTHER_HEADERS = st.sampled_from(
    [
        AXES_HEADER + ",saturated",
        "mag_x_ut,mag_x_ut,mag_z_ut",
        "accel_x_counts,accel_y_counts,accel_z_counts,mag_x_counts,mag_y_counts,mag_z_counts",
        "",
        "a,b",
        "\ufeff" + AXES_HEADER,
        # other styles (docs/logs.md): ambiguous, unit-less, odd units
        "ax,acc_x,ay,az,mx,my,mz",
        "Raw:1,2,3,4,5,6,7,8,9",
        "1,2,3",
        "ax (furlong),ay,az,mx,my,mz",
        "AccX [mg],AccY [mg],AccZ [mg],MagX [nT],MagY [nT],MagZ [nT]",
        "t,ax,ay,az,mx,my,mz",
    ]
)
COMMANDS = {
    "heading": ["heading", "--frame", "ned"],
    "calibrate": ["calibrate"],
    "calibrate4": ["calibrate", "--model", "4"],
    "detect": ["hal", "detect"],
    "solve": ["hal", "solve", "--frame", "ned"],
    "inspect": ["inspect", "--accel-unit", "g", "--mag-unit", "uT"],
    "xio": ["heading", "--frame", "android", "--accel-hal", "-y,+x,+z"],
}


@st.composite
def csv_texts(draw, command):
    """A CSV for ``command``: usually its own header and numeric cells (some
    extreme), then up to two faults: a bad cell, a short or long row, a
    stray non-UTF-8 byte."""
    # (hypothesis favours 0, False and a list's first entry: those are the clean choices)
    header = HEADERS[command] if draw(st.integers(0, 3)) < 3 else draw(OTHER_HEADERS)
    width = header.count(",") + 1
    extremes = draw(st.booleans())
    good = st.one_of(GOOD_CELLS, GOOD_CELLS, GOOD_CELLS, ODD_CELLS) if extremes else GOOD_CELLS
    rows = []
    for i in range(draw(st.integers(0, 30)) if draw(st.integers(0, 9)) == 9 else 30):
        cells = [draw(good) for _ in range(width)]
        if header.startswith("pose"):
            cells[0] = hal.POSES[i % 6] if draw(st.integers(0, 9)) else draw(POSE_CELLS)
        rows.append(cells)
    for _ in range(draw(st.sampled_from([0, 0, 1, 2]))):
        if not rows:
            break
        row = rows[draw(st.integers(0, len(rows) - 1))]
        fault = draw(st.sampled_from(["cell", "short", "long"]))
        if fault == "cell" and row:
            row[draw(st.integers(0, len(row) - 1))] = draw(BAD_CELLS)
        elif fault == "short" and row:
            row.pop()
        else:
            row.append(draw(good))
    body = "\n".join([header] + [",".join(r) for r in rows])
    body += draw(st.sampled_from(["\n", "", "\r\n", "\n\n"]))
    raw = body.encode("utf-8", "surrogateescape")
    if draw(st.integers(0, 9)) == 9:
        at = draw(st.integers(0, len(raw)))
        raw = raw[:at] + b"\xff" + raw[at:]
    return raw


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(picks=st.data())
def test_generated_csv(picks, capsys):
    command = picks.draw(st.sampled_from(sorted(COMMANDS)))
    data = picks.draw(csv_texts(command))
    check_generated(lambda src: COMMANDS[command] + [str(src)], capsys, data)


OPTION_VALUES = st.one_of(
    st.sampled_from(
        [
            "nan",
            "inf",
            "-inf",
            "-1",
            "0",
            "1e39",
            "4294967299",
            str(2**64),
            "9223372036854775808",
            "1.5",
            "",
            "x",
            "1e-400",
            "1e-300",
            "1e300",
            "-0",
            "1_0",
            "0x1",
            "1+2j",
            " 3",
            "1,2,3",
            "-1,2,3",
            "1,2",
            "+y,-x,+z",
            "+x,+x,+z",
            # reading options: units, --columns maps, mappings
            "g",
            "mg",
            "m/s2",
            "counts",
            "gauss",
            "uT",
            "furlong",
            "mag_x=1",
            "mag_x=mag_x_ut,mag_y=9",
            "accel_x=accel_y_g",
            "time=1",
            "=",
            "mag_q=1",
            "-x,-y,-z",
            "north",
            "south",
            "52.2,0.1",
            "91,0",
            "-90,0,900",
            "2026-13-01",
            "2031-01-01",
            "fxos8700cq:4g",
            "lis3mdl:3ga",
            "mpu6050",
            "0,-1,0",
            "vehicle",
        ]
    ),
    st.integers(-(2**70), 2**70).map(str),
    st.integers(-(2**33), 2**33).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=8),
)
OPTIONS = {
    "simulate": [
        "--n",
        "--seed",
        "--field-ut",
        "--inclination-deg",
        "--hard-iron-ut",
        "--soft-iron",
        "--counts-per-g",
        "--counts-per-ut",
        "--accel-noise-g",
        "--mag-noise-ut",
        "--accel-hal",
        "--mag-hal",
        "--orientations",
        # sensor errors, presets, the place and date
        "--accel-noise-density",
        "--mag-bias-ut",
        "--accel-scale-error",
        "--mag-range-ut",
        "--accel-lsb-g",
        "--odr-hz",
        "--preset",
        "--mag-preset",
        "--location",
        "--date",
        "--motion",
        "--duration-s",
    ],
    "heading": [
        "--declination-deg",
        "--counts-per-g",
        "--counts-per-ut",
        "--frame",
        "--columns",
        "--accel-unit",
        "--mag-unit",
        "--accel-hal",
        "--mag-hal",
        "--hal",
        "--location",
        "--date",
    ],
    "calibrate": [
        "--static-window",
        "--field-ut",
        "--counts-per-ut",
        "--counts-per-g",
        "--model",
        "--frame",
        "--columns",
        "--accel-unit",
        "--mag-unit",
        "--mag-hal",
    ],
    "inspect": [
        "--frame",
        "--hemisphere",
        "--inclination-deg",
        "--columns",
        "--accel-unit",
        "--mag-unit",
        "--accel-hal",
        "--mag-hal",
        "--hal",
        "--counts-per-ut",
    ],
    "export-vectors": ["--n", "--scenario"],
    "validate": [
        "--timeout-s",
        "--max-heading-rms-deg",
        "--max-false-flags",
        "--min-degenerate-flagged-pct",
        "--max-soft-iron-error",
        "--only",
        "--frame",
    ],
}
TINY_SUITE = (
    b'[[scenario]]\nname = "e"\nn = 10\ndegenerate = 3\n'
    b'[[scenario]]\nname = "c"\nkind = "calibration"\nn = 12\n'
)


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(command=st.sampled_from(sorted(OPTIONS)), picks=st.data())
def test_generated_option_values(command, picks, capsys):
    options = picks.draw(
        st.lists(st.sampled_from(OPTIONS[command]), min_size=1, max_size=3, unique=True)
    )
    extra = [f"{o}={picks.draw(OPTION_VALUES)}" for o in options]
    base = {
        "simulate": ["simulate", "--frame", "ned", "--n", "20"],
        "heading": ["heading", "--frame", "ned", "LOG"],
        "calibrate": ["calibrate", "LOG"],
        "inspect": ["inspect", "LOG"],
        "export-vectors": ["export-vectors", "--scenario", "ned-euler", "--n", "3"],
        "validate": ["validate", "--suite", "LOG", "--json"],
    }[command]
    good = (
        f"{AXES_HEADER}\n"
        + "\n".join(",".join(f"{v:.6g}" for v in row) for row in np.column_stack([A, M]))
        + "\n"
    ).encode()
    check_generated(
        lambda src: [str(src) if a == "LOG" else a for a in base] + extra,
        capsys,
        TINY_SUITE if command == "validate" else good,
        output=command != "validate",
    )


_small = st.floats(-2, 2)
VALID_FIELDS = {
    "kind": st.sampled_from(["ecompass", "calibration"]),
    "frame": st.sampled_from(["ned", "android", "win8"]),
    "orientations": st.sampled_from(["euler", "uniform", "gimbal_band", "upside_down", "tilt60"]),
    "coverage": st.sampled_from(["full", "cap90", "cap60", "cap30", "flat"]),
    "seed": st.integers(0, 1000),
    "field_ut": st.floats(1, 100),
    "inclination_deg": st.floats(-90, 90),
    "accel_noise_g": st.floats(0, 0.1),
    "mag_noise_ut": st.floats(0, 2),
    "counts_per_g": st.floats(1, 1e4),
    "counts_per_ut": st.floats(0.1, 100),
    "expect": st.sampled_from(["accept", "reject", "any"]),
    "hard_iron_ut": st.lists(st.floats(-500, 500), min_size=3, max_size=3),
    "soft_iron": st.lists(st.lists(_small, min_size=3, max_size=3), min_size=3, max_size=3),
    "tags": st.lists(st.text(max_size=4), max_size=2),
}
SCENARIO_FIELDS = [
    "kind",
    "frame",
    "orientations",
    "coverage",
    "n",
    "seed",
    "field_ut",
    "inclination_deg",
    "hard_iron_ut",
    "soft_iron",
    "accel_noise_g",
    "mag_noise_ut",
    "counts_per_g",
    "counts_per_ut",
    "degenerate",
    "expect",
    "tags",
    "name",
    "bogus",
]


@settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(picks=st.data(), defaults=st.one_of(st.none(), st.none(), TOML_VALUES))
def test_generated_suites(picks, defaults, capsys):
    """A one-scenario suite: mostly valid fields, one to three drawn from
    anything TOML holds."""
    fields = {k: picks.draw(v) for k, v in VALID_FIELDS.items() if picks.draw(st.booleans())}
    for key in picks.draw(st.lists(st.sampled_from(SCENARIO_FIELDS), max_size=3)):
        fields[key] = picks.draw(TOML_VALUES)
    fields.setdefault("name", "s")
    # valid counts stay small (the run must be quick); invalid ones stay as drawn
    for key, lo, span in (("n", 10, 40), ("degenerate", 0, 20)):
        value = fields.get(key)
        if isinstance(value, int) and not isinstance(value, bool) and value >= lo:
            fields[key] = lo + value % span
    lines = [] if defaults is None else [f"defaults = {toml(defaults)}"]
    lines += ["[[scenario]]", "n = 20"] if "n" not in fields else ["[[scenario]]"]
    lines += [f"{k} = {toml(v)}" for k, v in fields.items()]
    text = "\n".join(lines) + "\n"
    check_generated(
        lambda src: ["validate", "--suite", str(src), "--json"], capsys, text.encode(), output=False
    )


EXTREME = st.sampled_from(
    [
        0.0,
        1.0,
        -1.0,
        50.0,
        1e-45,
        1e20,
        3e38,
        3.4e38,
        1e39,
        -1e39,
        1e300,
        float("inf"),
        float("-inf"),
        float("nan"),
    ]
)
ROWS = st.integers(0, 24).flatmap(
    lambda n: st.lists(
        st.lists(st.one_of(st.floats(-100, 100), EXTREME), min_size=3, max_size=3),
        min_size=n,
        max_size=n,
    )
)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    accel=ROWS,
    mag=ROWS,
    which=st.sampled_from(["attitude", "tilt", "calibrate", "aided", "detect", "dip"]),
)
def test_generated_arrays_into_the_api(accel, mag, which):
    """The Python entry points on extreme arrays: a result or InputError,
    never another exception or a warning."""
    a = np.array(accel, dtype=float).reshape(-1, 3)
    m = np.array(mag, dtype=float).reshape(-1, 3)
    calls = {
        "attitude": lambda: ecompass.attitude("ned", a, m),
        "tilt": lambda: ecompass.tilt("ned", a),
        "calibrate": lambda: ecompass.calibrate(m),
        "aided": lambda: ecompass.calibrate(m, accel=a),
        "detect": lambda: hal.detect(a, m),
        "dip": lambda: ecompass.magcal.dip_figures(a, m),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            calls[which]()
        except InputError:
            pass
