"""`ecompass validate --target m4f`: the eCompass scenarios on the emulated
Cortex-M4F agree with the host, a user's runner is used, and a failing or
malformed target run fails the scenario (skipped without QEMU or arm-gcc)."""

import json
import pathlib
import shutil
import stat
import subprocess

import pytest

from ecompass.cli import main
from ecompass.scenarios import default_suite
from ecompass.validate import validate

ROOT = pathlib.Path(__file__).resolve().parents[2]
pytestmark = [
    pytest.mark.needs_cc("arm-none-eabi-gcc"),
    pytest.mark.skipif(shutil.which("qemu-system-arm") is None, reason="needs qemu-system-arm"),
]


@pytest.fixture(scope="module")
def _image_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(autouse=True)
def _source_tree(monkeypatch, _image_cache):
    monkeypatch.setenv("ECOMPASS_SOURCE_DIR", str(ROOT))
    monkeypatch.setenv("XDG_CACHE_HOME", str(_image_cache))  # the image built once, not in ~


def _n(frame):
    """The default suite's eCompass scenarios of a frame (the realistic band adds some)."""
    return sum(s.frame == frame and s.kind == "ecompass" for s in default_suite())


def _script(path, body):
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


def test_target_metrics_agree_with_the_host():
    from ecompass.target import target_ecompass

    suite = [s for s in default_suite() if s.frame == "win8"]
    host = validate(suite=suite, kinds=("ecompass",))
    m4f = validate(ecompass=target_ecompass("m4f", timeout_s=60), suite=suite, kinds=("ecompass",))
    assert m4f.passed and "Cortex-M4F" in m4f.algorithms["ecompass"]
    for h, t in zip(host.results, m4f.results, strict=True):
        for key in (
            "heading_rms_deg",
            "heading_max_deg",
            "roll_rms_deg",
            "pitch_rms_deg",
            "inclination_rms_deg",
        ):
            # seeded_vectors.txt's angle tolerance, 1e-4 deg
            assert abs(h.metrics[key] - t.metrics[key]) <= 1e-4, (h.name, key)
        assert h.metrics["false_flags"] == t.metrics["false_flags"] == 0
        assert h.metrics["degenerate_flagged"] == t.metrics["degenerate_flagged"]


def test_cli_prints_the_table(capsys):
    code = main(["validate", "--target", "m4f", "--frame", "android", "--json"])
    out, err = capsys.readouterr()
    rep = json.loads(out)
    assert code == 0 and rep["passed"]
    assert [s["kind"] for s in rep["scenarios"]] == ["ecompass"] * _n("android")
    assert "QEMU" in rep["algorithms"]["ecompass"]


def test_users_runner_is_called(tmp_path, capsys):
    log = tmp_path / "calls.log"
    runner = _script(
        tmp_path / "runner.sh", f'echo "$@" >> {log}\nexec {ROOT}/cmake/m4f/run.sh "$@"\n'
    )
    code = main(["validate", "--target-cmd", str(runner), "--frame", "ned"])
    out, _ = capsys.readouterr()
    calls = log.read_text().splitlines()
    assert code == 0 and f"{_n('ned')} passed" in out
    assert len(calls) == _n("ned") and all(
        c.split()[1] == "ned" and c.endswith("out.bin") for c in calls
    )


def test_failing_runner_fails_every_scenario(tmp_path, capsys):
    runner = _script(tmp_path / "bad.sh", 'echo "probe not connected" >&2\nexit 3\n')
    code = main(["validate", "--target-cmd", str(runner), "--frame", "win8"])
    out, _ = capsys.readouterr()
    assert code == 1
    assert out.count("target run exited with status 3: probe not connected") == _n("win8")


def test_truncated_output_is_malformed(tmp_path, capsys):
    runner = _script(
        tmp_path / "short.sh",
        f'{ROOT}/cmake/m4f/run.sh "$@" || exit $?\nhead -c 100 "$4" > "$4.x" && mv "$4.x" "$4"\n',
    )
    code = main(["validate", "--target-cmd", str(runner), "--frame", "ned", "--json"])
    rep = json.loads(capsys.readouterr()[0])
    assert code == 1
    assert all("malformed target output" in s["failures"][0] for s in rep["scenarios"])


def test_usage_errors_exit_2(tmp_path, capsys):
    code = main(["validate", "--target-image", str(tmp_path / "none.elf")])
    err = capsys.readouterr()[1]
    assert code == 2 and err.count("\n") == 1 and "--target-image" in err
    code = main(["validate", "--target", "m4f", "--only", "calibration"])
    err = capsys.readouterr()[1]
    assert code == 2 and err.count("\n") == 1


USER_SOLVE = r"""
#include "ecompass/compass.h"
/* a user's eCompass: ours, 5 deg off */
int ec_target_solve(ec_frame frame, const float a[3], const float m[3], float out[4])
{
    ec_vec3 av = {a[0], a[1], a[2]}, mv = {m[0], m[1], m[2]};
    ec_attitude att;
    const int st = (int)ec_compass_solve(frame, av, mv, 0, &att);
    out[0] = att.heading_deg + 5.0f;
    out[1] = out[2] = out[3] = __builtin_nanf("");
    return st;
}
"""


def test_users_image_replaces_our_ecompass(tmp_path, capsys):
    from ecompass.target import M4F_CFLAGS

    user = tmp_path / "mine.c"
    user.write_text(USER_SOLVE)
    elf = tmp_path / "mine.elf"
    m4f = ROOT / "cmake" / "m4f"
    subprocess.run(
        [
            "arm-none-eabi-gcc",
            *M4F_CFLAGS,
            f"-I{ROOT / 'c' / 'include'}",
            *map(str, sorted((ROOT / "c" / "src").glob("*.c"))),
            str(m4f / "startup.c"),
            str(m4f / "validate_main.c"),
            str(user),
            "-nostartfiles",
            "--specs=nano.specs",
            "--specs=rdimon.specs",
            "-T",
            str(m4f / "m4f.ld"),
            "-Wl,--gc-sections",
            "-lm",
            "-o",
            str(elf),
        ],
        check=True,
    )
    code = main(["validate", "--target-image", str(elf), "--frame", "ned", "--json"])
    rep = json.loads(capsys.readouterr()[0])
    assert code == 1 and "mine.elf" in rep["algorithms"]["ecompass"]
    for s in rep["scenarios"]:
        assert abs(s["metrics"]["heading_rms_deg"] - 5.0) < 0.3, s["name"]
        assert "roll_rms_deg" not in s["metrics"]  # not reported by this eCompass
        assert any(f.startswith("heading_rms_deg") for f in s["failures"])


def test_no_source_tree_is_a_usage_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ECOMPASS_SOURCE_DIR", str(tmp_path))
    code = main(["validate", "--target", "m4f"])
    err = capsys.readouterr()[1]
    assert code == 2 and err.count("\n") == 1 and "ECOMPASS_SOURCE_DIR" in err


def test_unknown_frame_argument_is_refused_by_the_image(tmp_path):
    from ecompass.target import build_image

    elf = build_image(ROOT, tmp_path)
    proc = subprocess.run(
        [str(ROOT / "cmake/m4f/run.sh"), str(elf), "north", "a", "b"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and "unknown frame north" in proc.stdout + proc.stderr


def test_the_installed_package_builds_its_own_sources_from_any_directory(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.delenv("ECOMPASS_SOURCE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    suite = [s for s in default_suite() if s.name == "ned-euler"]
    (tmp_path / "s.toml").write_text(
        '[[scenario]]\nname = "ned-euler"\norientations = "euler"\nseed = 11\n'
    )
    code = main(["validate", "--target", "m4f", "--suite", "s.toml"])
    out = capsys.readouterr()[0]
    assert suite and code == 0 and out.strip().endswith("1 passed, 0 failed"), out
    assert [p.name for p in (tmp_path / "cache" / "ecompass").iterdir()][0].startswith("m4f-")
