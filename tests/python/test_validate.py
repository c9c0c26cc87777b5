"""The validation harness: our algorithms pass the default suite; wrong,
crashing and hanging external ones fail, named; JSON, HTML and TOML."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import c_header
import pytest

import ecompass
from ecompass.cli import main

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def script(tmp_path, name, body):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return f"{PY} {path}"


ECOMPASS_SCRIPT = """
    import os, sys
    import numpy as np
    import ecompass
    from ecompass.csvio import read_columns
    text = sys.stdin.read()
    names = ["accel_x_g", "accel_y_g", "accel_z_g", "mag_x_ut", "mag_y_ut", "mag_z_ut"]
    cols = read_columns("<stdin>", names, text=text)
    a = np.column_stack([cols[c] for c in names[:3]])
    m = np.column_stack([cols[c] for c in names[3:]])
    frame = {frame}
    att = ecompass.attitude(frame, a, m)
    h = (att.heading_deg + {offset}) % 360
    print("heading_deg,status")
    for v, s in zip(h, att.status_names):
        print("%.9g,%s" % (v, s))
"""


def test_default_suite_passes_in_well_under_a_minute(capsys):
    import time

    t0 = time.monotonic()
    code, out, _ = run(["validate"], capsys)
    assert time.monotonic() - t0 < 60
    assert code == 0
    last = out.strip().splitlines()[-1]
    n = len(ecompass.default_suite())
    assert last == f"{n} passed, 0 failed"


def test_python_api_and_callable():
    rep = ecompass.validate()
    assert rep.passed and not rep.failures

    def broken(frame, accel, mag):  # a frame mix-up: always solved as NED
        return ecompass.attitude("ned", accel, mag)

    rep = ecompass.validate(ecompass=broken, kinds=("ecompass",))
    failed = {r.name for r in rep.results if not r.passed}
    assert failed and all(not n.startswith("ned-") for n in failed)
    assert any(n.startswith("android-") for n in failed) and any(
        n.startswith("win8-") for n in failed
    )


def test_external_ecompass_off_by_5_deg_fails_and_names_scenarios(tmp_path, capsys):
    cmd = script(
        tmp_path,
        "off5.py",
        ECOMPASS_SCRIPT.format(frame="os.environ['ECOMPASS_FRAME']", offset=5.0),
    )
    code, out, _ = run(
        ["validate", "--only", "ecompass", "--frame", "android", "--ecompass-cmd", cmd], capsys
    )
    assert code == 1
    assert "android-uniform: heading_rms_deg = 5" in out
    n = sum(s.frame == "android" and s.kind == "ecompass" for s in ecompass.default_suite())
    assert out.strip().endswith(f"0 passed, {n} failed")  # the realistic band's too


def test_external_ecompass_correct_passes(tmp_path, capsys):
    cmd = script(
        tmp_path,
        "good.py",
        ECOMPASS_SCRIPT.format(frame="os.environ['ECOMPASS_FRAME']", offset=0.0),
    )
    code, out, _ = run(
        ["validate", "--only", "ecompass", "--frame", "win8", "--ecompass-cmd", cmd], capsys
    )
    assert code == 0, out


def test_external_frame_mixup_fails(tmp_path, capsys):
    cmd = script(tmp_path, "mixup.py", ECOMPASS_SCRIPT.format(frame="'ned'", offset=0.0))
    code, out, _ = run(["validate", "--only", "ecompass", "--ecompass-cmd", cmd], capsys)
    assert code == 1
    assert "win8-uniform: heading" in out and "ned-uniform: " not in out


def test_external_status_is_read_after_a_byte_order_mark(tmp_path):
    # Some tools write UTF-8 with a BOM; the status column must still count.
    cmd = script(
        tmp_path,
        "bom.py",
        """
        import sys
        n = len(sys.stdin.read().strip().splitlines()) - 1
        sys.stdout.write("\\ufeffstatus,heading_deg\\n" + "free_fall,0\\n" * n)
    """,
    )
    from ecompass.validate import command_ecompass

    sim = ecompass.simulate("ned", n=5, seed=1)
    out = command_ecompass(cmd)("ned", sim.accel_g, sim.mag_ut)
    assert out["status"] is not None and list(out["status"]) == [1] * 5


def test_external_output_with_comment_lines_reads_status_on_the_rows_of_its_headings(
    tmp_path, capsys
):
    # '#' lines are skipped for heading_deg, so they must be for status too
    cmd = (
        f"{PY} -m ecompass heading --frame $ECOMPASS_FRAME - | "
        "sed -e '1a # produced by ext' -e '$a # end' -e 's/,ok$/,ok # fine/'"
    )
    code, out, err = run(
        ["validate", "--only", "ecompass", "--frame", "ned", "--ecompass-cmd", cmd], capsys
    )
    n = sum(s.kind == "ecompass" and s.frame == "ned" for s in ecompass.default_suite())
    assert out.strip().splitlines()[-1] == f"{n} passed, 0 failed", out + err
    assert code == 0


def test_python_ecompass_status_of_another_length_fails_that_scenario_only():
    def short_status(frame, accel, mag):  # a Python eCompass, status one short
        att = ecompass.attitude(frame, accel, mag)
        return {"heading_deg": att.heading_deg, "status": att.status[:-1]}

    suite = [ecompass.Scenario("a", n=10), ecompass.Scenario("b", n=10, frame="win8")]
    rep = ecompass.validate(ecompass=short_status, suite=suite)
    assert [r.passed for r in rep.results] == [False, False]
    assert all("malformed output" in r.failures[0] for r in rep.results)


CAL_SCRIPT = """
    import json, sys
    import numpy as np
    from ecompass.csvio import read_columns
    cols = read_columns("<stdin>", ["mag_x_ut", "mag_y_ut", "mag_z_ut"], text=sys.stdin.read())
    b = np.column_stack([cols[c] for c in ("mag_x_ut", "mag_y_ut", "mag_z_ut")])
    v = {v}
    print(json.dumps({{"hard_iron_ut": list(v), "inv_soft_iron": np.eye(3).tolist()}}))
"""


def test_wrong_calibration_command_fails(tmp_path, capsys):
    cmd = script(tmp_path, "cal.py", CAL_SCRIPT.format(v="b.mean(axis=0)"))  # the naive mean
    code, out, _ = run(["validate", "--only", "calibration", "--calibration-cmd", cmd], capsys)
    assert code == 1
    assert "cal-hard-soft-full: false accept" in out
    assert "cal-hard-soft-flat: accepted a calibration this coverage cannot support" in out


def test_crashing_hanging_and_malformed_commands_fail_without_stalling(tmp_path, capsys):
    crash = script(tmp_path, "crash.py", "import sys\nsys.stderr.write('boom\\n')\nsys.exit(3)\n")
    hang = script(tmp_path, "hang.py", "import time\ntime.sleep(30)\n")
    junk = script(tmp_path, "junk.py", "print('not,a,heading')\nprint('1,2,3')\n")
    # only the hanging command meets its timeout: the others end by
    # themselves, given time enough for a loaded machine to start them
    for cmd, fragment, timeout_s in (
        (crash, "exited with status 3: boom", "60"),
        (hang, "timed out after 1 s", "1"),
        (junk, "malformed output", "60"),
    ):
        code, out, _ = run(
            [
                "validate",
                "--only",
                "ecompass",
                "--frame",
                "ned",
                "--timeout-s",
                timeout_s,
                "--ecompass-cmd",
                cmd,
            ],
            capsys,
        )
        assert code == 1 and fragment in out, (cmd, out[-400:])
    code, out, _ = run(
        ["validate", "--only", "calibration", "--timeout-s", "60", "--calibration-cmd", crash],
        capsys,
    )
    assert code == 1 and "exited with status 3" in out


def _gone(pid: int) -> bool:
    """The process has exited (absent, or a zombie waiting for its reaper)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return True
    return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize(
    "body, timeout_s, fragment",
    [
        # a grandchild (double fork) and the shell's own child, both still running at the timeout
        # (5 s: time to start both at load 6)
        ("(sleep 300 & echo $! > {pids}); sleep 299 & echo $! >> {pids}; wait", 5.0, "timed out"),
        # a background child with its own stdio, still running when the command exits 0
        ("sleep 298 < /dev/null > /dev/null 2>&1 & echo $! > {pids}", 60.0, None),
    ],
)
def test_a_command_leaves_no_process_behind(tmp_path, body, timeout_s, fragment):
    from ecompass.errors import AlgorithmError
    from ecompass.shell import run_checked

    pids = tmp_path / "pids"
    cmd = body.format(pids=pids)
    if fragment:
        with pytest.raises(AlgorithmError, match=fragment):
            run_checked(cmd, "command", timeout_s)
    else:
        assert run_checked(cmd, "command", timeout_s) == b""
    started = [int(x) for x in pids.read_text().split()]
    assert started
    import time

    t_end = time.monotonic() + 20  # SIGKILL is prompt; the bound holds under load
    while not all(map(_gone, started)) and time.monotonic() < t_end:
        time.sleep(0.05)
    assert all(map(_gone, started)), started


def test_a_flood_of_output_fails_that_scenario_in_bounded_memory(tmp_path):
    import resource

    suite = tmp_path / "s.toml"
    suite.write_text('[[scenario]]\nname = "a"\nn = 20\n[[scenario]]\nname = "b"\nn = 20\n')

    def one_gib():  # the run and the command under 1 GiB of address space
        resource.setrlimit(resource.RLIMIT_AS, (2**30, 2**30))

    proc = subprocess.run(
        [
            PY,
            "-m",
            "ecompass",
            "validate",
            "--suite",
            str(suite),
            "--ecompass-cmd",
            "cat > /dev/null; yes 1",
            "--timeout-s",
            "600",
        ],
        capture_output=True,
        text=True,
        preexec_fn=one_gib,
        timeout=900,
    )
    assert proc.returncode == 1, proc.stderr
    assert proc.stdout.count("malformed output: command printed more than 64 MiB") == 2


def test_json_matches_the_table(capsys):
    code, table, _ = run(["validate", "--frame", "ned"], capsys)
    code_j, out, _ = run(["validate", "--frame", "ned", "--json"], capsys)
    assert code == code_j == 0
    data = json.loads(out)
    rows = {line.split()[0]: line.split()[-1] for line in table.splitlines()[2:-1] if line.strip()}
    assert {s["name"]: ("PASS" if s["passed"] else "FAIL") for s in data["scenarios"]} == rows
    assert data["passed"] is True and data["thresholds"]["max_heading_rms_deg"] == 0.5
    assert data["scenarios"] and all(s["frame"] == "ned" for s in data["scenarios"])


def test_thresholds_on_the_command_line(capsys):
    code, out, _ = run(
        ["validate", "--only", "calibration", "--max-cal-heading-rms-deg", "0.01"], capsys
    )
    assert code == 1 and "cal-hard-full: heading_rms_deg" in out


def test_toml_suite(tmp_path, capsys):
    suite = tmp_path / "suite.toml"
    suite.write_text(
        textwrap.dedent("""
        [defaults]
        n = 500
        [[scenario]]
        name = "pinned-ned"
        frame = "ned"
        orientations = "euler"
        [[scenario]]
        name = "pinned-cal"
        kind = "calibration"
        frame = "win8"
        n = 300
        hard_iron_ut = [30, -40, 50]
        soft_iron = [[1.1, 0.02, 0], [0.02, 0.95, 0], [0, 0, 1.0]]
        mag_noise_ut = 0.2
    """)
    )
    code, out, _ = run(["validate", "--suite", str(suite)], capsys)
    assert code == 0 and out.strip().endswith("2 passed, 0 failed")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[scenario]]\nname = 'x'\nframe = 'enu'\n")
    code, _, err = run(["validate", "--suite", str(bad)], capsys)
    assert code == 2 and "unknown frame" in err
    bad.write_text("[[scenario\n")
    code, _, err = run(["validate", "--suite", str(bad)], capsys)
    assert code == 2 and "not valid TOML" in err


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(not CHROMIUM, reason="Debian's chromium is not installed (.ci/run installs it)")
def test_html_report_opens_in_headless_chromium_and_shows_its_images(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    report = tmp_path / "report.html"
    code, _, _ = run(["validate", "--report", str(report)], capsys)
    assert code == 0 and report.stat().st_size > 10000
    proc = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={tmp_path / 'profile'}",
            "--virtual-time-budget=5000",
            "--dump-dom",
            report.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-500:]
    dom = proc.stdout
    import re

    m = re.search(r'data-images="(\d+)/(\d+)"', dom)
    assert m and int(m.group(1)) == int(m.group(2)) and int(m.group(2)) >= 4, m
    assert 'id="verdict">PASS' in dom


C_BUILD = os.environ.get("ECOMPASS_C_BUILD")


@pytest.mark.skipif(not C_BUILD, reason="needs the CMake build (make test)")
@pytest.mark.needs_cc
def test_exported_vectors_compile_and_match_the_core(tmp_path, capsys):
    header = tmp_path / "vectors.h"
    assert (
        run(
            ["export-vectors", "--scenario", "win8-tilt60-noisy", "--n", "32", "-o", str(header)],
            capsys,
        )[0]
        == 0
    )
    prog = tmp_path / "check.c"
    prog.write_text(
        textwrap.dedent("""
        #include <stdio.h>
        #include "ecompass/compass.h"
        #include "vectors.h"
        int main(void) {
            int i, bad = 0;
            for (i = 0; i < WIN8_TILT60_NOISY_N; ++i) {
                ec_vec3 a = {WIN8_TILT60_NOISY_ACCEL_G[i][0], WIN8_TILT60_NOISY_ACCEL_G[i][1],
                             WIN8_TILT60_NOISY_ACCEL_G[i][2]};
                ec_vec3 m = {WIN8_TILT60_NOISY_MAG_UT[i][0], WIN8_TILT60_NOISY_MAG_UT[i][1],
                             WIN8_TILT60_NOISY_MAG_UT[i][2]};
                ec_attitude att;
                float e;
                if (ec_compass_solve(WIN8_TILT60_NOISY_FRAME, a, m, NULL, &att) !=
                    (ec_compass_status)WIN8_TILT60_NOISY_STATUS[i]) bad++;
                e = att.heading_deg - WIN8_TILT60_NOISY_HEADING_DEG[i];
                e = e > 180 ? e - 360 : e < -180 ? e + 360 : e;
                if (e > 2.0f || e < -2.0f) bad++;
            }
            printf("%d\\n", bad);
            return bad != 0;
        }
    """)
    )
    exe = tmp_path / "check"
    subprocess.run(
        [
            "cc",
            "-std=c99",
            "-Wall",
            "-Werror",
            f"-I{ROOT / 'c' / 'include'}",
            f"-I{tmp_path}",
            str(prog),
            str(ROOT / C_BUILD / "libecompass.a"),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
    )
    assert subprocess.run([str(exe)], capture_output=True, text=True).stdout.strip() == "0"


def test_export_vectors_bad_input(capsys):
    code, _, err = run(["export-vectors", "--scenario", "nope"], capsys)
    assert code == 2 and "no scenario 'nope'" in err
    code, _, err = run(["export-vectors", "--scenario", "cal-hard-full"], capsys)
    assert code == 2 and "calibration scenario" in err


SUFFIXES = (
    "_VECTORS_H",
    "_N",
    "_FRAME",
    "_ACCEL_G",
    "_MAG_UT",
    "_ACCEL_COUNTS",
    "_MAG_COUNTS",
    "_HEADING_DEG",
    "_ROLL_DEG",
    "_PITCH_DEG",
    "_STATUS",
)


@pytest.mark.needs_cc
@pytest.mark.parametrize(
    "name, ident",
    [
        ("ned-euler", "NED_EULER"),
        ("x */ int injected(void) { return 42; } /*", "X_INT_INJECTED_VOID_RETURN_42"),
        ("1st-board", "V_1ST_BOARD"),
        ("\u00fcn\u00efcode", "N_CODE"),
        ("/*/", "V"),
        ("ok\u001b[2J\u001b]0;pwned\u0007\nnext line", "OK_2J_0_PWNED_NEXT_LINE"),
    ],
)
def test_exported_header_compiles_and_defines_only_its_own_names_whatever_the_name(
    name, ident, tmp_path, capsys
):
    suite = tmp_path / "s.toml"
    suite.write_text(f"[[scenario]]\nname = {json.dumps(name)}\nn = 10\n")
    header = tmp_path / "v.h"
    code, _, err = run(
        [
            "export-vectors",
            "--suite",
            str(suite),
            "--scenario",
            name,
            "--n",
            "3",
            "-o",
            str(header),
        ],
        capsys,
    )
    assert code == 0, err
    text = header.read_text(encoding="ascii")  # escapes, not raw bytes
    assert "\x1b" not in text
    names, body = c_header.names_defined(header, tmp_path)
    assert names == {ident + s for s in SUFFIXES}
    assert "injected" not in body and "return" not in body  # nothing of the name is code


def test_dip_figures_agree_with_the_truth_in_direction():
    rep = ecompass.validate(kinds=("calibration",))
    accepted = [r for r in rep.results if r.metrics.get("accepted")]
    # Full-sphere logs with plausible iron must be accepted, so the check runs.
    full = [r.name for r in rep.results if r.name.endswith("-full")]
    assert full and set(full) <= {r.name for r in accepted}
    for r in accepted:
        assert r.metrics["dip_agrees_with_truth"], r.name
        assert r.metrics["dip_std_deg"] < r.metrics["raw_dip_std_deg"]


def one_line_refusal(result, *fragments):
    code, _, err = result
    assert code == 2 and err.count("\n") == 1 and err.startswith("ecompass: error: "), err
    for fragment in fragments:
        assert fragment in err, err


@pytest.mark.parametrize("date", ["9999-12-31", "0001-01-01", "1899-12-31", "2101-01-01"])
def test_a_date_outside_the_years_1900_to_2100_is_refused_in_one_line(date, tmp_path, capsys):
    import datetime

    one_line_refusal(
        run(
            ["simulate", "--frame", "ned", "--n", "5", "--location", "52,0", "--date", date], capsys
        ),
        "date",
    )
    for value in (date, f'"{date}"'):  # a TOML date and a string
        suite = tmp_path / "s.toml"
        suite.write_text(f'[[scenario]]\nname = "a"\nn = 10\nlocation = [52, 0]\ndate = {value}\n')
        one_line_refusal(run(["validate", "--suite", str(suite)], capsys), "date")
        one_line_refusal(
            run(["export-vectors", "--suite", str(suite), "--scenario", "a"], capsys), "date"
        )
    with pytest.raises(ecompass.InputError, match="date"):
        ecompass.geomag(52, 0, date=datetime.date.fromisoformat(date))
    with pytest.raises(ecompass.InputError, match="date"):
        ecompass.geomag(52, 0, date=date)


def test_geomag_refuses_out_of_range_numbers_as_input_errors():
    for kw in (dict(date=10**400), dict(alt_km=10**400), dict(date=complex(2026, 1))):
        with pytest.raises(ecompass.InputError):
            ecompass.geomag(52, 0, **kw)
    with pytest.raises(ecompass.InputError, match="latitude"):
        ecompass.geomag(10**400, 0)


@pytest.mark.parametrize(
    "body, fragment",
    [
        ("x = " + "[" * 1200 + "]" * 1200, "nested too deeply"),
        ("x = " + "{a = " * 1200 + "1" + "}" * 1200, "nested too deeply"),
        ("[defaults]\nthresholds = " + "{a = " * 1200 + "1" + "}" * 1200, "nested too deeply"),
        ('[[scenario]]\nname = "a"\nn = ' + "9" * 5000, "not valid TOML"),
    ],
)
def test_a_suite_nested_too_deeply_or_with_a_huge_integer_is_refused_in_one_line(
    body, fragment, tmp_path, capsys
):
    suite = tmp_path / "s.toml"
    suite.write_text(body + "\n")
    one_line_refusal(run(["validate", "--suite", str(suite)], capsys), str(suite), fragment)
    one_line_refusal(
        run(["export-vectors", "--suite", str(suite), "--scenario", "a"], capsys), fragment
    )


def _executable(path, body):
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return path


def test_target_builds_and_runs_only_the_packages_own_tree_or_the_one_named(
    tmp_path, monkeypatch, capsys
):
    # a tree planted above the working directory, its run.sh leaving a marker
    planted, marker = tmp_path / "t", tmp_path / "planted-ran"
    (planted / "c" / "src").mkdir(parents=True)
    (planted / "cmake" / "m4f").mkdir(parents=True)
    for name in ("m4f.ld", "startup.c", "validate_main.c"):
        (planted / "cmake" / "m4f" / name).write_text("\n")
    _executable(planted / "cmake" / "m4f" / "run.sh", f"echo ran > {marker}\nexit 1\n")
    # a toolchain that needs no ARM: gcc writes its -o file, QEMU fails
    stubs = tmp_path / "bin"
    stubs.mkdir()
    _executable(
        stubs / "arm-none-eabi-gcc",
        'while [ $# -gt 0 ]; do [ "$1" = -o ] && : > "$2"; shift; done\n',
    )
    _executable(stubs / "qemu-system-arm", "exit 1\n")
    monkeypatch.setenv("PATH", f"{stubs}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.delenv("ECOMPASS_SOURCE_DIR", raising=False)
    suite = tmp_path / "s.toml"
    suite.write_text('[[scenario]]\nname = "a"\nn = 10\n')
    (planted / "sub" / "dir").mkdir(parents=True)
    monkeypatch.chdir(planted / "sub" / "dir")
    code, out, err = run(["validate", "--target", "m4f", "--suite", str(suite)], capsys)
    assert code == 1 and "a: target run exited with status 1" in out, out + err
    assert not marker.exists()
    assert sorted(p.name for p in planted.iterdir()) == ["c", "cmake", "sub"]  # nothing written
    # named with --source, the tree is the user's choice
    code, out, _ = run(
        ["validate", "--target", "m4f", "--suite", str(suite), "--source", str(planted)], capsys
    )
    assert code == 1 and marker.read_text() == "ran\n"
    one_line_refusal(
        run(["validate", "--target", "m4f", "--source", str(tmp_path / "bin")], capsys),
        "--source",
        "not an ecompass source tree",
    )
    one_line_refusal(run(["validate", "--source", str(planted)], capsys), "--target")


ESCAPES_NAME = "ok\u001b[2J\u001b]0;pwned\u0007"
RAW_CONTROLS = "\x1b\x07\u202e\r"


def test_control_characters_in_names_are_escaped_in_tables_and_messages(tmp_path, capsys):
    suite = tmp_path / "s.toml"
    suite.write_text(
        f"[[scenario]]\nname = {json.dumps(ESCAPES_NAME)}\nn = 20\n"
        '[[scenario]]\nname = "b\\u202ec"\nn = 20\n'
    )
    code, out, err = run(["validate", "--suite", str(suite), "--max-heading-rms-deg", "0"], capsys)
    assert code == 1 and not any(c in out + err for c in RAW_CONTROLS)
    # in the table and again in the failures
    assert out.count("ok\\x1b[2J\\x1b]0;pwned\\x07") == 2 and out.count("b\\u202ec") == 2
    code, out, err = run(
        ["validate", "--suite", str(suite), "--ecompass-cmd", "echo '\x1b[2J' >&2; exit 3"], capsys
    )  # the command and its stderr
    assert code == 1 and not any(c in out + err for c in RAW_CONTROLS)
    assert "echo '\\x1b[2J' >&2; exit 3" in out and "status 3: \\x1b[2J" in out
    # messages: a scenario list, a file name
    one_line_refusal(
        run(["export-vectors", "--suite", str(suite), "--scenario", "nope"], capsys), "ok\\x1b[2J"
    )
    code, _, err = run(["heading", "--frame", "ned", str(tmp_path / "a\x1b[2Jb\rc.csv")], capsys)
    one_line_refusal((code, "", err), "a\\x1b[2Jb\\rc.csv")
    assert not any(c in err for c in RAW_CONTROLS)
    # a live session's closing line names its source
    log = tmp_path / "x\x1b]0;t\x07.csv"
    ecompass.simulate("ned", n=300, seed=2, orientations="uniform", mag_noise_ut=0.3).to_csv(log)
    code, _, err = run(["calibrate", "--live", str(log), "-o", str(tmp_path / "cal.json")], capsys)
    assert code == 0 and "x\\x1b]0;t\\x07.csv: end of input" in err, err
    assert not any(c in err for c in RAW_CONTROLS)


def test_report_draws_a_name_with_dollar_signs_literally(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    suite = tmp_path / "s.toml"
    suite.write_text(
        '[[scenario]]\nname = "bad$^{$name"\nn = 20\n'
        '[[scenario]]\nname = "cal$_{$"\nkind = "calibration"\nn = 100\n'
        'expect = "any"\n'
    )
    report = tmp_path / "r.html"
    code, out, err = run(["validate", "--suite", str(suite), "--report", str(report)], capsys)
    assert code == 0, err
    assert "bad$^{$name" in report.read_text()


def test_a_suite_with_a_byte_order_mark_is_read_as_csv_files_are(tmp_path, capsys):
    suite = tmp_path / "s.toml"
    suite.write_bytes(b'\xef\xbb\xbf[[scenario]]\nname = "a"\nn = 10\n')
    code, out, err = run(["validate", "--suite", str(suite)], capsys)
    assert code == 0 and out.strip().endswith("1 passed, 0 failed"), err


@pytest.mark.parametrize(
    "duration_s, fragment",
    [
        ("2000", "is 200001 samples, at most 100000"),
        ("1e308", "too many samples, at most 100000"),
    ],
)
def test_a_suite_motion_too_long_quotes_the_suites_limit(duration_s, fragment, tmp_path, capsys):
    suite = tmp_path / "s.toml"
    suite.write_text(f'[[scenario]]\nname = "a"\nmotion = "handheld"\nduration_s = {duration_s}\n')
    one_line_refusal(run(["validate", "--suite", str(suite)], capsys), "scenario 'a'", fragment)


def test_simulate_motion_of_an_infinite_length_is_refused(capsys):
    one_line_refusal(
        run(
            ["simulate", "--frame", "ned", "--motion", "handheld", "--duration-s", "1e308"], capsys
        ),
        "too many samples, at most 10000000",
    )


@pytest.mark.parametrize("field, value", [("odr_hz", "-1"), ("duration_s", "0"), ("hold_s", "-2")])
def test_a_scenario_message_names_the_scenario_once(field, value, tmp_path, capsys):
    suite = tmp_path / "s.toml"
    suite.write_text(f'[[scenario]]\nname = "a"\nmotion = "six-pose"\n{field} = {value}\n')
    code, _, err = run(["validate", "--suite", str(suite)], capsys)
    one_line_refusal((code, "", err), field)
    assert err.count("scenario 'a'") == 1, err


def test_a_scenario_of_an_unknown_kind_is_named_not_dropped():
    with pytest.raises(ecompass.InputError, match="scenario 'a': kind must be"):
        ecompass.validate(suite=[ecompass.Scenario("a", kind="compass")])


def test_a_command_that_cannot_run_at_its_first_scenario_is_a_usage_error(tmp_path, capsys):
    missing = str(tmp_path / "my_compass")
    one_line_refusal(
        run(["validate", "--ecompass-cmd", missing], capsys),
        "--ecompass-cmd",
        "status 127",
        "not found",
    )
    (tmp_path / "plain.txt").write_text("not a program\n")
    one_line_refusal(
        run(
            ["validate", "--only", "calibration", "--calibration-cmd", str(tmp_path / "plain.txt")],
            capsys,
        ),
        "--calibration-cmd",
        "status 126",
    )


def test_a_command_that_ran_once_and_then_exits_127_fails_its_scenarios(tmp_path, capsys):
    # the first run works; later ones exit 127 (the algorithm's own failure)
    marker = tmp_path / "ran-once"
    good = script(
        tmp_path,
        "good.py",
        ECOMPASS_SCRIPT.format(frame="os.environ['ECOMPASS_FRAME']", offset=0.0),
    )
    cmd = f"if [ -e {marker} ]; then exit 127; fi; touch {marker}; {good}"
    code, out, _ = run(
        ["validate", "--only", "ecompass", "--frame", "ned", "--ecompass-cmd", cmd], capsys
    )
    n = sum(s.kind == "ecompass" and s.frame == "ned" for s in ecompass.default_suite())
    assert code == 1 and out.strip().endswith(f"1 passed, {n - 1} failed"), out
    assert out.count("command exited with status 127") == n - 1


@pytest.mark.parametrize(
    "thresholds, fragment",
    [
        (dict(max_heading_rms_deg="1"), "thresholds.max_heading_rms_deg"),
        (dict(max_heading_rms_deg=float("nan")), "thresholds.max_heading_rms_deg"),
        (dict(max_heading_p99_deg=None), "thresholds.max_heading_p99_deg"),
        (dict(max_false_flags=1.5), "thresholds.max_false_flags must be an integer"),
        (dict(min_degenerate_flagged_pct=101), "thresholds.min_degenerate_flagged_pct"),
    ],
)
def test_python_validate_refuses_bad_thresholds_as_input_errors(thresholds, fragment):
    with pytest.raises(ecompass.InputError, match=fragment):
        ecompass.validate(
            suite=[ecompass.Scenario("a", n=10)], thresholds=ecompass.Thresholds(**thresholds)
        )
    with pytest.raises(ecompass.InputError, match="expected a Thresholds"):
        ecompass.validate(suite=[ecompass.Scenario("a", n=10)], thresholds=thresholds)


class _TwoLongNotIterable:
    """An object whose len() is 2 but that cannot be unpacked into a pair."""

    def __len__(self):
        return 2


@pytest.mark.parametrize(
    "field, fragment",
    [
        (dict(hard_iron_ut=None), "scenario 'a': hard_iron_ut needs 3 numbers"),
        (dict(location=5), "scenario 'a': location must be"),
        (dict(thresholds=5), "scenario 'a': thresholds must be"),
        (dict(thresholds=(_TwoLongNotIterable(),)), "scenario 'a': thresholds must be"),
        (dict(accel_noise_g="x"), "scenario 'a': accel_noise_g"),
    ],
)
def test_python_scenario_fields_of_a_wrong_type_are_input_errors_naming_it(field, fragment):
    with pytest.raises(ecompass.InputError, match=fragment):
        ecompass.validate(suite=[ecompass.Scenario("a", n=10, **field)])


def test_an_empty_report_name_is_refused_before_the_run(capsys):
    one_line_refusal(
        run(["validate", "--frame", "ned", "--report", ""], capsys), "--report: empty file name"
    )


def test_inspect_report_escapes_the_names_it_quotes(tmp_path, capsys):
    log = tmp_path / "p\x1b[2Jq.csv"
    ecompass.simulate("ned", n=300, seed=1, orientations="uniform").to_csv(log)
    code, out, err = run(["inspect", str(log)], capsys)
    assert code in (0, 1) and "p\\x1b[2Jq.csv" in out
    assert not any(c in out + err for c in RAW_CONTROLS)
