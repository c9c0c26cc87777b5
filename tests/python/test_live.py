"""The live loop end to end: a simulated board (live_board.py) on a
pseudo-terminal pair, ``calibrate --live --serial``, ``--send motioncal``,
``heading`` on a slow pipe, and the bad inputs of docs/live.md."""

import fcntl
import itertools
import json
import os
import re
import subprocess
import sys
import time
import tty
from pathlib import Path

import numpy as np
import pytest

import ecompass
from ecompass.errors import InputError

pytest.importorskip("serial")
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import c_header  # noqa: E402
import live_board  # noqa: E402

ECOMPASS = [sys.executable, "-m", "ecompass"]


def _wait_open(pid, name, timeout=60.0):
    """Until process pid holds the pty slave open (pyserial then flushes
    its input once: the board must start after that). The timeout only
    guards against a hang: a loaded machine may take seconds to start."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                try:
                    if os.readlink(f"/proc/{pid}/fd/{fd}") == name:
                        time.sleep(0.2)
                        return True
                except OSError:
                    pass
        except FileNotFoundError:
            return False
        time.sleep(0.02)
    return False


def run_live(
    tmp_path, n, cli_args, board_args=(), rate=1500, timeout=60, command=("calibrate", "--live")
):
    """(completed ecompass process, board packet path) of one session of
    ``command`` on the board's port."""
    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)
    proc = subprocess.Popen(
        ECOMPASS + [*command, "--serial", name] + cli_args,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    packet = tmp_path / "packet.bin"
    board = subprocess.Popen(
        [
            sys.executable,
            str(HERE / "live_board.py"),
            str(master),
            str(n),
            "--rate",
            str(rate),
            "--packet-out",
            str(packet),
            "--wait-go",
            *board_args,
        ],
        pass_fds=[master],
        stdin=subprocess.PIPE,
        text=True,
    )
    os.close(master)
    opened = _wait_open(proc.pid, name)
    os.close(slave)
    board.stdin.write("go\n")
    board.stdin.close()
    out, err = proc.communicate(timeout=timeout)
    board.wait(timeout=timeout)
    assert opened or proc.returncode == 2, err
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err), packet


def heading_rms(cal, seed=99):
    test = ecompass.simulate(
        "ned",
        n=2000,
        seed=seed,
        orientations="uniform",
        hard_iron_ut=live_board.HARD_IRON,
        soft_iron=live_board.SOFT_IRON,
    )
    att = ecompass.attitude("ned", test.accel_g, test.mag_ut, calibration=cal)
    d = (np.asarray(att.heading_deg, float) - test.heading_deg + 180.0) % 360.0 - 180.0
    return float(np.sqrt(np.mean(d**2)))


def board_counts(n, seed=1, motion="uniform"):
    """What the board sent, as the host reads it: counts over MotionCal's scales."""
    sim = live_board.board_samples(n, seed, motion)
    return np.round(sim.accel_g * 8192) / 8192, np.round(sim.mag_ut * 10) / 10


def test_live_calibration_matches_one_shot_and_survives_the_board_going_away(tmp_path):
    n = 3000
    out = tmp_path / "cal.json"
    done, _ = run_live(tmp_path, n, ["-o", str(out)], ["--linger", "0.3"])
    assert done.returncode == 0, done.stderr
    assert "the board went away" in done.stderr and f"{n} rows" in done.stderr
    lines = [json.loads(s) for s in done.stdout.splitlines()]
    assert lines and all(rec["accepted"] for rec in lines)  # one JSON line per calibration
    live = json.loads(out.read_text())
    accel, mag = board_counts(n)
    one_shot = ecompass.calibrate(mag, accel=accel)
    assert one_shot.accepted
    rms_live, rms_one = heading_rms(live), heading_rms(one_shot)
    print(f"heading RMS live {rms_live:.4f} deg, one-shot {rms_one:.4f} deg")
    assert rms_live <= 1.2 * rms_one


def _decoded_matches(packet: Path, cal: dict):
    v, b, w, crc_ok = live_board.decode(packet.read_bytes())
    assert crc_ok
    f32 = lambda x: np.float32(x)  # noqa: E731 - what the packet can hold
    assert [f32(x) for x in cal["hard_iron_ut"]] == [f32(x) for x in v]
    assert f32(cal["field_ut"]) == f32(b)
    assert np.array_equal(np.float32(cal["inv_soft_iron"]), np.float32(w))


def test_a_100_hz_board_dancing_gets_its_calibration_and_goes_away(tmp_path):
    """A board at a real rate (100 lines/s, each line in two writes as a UART
    delivers it, every 40th line cut or garbled) turned through a
    calibration dance: the session accepts, sends MotionCal's packet
    (decoded by the board's own decoder), checks the echo, counts the bad
    lines, and keeps the calibration when the board goes away. The heading
    RMS against the truth is within 1.2x of the one-shot fit of the good
    samples the board had sent when the packet came back."""
    n, rate, k_bad = 500, 100.0, 40  # the dance down (4 s) and 1 s of the way back
    out, log = tmp_path / "cal.json", tmp_path / "board.json"
    t0 = time.monotonic()
    done, packet = run_live(
        tmp_path,
        n,
        ["--send", "motioncal", "-o", str(out)],
        [
            "--motion",
            "dance",
            "--split",
            "--corrupt",
            str(k_bad),
            "--log-out",
            str(log),
            "--linger",
            "0.5",
        ],
        rate=rate,
    )
    wall = time.monotonic() - t0
    assert done.returncode == 0, done.stderr
    bad = n // k_bad
    assert "the board went away" in done.stderr, done.stderr
    assert f"{n - bad} rows, {bad} malformed lines skipped" in done.stderr, done.stderr
    assert "echoed the calibration back" in done.stderr
    board = json.loads(log.read_text())
    sent = np.array(board["sent_s"])
    assert sent.size == n
    measured_hz = (n - 1) / (sent[-1] - sent[0])
    # the board never runs ahead of its 100 Hz schedule (line i waits for
    # its slot; a sleep overslept on a loaded machine only makes it later,
    # then it catches up): the lines reach the host over the whole dance
    assert np.all(sent >= board["t0_s"] + np.arange(n) / rate)
    assert measured_hz <= 1.05 * rate
    live = json.loads(out.read_text())
    _decoded_matches(packet, live)  # the file holds what was sent
    k = board["packet_after_lines"]
    good = np.arange(k) % k_bad != k_bad - 1  # the lines the board sent intact
    accel, mag = board_counts(k, motion="dance")
    one_shot = ecompass.calibrate(mag[good], accel=accel[good])
    assert one_shot.accepted
    rms_live, rms_one = heading_rms(live), heading_rms(one_shot)
    print(
        f"board {measured_hz:.1f} lines/s, packet after {k} of {n} lines, wall {wall:.1f} s; "
        f"heading RMS live {rms_live:.4f} deg, one-shot {rms_one:.4f} deg"
    )
    assert rms_live <= 1.2 * rms_one


def test_a_wrong_echo_is_reported(tmp_path):
    out = tmp_path / "cal.json"
    done, packet = run_live(
        tmp_path,
        3000,
        ["--until-accepted", "--timeout-s", "20", "--send", "motioncal", "-o", str(out)],
        ["--linger", "2", "--bad-echo"],
    )
    assert done.returncode == 1
    assert "echo differs" in done.stderr and "Cal1[0]" in done.stderr


def test_corrupted_lines_are_skipped_and_counted(tmp_path):
    n, k = 1400, 7
    done, _ = run_live(
        tmp_path, n, ["-o", str(tmp_path / "cal.json")], ["--corrupt", str(k), "--linger", "0.3"]
    )
    bad = n // k
    assert f"{n - bad} rows" in done.stderr and f"{bad} malformed lines skipped" in done.stderr, (
        done.stderr
    )


def test_board_gone_before_any_calibration_writes_nothing(tmp_path):
    out = tmp_path / "cal.json"
    done, _ = run_live(tmp_path, 30, ["-o", str(out)], ["--linger", "0.2"])
    assert done.returncode == 1
    assert "the board went away" in done.stderr and "no calibration accepted" in done.stderr
    assert not out.exists()


def _one_line_error(done, *words):
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("ecompass: error:") and "Traceback" not in done.stderr
    for w in words:
        assert w in lines[0], lines[0]


def test_garbage_from_a_wrong_baud_rate(tmp_path):
    out = tmp_path / "cal.json"
    done, _ = run_live(tmp_path, 400, ["-o", str(out)], ["--garbage", "--linger", "0.2"])
    _one_line_error(done, "unknown line format", "--baud")
    assert not out.exists()


def test_missing_and_busy_ports(tmp_path):
    out = tmp_path / "cal.json"
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--live", "--serial", str(tmp_path / "ttyX"), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    _one_line_error(done, "ttyX", "cannot be opened")
    master, slave = os.openpty()
    name = os.ttyname(slave)
    holder = os.open(name, os.O_RDWR | os.O_NOCTTY)
    fcntl.flock(holder, fcntl.LOCK_EX | fcntl.LOCK_NB)  # what pyserial's exclusive open takes
    try:
        done = subprocess.run(
            ECOMPASS + ["calibrate", "--live", "--serial", name, "-o", str(out)],
            capture_output=True,
            text=True,
            timeout=20,
        )
    finally:
        for fd in (holder, slave, master):
            os.close(fd)
    _one_line_error(done, name, "busy")
    assert not out.exists()


def test_no_sample_within_the_timeout(tmp_path):
    master, slave = os.openpty()
    name = os.ttyname(slave)
    out = tmp_path / "cal.json"
    try:
        proc = subprocess.Popen(
            ECOMPASS
            + ["calibrate", "--live", "--serial", name, "--timeout-s", "0.5", "-o", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert _wait_open(proc.pid, name)  # timed from here: the start-up is not the point
        t0 = time.monotonic()
        stdout, stderr = proc.communicate(timeout=60)
        took = time.monotonic() - t0
    finally:
        os.close(slave)
        os.close(master)
    done = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    _one_line_error(done, "no sample within --timeout-s 0.5")
    assert took < 3 and not out.exists()


def test_unknown_line_format_in_a_file(tmp_path):
    log = tmp_path / "log.txt"
    log.write_text("".join(f"hello {i} world\n" for i in range(300)))
    out = tmp_path / "cal.json"
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--live", str(log), "-o", str(out)], capture_output=True, text=True
    )
    _one_line_error(done, "unknown line format")
    assert not out.exists()


def test_missing_extra_names_the_pip_command(tmp_path):
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "serial.py").write_text("raise ImportError('no serial here')\n")
    env = dict(os.environ, PYTHONPATH=str(fake) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--live", "--serial", "/dev/ttyUSB9"],
        capture_output=True,
        text=True,
        env=env,
    )
    _one_line_error(done, "pip install 'ecompass[live]'")


def test_heading_on_a_slow_pipe_emits_each_row_within_100_ms():
    proc = subprocess.Popen(
        ECOMPASS + ["heading", "--frame", "ned", "-"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        bufsize=1,
    )
    proc.stdin.write("accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n0,0,1,0,-20,40\n")
    proc.stdin.flush()
    # the first row's wait includes the interpreter's start (0.3-0.5 s, more
    # under load): read it untimed, then time rows against a running process
    assert proc.stdout.readline().startswith("roll_deg,")
    assert float(proc.stdout.readline().split(",")[3]) == pytest.approx(90.0, abs=1e-4)
    delays, rows = [], []
    for mag in ["20,0,40", "0,20,40", "-20,0,40"]:
        time.sleep(0.3)  # the slow writer: the previous row must already be out
        t0 = time.monotonic()
        proc.stdin.write(f"0,0,1,{mag}\n")
        proc.stdin.flush()
        rows.append(proc.stdout.readline())
        delays.append(time.monotonic() - t0)
    proc.stdin.close()
    assert proc.wait(timeout=10) == 0
    print("row delays (ms):", [round(d * 1000, 1) for d in delays])
    assert max(delays) < 0.1
    # heading of a level board: the field's horizontal part along x, y, -x (ned)
    assert [float(r.split(",")[3]) for r in rows] == pytest.approx([0.0, 270.0, 180.0], abs=1e-4)


C_BUILD = os.environ.get("ECOMPASS_C_BUILD")


@pytest.mark.skipif(not C_BUILD, reason="set ECOMPASS_C_BUILD to the CMake build (make test does)")
def test_the_c_raw_board_calibrates_through_a_pipe(tmp_path):
    """examples/c/raw_board.c through the C core, piped into calibrate --live:
    the whole loop without hardware; the result against the board's own V."""
    exe = HERE.parents[1] / C_BUILD / "examples" / "c" / "raw_board"
    board = subprocess.Popen([str(exe), "3000", "1"], stdout=subprocess.PIPE)
    out = tmp_path / "cal.json"
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--live", "-", "-o", str(out)],
        stdin=board.stdout,
        capture_output=True,
        text=True,
        timeout=60,
    )
    board.stdout.close()
    assert board.wait(timeout=10) == 0
    assert done.returncode == 0, done.stderr
    assert "3000 rows" in done.stderr
    cal = json.loads(out.read_text())
    # raw_board.c's hard iron (40, -25, 30) uT, seen through 0.1 uT counts and 0.3 uT noise
    assert np.allclose(cal["hard_iron_ut"], [40.0, -25.0, 30.0], atol=0.3)


@pytest.mark.skipif(not __import__("shutil").which("tmux"), reason="tmux not installed")
def test_terminal_display_in_tmux(tmp_path):
    """The rich display in a real terminal: its rows after a session."""
    accel, mag = board_counts(2000)
    raw = tmp_path / "raw.txt"
    raw.write_text("".join(live_board.raw_line(a, m) for a, m in zip(accel, mag, strict=True)))
    sock = f"ecompass-live-{os.getpid()}"
    cmd = (
        f"{sys.executable} -m ecompass calibrate --live {raw} -o {tmp_path / 'cal.json'}; sleep 30"
    )
    subprocess.run(
        ["tmux", "-L", sock, "new-session", "-d", "-x", "120", "-y", "50", cmd],
        check=True,
        env=dict(os.environ, TERM="xterm-256color"),
    )
    try:
        screen, end = "", time.monotonic() + 120  # a hang guard: it ends as the session does
        while time.monotonic() < end and "end of input" not in screen:
            time.sleep(0.3)
            screen = subprocess.run(
                ["tmux", "-L", sock, "capture-pane", "-p"], capture_output=True, text=True
            ).stdout
    finally:
        subprocess.run(["tmux", "-L", sock, "kill-server"], capture_output=True)
    print(screen)
    for word in (
        "ecompass calibrate --live",
        "samples kept",
        "lines/s",
        "0 bad lines",
        "coverage",
        "regions (never falls)",
        "gaps",
        "variance",
        "wobble",
        "fit error",
        "heading sigma",
        "dip spread",
        "accepted by the engine so far",
        "accepted: you can stop now, or keep turning to refine",
        "+z up",
        "never reached",
    ):
        assert word in screen, word
    assert "keep turning:" not in screen  # once accepted, the status says so alone
    import re

    from ecompass import _core

    # the coverage map: the core's regions, a row of sectors per band, top
    # band (z of the field's direction near +1) first, labelled by its z range
    sectors, bands = _core.EC_MAGCAL_COVERAGE_SECTORS, _core.EC_MAGCAL_COVERAGE_BANDS
    grid = [
        m.group(1)
        for ln in screen.splitlines()
        if (m := re.search(rf"([+-]\d\.\d\.\.[+-]\d\.\d)((\s+[#+.]){{{sectors}}})", ln))
    ]
    assert len(grid) == bands, screen
    assert grid[0] == "+0.8..+1.0" and grid[-1] == "-1.0..-0.8", grid
    header = [ln for ln in screen.splitlines() if "z of field" in ln]
    assert header and "-162" in header[0] and "162" in header[0].split("-162")[1], screen


def _hal_script(path, order, accel_map, mag_map, hold=30, move=15, seed=3):
    """A scripted board for hal solve --live: each pose of ``order`` held
    for ``hold`` samples (fresh noise each), moving in between."""
    from six_poses import pose_readings

    lines = []
    for k, pose in enumerate(order):
        for i in range(hold):
            r = pose_readings("ned", accel_map, mag_map, 60.0, seed + 1000 * k + i, tilt=True)[pose]
            ax, ay, az, mx, my, mz = (int(v) for v in r)
            lines.append(f"Raw:{ax:d},{ay:d},{az:d},0,0,0,{mx:d},{my:d},{mz:d}\r\n")
        sim = ecompass.simulate(
            "ned",
            n=move,
            seed=seed + k,
            orientations="uniform",
            accel_hal=accel_map,
            mag_hal=mag_map,
        )
        for a, m in zip(sim.accel_counts, sim.mag_counts, strict=True):
            lines.append(f"Raw:{a[0]:d},{a[1]:d},{a[2]:d},0,0,0,{m[0]:d},{m[1]:d},{m[2]:d}\r\n")
    path.write_text("".join(lines))


ACCEL_MAP, MAG_MAP = ["-y", "+x", "+z"], ["+z", "-y", "+x"]


def _hal_solve_live(tmp_path, board):
    """hal solve --live on a scripted board: (the finished process, -o's path);
    the session must end with status 0."""
    out = tmp_path / "hal.json"
    done = subprocess.run(
        ECOMPASS + ["hal", "solve", "--live", "--frame", "ned", str(board), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    return done, out


def test_hal_solve_live_recovers_the_mapping_and_refuses_a_repeated_pose(tmp_path):
    board = tmp_path / "board.txt"
    order = ["x_down", "x_down", "x_up", "y_down", "y_up", "z_down", "z_up"]  # x_down twice
    _hal_script(board, order, ACCEL_MAP, MAG_MAP)
    done, out = _hal_solve_live(tmp_path, board)
    assert "pose x_up refused: it reads like x_down, already recorded" in done.stderr
    result = json.loads(out.read_text())
    assert result["accel"] == ACCEL_MAP and result["mag"] == MAG_MAP
    # the file-based hal solve gives the same result: the file --hal accepts
    assert set(result) >= {"accel", "mag", "proper", "checks"}


@pytest.mark.parametrize("swapped", "xyz")
def test_hal_solve_live_asks_for_a_tilted_pose_when_one_pair_was_swapped(tmp_path, swapped):
    """The board held up when asked for down (and down for up) on one axis:
    both mappings mirrors, which the six poses cannot resolve; the session
    asks for x and z tilted down and recovers the true mappings."""
    board = tmp_path / "board.txt"
    order = []
    for axis in "xyz":
        pair = [f"{axis}_down", f"{axis}_up"]
        order += pair[::-1] if axis == swapped else pair
    _hal_script(board, order + ["tilt"], ACCEL_MAP, MAG_MAP)
    done, out = _hal_solve_live(tmp_path, board)
    assert "cannot tell which" in done.stderr and "tilt the product" in done.stderr
    assert f"poses {swapped}_down and {swapped}_up were swapped" in done.stderr, done.stderr
    result = json.loads(out.read_text())
    assert result["accel"] == ACCEL_MAP and result["mag"] == MAG_MAP
    assert result["proper"] == {"accel": True, "mag": True}
    assert result["relabelled"] == [f"{swapped}_down", f"{swapped}_up"]


def test_hal_solve_live_refuses_a_tilt_no_candidate_reads_and_asks_again(tmp_path):
    """Flat (z down, x level) in place of the tilted pose: no candidate reads
    x and z both down, so it is refused and asked for again."""
    board = tmp_path / "board.txt"
    order = ["x_down", "x_up", "y_up", "y_down", "z_down", "z_up", "z_down", "tilt"]
    _hal_script(board, order, ACCEL_MAP, MAG_MAP)
    done, out = _hal_solve_live(tmp_path, board)
    assert "tilted pose refused: it does not read like x and z both tilted down" in done.stderr
    assert "poses y_down and y_up were swapped" in done.stderr
    result = json.loads(out.read_text())
    assert result["accel"] == ACCEL_MAP and result["mag"] == MAG_MAP


def test_hal_solve_live_with_a_swapped_pair_and_no_tilt_names_the_candidates(tmp_path):
    """Input that ends before the tilted pose: exit 2, the candidates named,
    no file."""
    board = tmp_path / "board.txt"
    _hal_script(board, ["x_up", "x_down", "y_down", "y_up", "z_down", "z_up"], ACCEL_MAP, MAG_MAP)
    out = tmp_path / "hal.json"
    done = subprocess.run(
        ECOMPASS + ["hal", "solve", "--live", "--frame", "ned", str(board), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    errors = [ln for ln in done.stderr.splitlines() if ln.startswith("ecompass: error:")]
    assert done.returncode == 2 and len(errors) == 1, done.stderr
    assert "input ended before the tilted pose" in errors[0]
    assert all(f"relabelling {a}_down and {a}_up gives" in errors[0] for a in "xyz")
    assert not out.exists()


def test_hal_solve_live_ends_early_naming_the_missing_poses(tmp_path):
    board = tmp_path / "board.txt"
    _hal_script(board, ["x_down", "x_up"], ACCEL_MAP, MAG_MAP)
    done = subprocess.run(
        ECOMPASS
        + [
            "hal",
            "solve",
            "--live",
            "--frame",
            "ned",
            str(board),
            "-o",
            str(tmp_path / "hal.json"),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "after 2 of 6 poses (missing y_down" in done.stderr
    assert not (tmp_path / "hal.json").exists()


def test_hal_solve_live_on_a_serial_port(tmp_path):
    """The scripted board on a pty at 200 lines/s: the same poses as from a
    file, recovered through --serial (the port closes after the sixth)."""
    script = tmp_path / "board.txt"
    _hal_script(script, ["x_down", "x_up", "y_down", "y_up", "z_down", "z_up"], ACCEL_MAP, MAG_MAP)
    out = tmp_path / "hal.json"
    done, _ = run_live(
        tmp_path,
        0,
        ["--frame", "ned", "-o", str(out)],
        ["--script", str(script)],
        rate=200,
        command=("hal", "solve", "--live"),
    )
    assert done.returncode == 0, done.stderr
    assert "pose z_up recorded (6 of 6)" in done.stderr
    result = json.loads(out.read_text())
    assert result["accel"] == ACCEL_MAP and result["mag"] == MAG_MAP


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_hal_solve_live_on_a_simulated_six_pose_board(tmp_path, frame):
    """The simulated board runs the note's procedure (simulate's six-pose
    motion, misaligned, hard and soft iron, noise) on a pty at 500 lines/s:
    the guided session records each pose and gives back its mappings."""
    accel_map, mag_map = ["-z", "+x", "-y"], ["+y", "+z", "+x"]
    out = tmp_path / "hal.json"
    done, _ = run_live(
        tmp_path,
        1000,
        ["--frame", frame, "-o", str(out)],
        [
            "--motion",
            "six-pose",
            "--frame",
            frame,
            "--accel-hal=" + ",".join(accel_map),
            "--mag-hal=" + ",".join(mag_map),
        ],
        rate=500,
        command=("hal", "solve", "--live"),
    )
    assert done.returncode == 0, done.stderr
    assert "pose z_up recorded (6 of 6)" in done.stderr and "refused" not in done.stderr
    result = json.loads(out.read_text())
    assert result["accel"] == accel_map and result["mag"] == mag_map


def _tilted_script(path, n=400):
    """A board held still 45 deg from every axis' vertical: no pose."""
    sim = ecompass.simulate(
        "ned",
        roll_deg=np.full(n, 45.0),
        pitch_deg=np.full(n, 30.0),
        yaw_deg=np.zeros(n),
        seed=5,
        accel_noise_g=0.002,
    )
    path.write_text(
        "".join(
            f"Raw:{a[0]:d},{a[1]:d},{a[2]:d},0,0,0,{m[0]:d},{m[1]:d},{m[2]:d}\r\n"
            for a, m in zip(sim.accel_counts, sim.mag_counts, strict=True)
        )
    )


@pytest.mark.parametrize(
    "board, why",
    [
        ("moving", "the board was never still over 20 samples"),
        ("tilted", "refused: no axis is vertical"),
    ],
)
def test_hal_solve_live_times_out_naming_the_pose(tmp_path, board, why):
    """--timeout-s: a board that never reaches the pose ends the session in
    one error line naming the pose and what kept it, exit 2, no file."""
    if board == "moving":  # Haar-uniform orientations one after another: never still
        board_args = []
    else:
        script = tmp_path / "tilted.txt"
        _tilted_script(script)
        board_args = ["--script", str(script)]
    out = tmp_path / "hal.json"
    t0 = time.monotonic()
    done, _ = run_live(
        tmp_path,
        400,
        ["--frame", "ned", "--timeout-s", "1", "-o", str(out)],
        board_args,
        rate=200,
        command=("hal", "solve", "--live"),
    )
    took = time.monotonic() - t0
    errors = [ln for ln in done.stderr.splitlines() if ln.startswith("ecompass: error:")]
    assert done.returncode == 2 and len(errors) == 1, done.stderr
    assert done.stderr.strip().splitlines()[-1] == errors[0] and "Traceback" not in done.stderr
    assert "pose x_down not recorded within --timeout-s 1" in errors[0] and why in errors[0], (
        errors[0]
    )
    assert not out.exists() and took < 6


def test_line_parser_keeps_a_partial_line_and_skips_a_bad_row_alone():
    from ecompass.sources import LineParser

    p = LineParser("<test>", need=("accel", "mag"))
    head = b"accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\r\n"
    assert p.feed(head + b"0,0,1,2") == []  # the row is not complete yet
    got = p.feed(b"0,0,40\n0,0,1,x,0,40\n0,0,1,0,20,40")  # completes it; a bad row; a partial one
    assert len(got) == 1 and got[0].mag.tolist() == [20.0, 0.0, 40.0] and got[0].line == 2
    assert p.n_malformed == 1
    got = p.finish()  # end of input completes the last
    assert len(got) == 1 and got[0].mag.tolist() == [0.0, 20.0, 40.0] and got[0].line == 4


def test_a_crlf_cut_between_chunks_is_one_line_end():
    """A pipe may deliver CR and LF in two reads: the LF made a line of its
    own, so every later line number (in samples and in errors) was one too high."""
    from ecompass.sources import LineParser

    text = (
        b"accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\r\n0,0,1,20,0,40\r\n"
        b"0,0,1,20,0,41\r\n0,0,1,20,0,4,2\r\n"
    )  # a decimal comma on line 4
    p = LineParser("<test>", need=("accel", "mag"), strict=True)
    cut = text.index(b"\n", text.index(b"41"))  # after line 3's CR
    got = p.feed(text[:cut]) + p.feed(b"") + p.feed(text[cut:])
    assert [s.line for s in got] == [2, 3]
    with pytest.raises(InputError, match="<test>: line 4: 7 fields"):
        p.finish()


@pytest.mark.parametrize("chunk", [1, 7, 64, None])  # None: the whole stream at once
def test_raw_lines_read_alike_in_any_chunking(chunk):
    """The Raw: lines of a chunk are read together: each sample, line number
    and counter must be what a line-by-line reading gives, here worked out
    by hand (MotionCal's 8192 counts/g and 10 counts/uT, the HAL by its
    definition, an int16 limit marking the row saturated), whatever the
    chunks' boundaries."""
    from ecompass.sources import LineParser

    rng = np.random.default_rng(5)
    counts = rng.integers(-9000, 9000, (40, 9))
    counts[7, 8] = 32767  # saturated: mag NaN
    lines, want = ["sketch v1"], []
    for k, c in enumerate(counts):
        lines.append("Raw:" + ",".join(map(str, c)))
        want.append((len(lines), c))
        if k % 9 == 3:
            lines.append("Raw:" + ",".join(map(str, c[:5])))  # cut by the port
        if k % 13 == 5:
            lines.append("Uni:0.1,0.2,0.3")  # other output
        if k % 17 == 2:
            lines.append("Raw:1,2,3,4,x,6,7,8,9")  # garbled
    data = ("\r\n".join(lines) + "\r\n").encode()
    p = LineParser("<test>", need=("accel", "mag"), accel_hal="+y,-x,+z", mag_hal="-z,+x,-y")
    got = []
    step = chunk or len(data)
    for i in range(0, len(data), step):
        got += p.feed(data[i : i + step])
    got += p.finish()
    assert [s.line for s in got] == [line for line, _ in want]
    for s, (_, c) in zip(got, want, strict=True):
        # the HAL is applied by the C core, in float32 (a permutation and signs: exact)
        a, m = (c[0:3] / 8192.0).astype(np.float32), (c[6:9] / 10.0).astype(np.float32)
        assert s.accel.tolist() == [a[1], -a[0], a[2]]
        if c[8] == 32767:
            assert np.all(np.isnan(s.mag))
        else:
            assert s.mag.tolist() == [-m[2], m[0], -m[1]]
    assert (p.n_rows, p.n_skipped, p.n_malformed) == (
        40,
        1 + 3,
        5 + 3,
    )  # the banner and Uni: lines; cut and garbled Raw:


@pytest.mark.parametrize("extra", [[], ["--location", "52.2,0.12", "--date", "2026-06-01"]])
def test_heading_through_a_pipe_equals_heading_of_the_file(tmp_path, extra):
    # with a place and date, the declination (true_heading_deg) must reach
    # the streamed rows too, not only the file's
    if extra:
        pytest.importorskip("pygeomag")
    sim = tmp_path / "sim.csv"
    subprocess.run(
        ECOMPASS + ["simulate", "--frame", "ned", "--n", "3000", "-o", str(sim)], check=True
    )
    whole = subprocess.run(
        ECOMPASS + ["heading", "--frame", "ned", *extra, str(sim)], capture_output=True, check=True
    ).stdout
    with open(sim, "rb") as f:
        piped = subprocess.run(
            ECOMPASS + ["heading", "--frame", "ned", *extra, "--follow", "-"],
            stdin=f,
            capture_output=True,
            check=True,
        ).stdout
    assert piped == whole
    assert (b"true_heading_deg" in whole.splitlines()[0]) == bool(extra)


def test_streamed_heading_refuses_a_bad_row_naming_its_line():
    text = (
        "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut\n0,0,1,20,0,40\n"
        "0,0,1,20,0,4,0\n0,0,1,20,0,40\n"
    )  # a decimal comma on line 3
    done = subprocess.run(
        ECOMPASS + ["heading", "--frame", "ned", "--follow", "-"],
        input=text,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "ecompass: error: <stdin>: line 3: 7 fields, the header has 6 (a decimal comma?)"
    ]
    assert len(done.stdout.splitlines()) == 2  # the header and the row before it, as they came


def test_ctrl_c_ends_the_session_keeping_the_accepted_calibration(tmp_path):
    """SIGINT after the first JSON line: the best calibration is written, exit 0."""
    import signal

    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)
    out = tmp_path / "cal.json"
    proc = subprocess.Popen(
        ECOMPASS + ["calibrate", "--live", "--serial", name, "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    board = subprocess.Popen(
        [
            sys.executable,
            str(HERE / "live_board.py"),
            str(master),
            "20000",
            "--rate",
            "500",
            "--wait-go",
        ],
        pass_fds=[master],
        stdin=subprocess.PIPE,
        text=True,
    )
    os.close(master)
    try:
        assert _wait_open(proc.pid, name)
        board.stdin.write("go\n")
        board.stdin.close()
        first = proc.stdout.readline()  # the first accepted calibration
        assert json.loads(first)["accepted"]
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    finally:
        os.close(slave)
        board.kill()
        board.wait()
    assert proc.returncode == 0, err
    assert "interrupted" in err and "accepted" in err
    assert json.loads(out.read_text())["accepted"]


def test_ctrl_c_with_send_once_sends_the_final_calibration_once(tmp_path):
    """SIGINT after the first accepted calibration with --send-once: one
    packet goes out on stopping, decoded here equal to -o and to the last
    JSON line, and the board's echo is awaited; exit 0."""
    import signal

    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)
    out, log = tmp_path / "cal.json", tmp_path / "board.json"
    proc = subprocess.Popen(
        ECOMPASS + ["calibrate", "--live", "--serial", name, "--send-once", "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    board = subprocess.Popen(
        [
            sys.executable,
            str(HERE / "live_board.py"),
            str(master),
            "20000",
            "--rate",
            "500",
            "--log-out",
            str(log),
            "--wait-go",
        ],
        pass_fds=[master],
        stdin=subprocess.PIPE,
        text=True,
    )
    os.close(master)
    try:
        assert _wait_open(proc.pid, name)
        board.stdin.write("go\n")
        board.stdin.close()
        first = json.loads(proc.stdout.readline())  # the first accepted calibration
        assert first["accepted"] and first["sent"] is False
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=60)
    finally:
        os.close(slave)
        board.kill()
        board.wait()
    assert proc.returncode == 0, err
    assert "interrupted" in err and "1 packet sent; the board echoed" in err, err
    packets = json.loads(log.read_text())["packets"]
    assert len(packets) == 1
    last = json.loads(rest.splitlines()[-1])
    assert last["sent"] is True
    _same_as_packet(last, _decode_packet(packets[0]))
    _same_as_packet(json.loads(out.read_text()), _decode_packet(packets[0]))


def _signal_another_thread(pid, sig) -> bool:
    """Send ``sig`` to one of pid's threads other than the main one (an
    OpenBLAS worker), where the kernel may deliver a process-directed
    Ctrl-C: the main thread's wait is then not interrupted. True when such
    a thread took it; without one, the process gets it (False)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    others = sorted(int(t) for t in os.listdir(f"/proc/{pid}/task") if int(t) != pid)
    if others and hasattr(libc, "tgkill"):
        assert libc.tgkill(pid, others[0], int(sig)) == 0, ctypes.get_errno()
        return True
    os.kill(pid, sig)
    return False


def _unread_bytes(fd) -> int:
    import array
    import termios

    n = array.array("i", [0])
    fcntl.ioctl(fd, termios.FIONREAD, n)
    return n[0]


@pytest.mark.parametrize(
    "command, source, code",
    [
        (["heading", "--frame", "ned"], "pipe", 130),
        (["heading", "--frame", "ned"], "serial", 130),
        (["calibrate", "--live"], "pipe", 1),
        (["calibrate", "--live"], "serial", 1),
        (["hal", "solve", "--live", "--frame", "ned"], "pipe", 130),
        (["hal", "solve", "--live", "--frame", "ned"], "serial", 130),
    ],
)
def test_ctrl_c_ends_a_waiting_live_command_within_1_s(command, source, code):
    """Ctrl-C taken by a thread other than the main one, while the command
    waits for a board that went quiet after 20 lines: it ends within 1 s
    (the bound holds with the machine at load 6), saying it was
    interrupted; calibrate --live with nothing accepted writes nothing."""
    import signal

    accel, mag = board_counts(20)
    lines = "".join(live_board.raw_line(a, m) for a, m in zip(accel, mag, strict=True)).encode()
    env = dict(os.environ, OPENBLAS_NUM_THREADS="2")  # a worker thread beside the main one
    master = slave = write_end = None
    try:
        if source == "pipe":
            read_end, write_end = os.pipe()
            proc = subprocess.Popen(
                ECOMPASS + command + ["-"],
                stdin=read_end,
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            os.close(read_end)
            os.write(write_end, lines)
            unread = lambda: _unread_bytes(write_end)  # noqa: E731
        else:
            master, slave = os.openpty()
            tty.setraw(slave)
            proc = subprocess.Popen(
                ECOMPASS + command + ["--serial", os.ttyname(slave)],
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            assert _wait_open(proc.pid, os.ttyname(slave), timeout=60)
            os.write(master, lines)
            unread = lambda: _unread_bytes(slave)  # noqa: E731
        end = time.monotonic() + 60
        while unread() and time.monotonic() < end:  # the start-up, untimed
            time.sleep(0.02)
        assert not unread() and proc.poll() is None
        time.sleep(0.5)  # the lines parsed: the main thread now waits for more
        other = _signal_another_thread(proc.pid, signal.SIGINT)
        t0 = time.monotonic()
        try:
            proc.wait(timeout=30)
        finally:
            took = time.monotonic() - t0
            proc.kill()
        err = proc.stderr.read()
    finally:
        for fd in (master, slave, write_end):
            if fd is not None:
                os.close(fd)
    print(f"ended {took:.3f} s after SIGINT (another thread took it: {other})")
    assert proc.returncode == code, err
    assert "Traceback" not in err and "interrupted" in err.splitlines()[-1], err
    if command[0] == "calibrate":
        assert "20 rows" in err and "nothing written" in err, err
    assert took < 1.0


def _raw_file(tmp_path, n=2000):
    accel, mag = board_counts(n)
    raw = tmp_path / "raw.txt"
    raw.write_text("".join(live_board.raw_line(a, m) for a, m in zip(accel, mag, strict=True)))
    return raw


def test_a_closed_output_pipe_ends_the_session_keeping_the_calibration(tmp_path):
    """The JSON lines' reader gone before the first one (``| head -1`` that
    has what it wanted): the session ends there, as on Ctrl-C, and -o
    still gets the accepted calibration, exit 0."""
    out = tmp_path / "cal.json"
    reader, writer = os.pipe()
    os.close(reader)
    try:
        done = subprocess.run(
            ECOMPASS + ["calibrate", "--live", str(_raw_file(tmp_path)), "-o", str(out)],
            stdout=writer,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    finally:
        os.close(writer)
    assert done.returncode == 0, done.stderr
    assert "standard output closed" in done.stderr and "Traceback" not in done.stderr
    assert json.loads(out.read_text())["accepted"]


def _c_calibration(header, tmp_path):
    first, second = c_header.printed(
        header,
        (
            '  printf("%.9g %.9g %.9g %.9g\\n", EC_CAL_FIELD_UT, EC_CAL.hard_iron_ut.x,'
            " EC_CAL.hard_iron_ut.y, EC_CAL.hard_iron_ut.z);\n"
            "  for (i = 0; i < 3; i++) for (j = 0; j < 3; j++)"
            ' printf("%.9g ", EC_CAL.inv_soft_iron.m[i][j]);'
        ),
        tmp_path,
    )
    b, *v = (float(x) for x in first.split())
    return np.array(v), b, np.array([float(x) for x in second.split()]).reshape(3, 3)


def _numbers(text):
    return np.array([float(x.strip().rstrip("f")) for x in re.split(r"[,;\s]+", text.strip()) if x])


def _read_fusion(path, tmp_path):
    text = path.read_text()
    w = _numbers(re.search(r"softIronMatrix\s*=\s*\{([^}]*)\}", text).group(1)).reshape(3, 3)
    v = _numbers(re.search(r"hardIronOffset\s*=\s*\{([^}]*)\}", text).group(1))
    return v, None, w  # Fusion: S (m - h), S = W^-1, h = V; no field strength


def _read_matlab(path, tmp_path):
    text = path.read_text()
    a = _numbers(re.search(r"^A\s*=\s*\[([^\]]*)\]", text, re.M).group(1)).reshape(3, 3)
    b = _numbers(re.search(r"^b\s*=\s*\[([^\]]*)\]", text, re.M).group(1))
    return b, None, a.T  # MATLAB magcal: C = (D - b) A with row vectors, so W^-1 = A^T


def _read_ardupilot(path, tmp_path):
    p = dict(
        line.split()
        for line in path.read_text().splitlines()
        if line.strip() and not line.startswith("#")
    )
    f = {k: float(x) for k, x in p.items()}
    s = np.array(
        [
            [f["COMPASS_DIA_X"], f["COMPASS_ODI_X"], f["COMPASS_ODI_Y"]],
            [f["COMPASS_ODI_X"], f["COMPASS_DIA_Y"], f["COMPASS_ODI_Z"]],
            [f["COMPASS_ODI_Y"], f["COMPASS_ODI_Z"], f["COMPASS_DIA_Z"]],
        ]
    )
    # ArduPilot: S (m + OFS) in milligauss (10 per uT), so OFS = -10 V
    return -np.array([f[f"COMPASS_OFS_{a}"] for a in "XYZ"]) / 10.0, None, s


_READERS = {
    "c": _c_calibration,
    "fusion": _read_fusion,
    "matlab": _read_matlab,
    "ardupilot": _read_ardupilot,
}


@pytest.mark.needs_cc
def test_live_writes_every_calibrate_format(tmp_path, capsys):
    """calibrate --live --format F for every format calibrate has: each file
    read back by the test's own parser (the C compiler for the header)."""
    from ecompass.cli import main
    from ecompass.exports import FORMATS

    assert set(FORMATS) == set(_READERS) | {"json"}  # a new format needs its reader here
    raw = _raw_file(tmp_path)
    ref_path = tmp_path / "cal.json"
    assert main(["calibrate", "--live", str(raw), "-o", str(ref_path)]) == 0
    ref = json.loads(ref_path.read_text())
    assert ref["accepted"]
    for fmt, read in _READERS.items():
        path = tmp_path / f"cal.{fmt}"
        assert main(["calibrate", "--live", str(raw), "--format", fmt, "-o", str(path)]) == 0
        assert "NOT ACCEPTED" not in path.read_text()
        v, b, w = read(path, tmp_path)
        scale = np.max(np.abs(ref["hard_iron_ut"]))
        np.testing.assert_allclose(v, ref["hard_iron_ut"], rtol=0, atol=1e-6 * scale, err_msg=fmt)
        np.testing.assert_allclose(w, ref["inv_soft_iron"], rtol=0, atol=1e-6, err_msg=fmt)
        if b is not None:
            assert b == pytest.approx(ref["field_ut"], rel=1e-6), fmt
    capsys.readouterr()


def test_live_refuses_the_accelerometer_sensor(tmp_path):
    """--live runs the magnetometer's online engine: --sensor accel was
    silently a magnetometer calibration."""
    raw = _raw_file(tmp_path, 400)
    out = tmp_path / "acc.json"
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--live", "--sensor", "accel", str(raw), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    _one_line_error(done, "--sensor accel")
    assert not out.exists()


def test_the_session_feeds_the_accelerometer_to_the_engine():
    """calibrate --live feeds OnlineCalibrator "with the
    accelerometer when present": a hand-held board (tilt <= 71 deg, never
    upside down) gets the engine's own calibration through its aided fit;
    the heading error against the truth is the independent helper's."""
    from types import SimpleNamespace

    from calib_peers import heading_rms_deg, random_distortion
    from online_streams import handheld_walk

    from ecompass.live_calibrate import Session

    rng = np.random.default_rng(100)
    v, w = random_distortion(rng, 300.0)
    roll, pitch, yaw = handheld_walk(1500, rng)
    sim = ecompass.simulate(
        "ned",
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=0.3,
        accel_noise_g=0.005,
        seed=0,
    )
    counts = {}
    for with_accel in (True, False):
        session = Session(ecompass.OnlineCalibrator(capacity=256))
        aided = 0
        for a, m in zip(sim.accel_g, sim.mag_ut, strict=True):
            if session.add(SimpleNamespace(accel=a if with_accel else None, mag=m)):
                aided += session.engine.result.aided
        counts[with_accel] = (aided, session.engine.state["n_static"])
        if with_accel:
            cal = session.engine.result
            assert heading_rms_deg("ned", v, w, cal.hard_iron_ut, cal.inv_soft_iron, rng) <= 1.0
            assert session.best is not None
    assert counts[True][0] >= 1 and counts[True][1] > 200
    assert counts[False] == (0, 0)


def _crc16_table():
    """CRC-16/MODBUS as a byte table (docs/references.md section 8: reflected
    0x8005, that is 0xA001, initial 0xFFFF), for a table-driven check
    written apart from the bitwise one of ecompass.motioncal."""
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0xA001 if c & 1 else c >> 1
        table.append(c)
    return table


_CRC_TABLE = _crc16_table()


def _crc16(data: bytes) -> int:
    crc = 0xFFFF
    for byte in data:
        crc = (crc >> 8) ^ _CRC_TABLE[(crc ^ byte) & 0xFF]
    return crc


def test_the_test_crc_has_the_catalogue_check_value():
    assert _crc16(b"123456789") == 0x4B37


def _decode_packet(hex_text: str):
    """(V, B, W^-1 as 3x3) of one 68-byte packet, by the layout alone: the
    signature 117, 84, 16 little-endian float32 (accel and gyro offsets 0,
    V, B, W^-1 [0][0], [1][1], [2][2], [0][1], [0][2], [1][2]), the CRC of
    bytes 0-65 least-significant byte first."""
    import struct

    data = bytes.fromhex(hex_text)
    assert len(data) == 68 and data[:2] == bytes((117, 84))
    assert struct.unpack("<H", data[66:68])[0] == _crc16(data[:66])
    f = struct.unpack("<16f", data[2:66])
    assert f[:6] == (0.0,) * 6
    d = f[10:16]
    return list(f[6:9]), f[9], [[d[0], d[3], d[4]], [d[3], d[1], d[5]], [d[4], d[5], d[2]]]


def _same_as_packet(cal: dict, decoded) -> None:
    """The calibration's V, B and W^-1 equal the packet's to float32."""
    v, b, w = decoded
    assert np.array_equal(np.float32(cal["hard_iron_ut"]), np.float32(v)), (cal, decoded)
    assert np.float32(cal["field_ut"]) == np.float32(b)
    assert np.array_equal(np.float32(cal["inv_soft_iron"]), np.float32(w))


#: Packets a 60 s session of the test board may take: the first acceptance,
#: then one per calibration that moved a direction by more than 0.25 deg
#: (measured: see docs/live.md); sending on every acceptance sent 25.
MAX_PACKETS_60_S = 4


def test_send_resends_only_a_moved_calibration_and_the_last_packet_is_the_file(tmp_path):
    """60 s of a 100 Hz board (6000 samples, sent at 1500 lines/s) with
    --send motioncal: few packets, each decoded here from the layout equal
    to its JSON line marked sent, the last one equal to -o."""
    n = 6000
    out, log = tmp_path / "cal.json", tmp_path / "board.json"
    done, _ = run_live(
        tmp_path,
        n,
        ["--send", "motioncal", "-o", str(out)],
        ["--log-out", str(log), "--linger", "1"],
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    packets = json.loads(log.read_text())["packets"]
    lines = [json.loads(s) for s in done.stdout.splitlines()]
    sent = [rec for rec in lines if rec["sent"]]
    print(f"{len(lines)} accepted calibrations, {len(packets)} packets")
    assert 1 <= len(packets) <= MAX_PACKETS_60_S
    assert len(sent) == len(packets) and lines[0]["sent"]
    for rec, pkt in zip(sent, packets, strict=True):
        _same_as_packet(rec, _decode_packet(pkt))
    _same_as_packet(json.loads(out.read_text()), _decode_packet(packets[-1]))
    plural = "s" if len(packets) > 1 else ""
    assert f"{len(packets)} packet{plural} sent; the board echoed" in done.stderr, done.stderr


def test_send_once_sends_the_final_calibration_alone_and_it_is_the_file(tmp_path):
    out, log = tmp_path / "cal.json", tmp_path / "board.json"
    done, _ = run_live(
        tmp_path,
        3000,
        ["--send-once", "--until-accepted", "--timeout-s", "60", "-o", str(out)],
        ["--log-out", str(log), "--linger", "10"],
    )
    assert done.returncode == 0, done.stderr
    packets = json.loads(log.read_text())["packets"]
    lines = [json.loads(s) for s in done.stdout.splitlines()]
    assert len(packets) == 1
    assert lines[-1]["sent"] and not any(rec["sent"] for rec in lines[:-1])
    _same_as_packet(lines[-1], _decode_packet(packets[0]))
    _same_as_packet(json.loads(out.read_text()), _decode_packet(packets[0]))
    assert "1 packet sent; the board echoed" in done.stderr, done.stderr


def test_send_once_to_a_board_gone_says_nothing_was_sent(tmp_path):
    out, log = tmp_path / "cal.json", tmp_path / "board.json"
    done, _ = run_live(
        tmp_path, 3000, ["--send-once", "-o", str(out)], ["--log-out", str(log), "--linger", "0.3"]
    )
    assert done.returncode == 1, done.stderr
    assert "not sent to the board: the board went away" in done.stderr, done.stderr
    assert json.loads(log.read_text())["packets"] == []
    assert json.loads(out.read_text())["accepted"]  # the calibration itself is good


def test_send_once_needs_a_serial_port(tmp_path):
    raw = _raw_file(tmp_path, 400)
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--live", "--send-once", str(raw)], capture_output=True, text=True
    )
    _one_line_error(done, "--send-once", "--serial")
    done = subprocess.run(
        ECOMPASS + ["calibrate", "--send-once", str(raw)], capture_output=True, text=True
    )
    _one_line_error(done, "--send-once", "need --live")


def _sample(mag, accel=None):
    from types import SimpleNamespace

    return SimpleNamespace(mag=np.asarray(mag, float), accel=accel)


def test_coverage_seen_never_falls_while_the_kept_samples_forget():
    """Turned through every direction, then held still for longer than the
    kept samples last: the regions the kept samples reach fall to a few,
    the coverage seen stays; the message is the accepted one from the
    first acceptance on, and the figures are the one-shot fit's of the
    kept samples."""
    from ecompass.live_calibrate import ACCEPTED_MESSAGE, KEEP, Session

    turned = ecompass.simulate(
        "ned",
        n=1500,
        seed=4,
        orientations="uniform",
        hard_iron_ut=live_board.HARD_IRON,
        soft_iron=live_board.SOFT_IRON,
        mag_noise_ut=0.3,
    )
    session = Session(ecompass.OnlineCalibrator(capacity=256))
    before = session.snapshot()
    assert before["coverage_seen_pct"] == 0 and not before["accepted"]
    assert before["message"].startswith("keep turning")
    seen = []
    last_accepted = 0
    for i, (a, m) in enumerate(zip(turned.accel_g, turned.mag_ut, strict=True)):
        if session.add(_sample(m, a)):
            last_accepted = i + 1
        if i % 100 == 99:
            seen.append(session.snapshot()["coverage_seen_pct"])
            assert np.all(session.seen[session.coverage()])  # every region kept is seen
    turned_snap = session.snapshot()
    assert turned_snap["accepted"] and turned_snap["message"] == ACCEPTED_MESSAGE
    # the calibration shown: the one-shot fit of the samples up to the last acceptance
    k = last_accepted
    one_shot = ecompass.calibrate(turned.mag_ut[:k], accel=turned.accel_g[:k])
    assert one_shot.accepted
    assert turned_snap["gaps_pct"] == pytest.approx(100.0 - one_shot.coverage_pct)
    assert turned_snap["variance_pct"] == pytest.approx(one_shot.field_spread_pct)
    assert turned_snap["wobble_pct"] == pytest.approx(one_shot.wobble_pct)
    assert turned_snap["fit_error_pct"] == pytest.approx(one_shot.fit_error_pct)
    rng = np.random.default_rng(5)
    still_mag = turned.mag_ut[0] + 0.3 * rng.standard_normal((KEEP + 500, 3))
    for i, m in enumerate(still_mag):
        session.add(_sample(m, turned.accel_g[0]))
        if i % 500 == 499:
            seen.append(session.snapshot()["coverage_seen_pct"])
            assert np.all(session.seen[session.coverage()])
    kept_pct = 100.0 * session.coverage().mean()
    last = session.snapshot()
    print(f"seen {seen}, kept samples reach {kept_pct:.0f} %")
    assert all(b >= a for a, b in itertools.pairwise(seen))
    assert seen[-1] >= 90.0 and kept_pct <= 5.0
    assert last["message"] == ACCEPTED_MESSAGE and last["samples"] == 1500 + KEEP + 500
    assert last["heading_deg"] is not None and last["calibration"] is not None


class _Port:
    name = "port"

    def __init__(self):
        self.written = []

    def write(self, data):
        self.written.append(bytes(data))


def _echo_lines(cal):
    v, b, w = cal.hard_iron_ut, cal.field_ut, cal.inv_soft_iron
    return (
        "Cal1:0,0,0,0,0,0," + ",".join(f"{x:.4f}" for x in [*v, b]),
        "Cal2:" + ",".join(f"{x:.5f}" for x in np.asarray(w).reshape(9)),
    )


def test_the_echo_of_the_packet_before_is_no_mismatch():
    """Two packets sent back to back: the board's echo of the first, still
    on its way, is not reported as a mismatch with the second; the echo of
    the second matches it; an echo of neither is a mismatch."""
    from ecompass.live_calibrate import Session
    from ecompass.magcal import CalibrationResult

    first, second, other = (
        CalibrationResult(
            hard_iron_ut=np.array([40.0 + dv, -25.0, 30.0]), inv_soft_iron=np.eye(3), field_ut=50.0
        )
        for dv in (0.0, 0.5, 1.0)
    )
    session = Session(ecompass.OnlineCalibrator(capacity=256))
    port = _Port()
    session.send(port, first)
    session.send(port, second)
    assert len(port.written) == 2
    for line in _echo_lines(first):
        assert session.echo(line)
    assert session.echo_ok is None  # still waiting for the second's echo
    for line in _echo_lines(second):
        session.echo(line)
    assert session.echo_ok is True
    session.send(port, other)
    for line in _echo_lines(first):
        session.echo(line)
    assert session.echo_ok is False and "Cal1[0]" in session.echo_problem
