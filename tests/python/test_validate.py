"""The validation harness: our algorithms pass the default suite; wrong,
crashing and hanging external ones fail, named; JSON, HTML and TOML."""
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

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
    assert any(n.startswith("android-") for n in failed) and any(n.startswith("win8-") for n in failed)


def test_external_ecompass_off_by_5_deg_fails_and_names_scenarios(tmp_path, capsys):
    cmd = script(tmp_path, "off5.py", ECOMPASS_SCRIPT.format(frame="os.environ['ECOMPASS_FRAME']",
                                                             offset=5.0))
    code, out, _ = run(["validate", "--only", "ecompass", "--frame", "android",
                        "--ecompass-cmd", cmd], capsys)
    assert code == 1
    assert "android-uniform: heading_rms_deg = 5" in out
    n = sum(s.frame == "android" and s.kind == "ecompass" for s in ecompass.default_suite())
    assert out.strip().endswith(f"0 passed, {n} failed")  # the realistic band's too


def test_external_ecompass_correct_passes(tmp_path, capsys):
    cmd = script(tmp_path, "good.py", ECOMPASS_SCRIPT.format(frame="os.environ['ECOMPASS_FRAME']",
                                                             offset=0.0))
    code, out, _ = run(["validate", "--only", "ecompass", "--frame", "win8", "--ecompass-cmd", cmd],
                       capsys)
    assert code == 0, out


def test_external_frame_mixup_fails(tmp_path, capsys):
    cmd = script(tmp_path, "mixup.py", ECOMPASS_SCRIPT.format(frame="'ned'", offset=0.0))
    code, out, _ = run(["validate", "--only", "ecompass", "--ecompass-cmd", cmd], capsys)
    assert code == 1
    assert "win8-uniform: heading" in out and "ned-uniform: " not in out


def test_external_status_is_read_after_a_byte_order_mark(tmp_path):
    # Some tools write UTF-8 with a BOM; the status column must still count.
    cmd = script(tmp_path, "bom.py", """
        import sys
        n = len(sys.stdin.read().strip().splitlines()) - 1
        sys.stdout.write("\\ufeffstatus,heading_deg\\n" + "free_fall,0\\n" * n)
    """)
    from ecompass.validate import command_ecompass
    sim = ecompass.simulate("ned", n=5, seed=1)
    out = command_ecompass(cmd)("ned", sim.accel_g, sim.mag_ut)
    assert out["status"] is not None and list(out["status"]) == [1] * 5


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
    for cmd, fragment, timeout_s in ((crash, "exited with status 3: boom", "60"),
                                     (hang, "timed out after 1 s", "1"),
                                     (junk, "malformed output", "60")):
        code, out, _ = run(["validate", "--only", "ecompass", "--frame", "ned", "--timeout-s",
                            timeout_s, "--ecompass-cmd", cmd], capsys)
        assert code == 1 and fragment in out, (cmd, out[-400:])
    code, out, _ = run(["validate", "--only", "calibration", "--timeout-s", "60",
                        "--calibration-cmd", crash], capsys)
    assert code == 1 and "exited with status 3" in out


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
    code, out, _ = run(["validate", "--only", "calibration", "--max-cal-heading-rms-deg", "0.01"],
                       capsys)
    assert code == 1 and "cal-hard-full: heading_rms_deg" in out


def test_toml_suite(tmp_path, capsys):
    suite = tmp_path / "suite.toml"
    suite.write_text(textwrap.dedent("""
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
    """))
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
    proc = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                           "--no-first-run", "--disable-background-networking",
                           "--disable-component-update", "--disable-sync",
                           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000",
                           "--dump-dom", report.as_uri()], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-500:]
    dom = proc.stdout
    import re
    m = re.search(r'data-images="(\d+)/(\d+)"', dom)
    assert m and int(m.group(1)) == int(m.group(2)) and int(m.group(2)) >= 4, m
    assert 'id="verdict">PASS' in dom


C_BUILD = os.environ.get("ECOMPASS_C_BUILD")


@pytest.mark.skipif(not C_BUILD, reason="needs the CMake build (make test)")
def test_exported_vectors_compile_and_match_the_core(tmp_path, capsys):
    header = tmp_path / "vectors.h"
    assert run(["export-vectors", "--scenario", "win8-tilt60-noisy", "--n", "32", "-o",
                str(header)], capsys)[0] == 0
    prog = tmp_path / "check.c"
    prog.write_text(textwrap.dedent("""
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
    """))
    exe = tmp_path / "check"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", f"-I{ROOT / 'c' / 'include'}",
                    f"-I{tmp_path}", str(prog), str(ROOT / C_BUILD / "libecompass.a"), "-lm",
                    "-o", str(exe)], check=True)
    assert subprocess.run([str(exe)], capture_output=True, text=True).stdout.strip() == "0"


def test_export_vectors_bad_input(capsys):
    code, _, err = run(["export-vectors", "--scenario", "nope"], capsys)
    assert code == 2 and "no scenario 'nope'" in err
    code, _, err = run(["export-vectors", "--scenario", "cal-hard-full"], capsys)
    assert code == 2 and "calibration scenario" in err


def test_dip_figures_agree_with_the_truth_in_direction():
    rep = ecompass.validate(kinds=("calibration",))
    accepted = [r for r in rep.results if r.metrics.get("accepted")]
    # Full-sphere logs with plausible iron must be accepted, so the check runs.
    full = [r.name for r in rep.results if r.name.endswith("-full")]
    assert full and set(full) <= {r.name for r in accepted}
    for r in accepted:
        assert r.metrics["dip_agrees_with_truth"], r.name
        assert r.metrics["dip_std_deg"] < r.metrics["raw_dip_std_deg"]
