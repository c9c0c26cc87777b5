"""docs/validation.md's examples, read from the page itself so that it cannot
go stale: the external eCompass passes every eCompass scenario of its frame,
answers the rows of its table, and the first example suite passes."""

import csv
import io
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import ecompass
from ecompass.cli import main

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "validation.md"
PY = sys.executable


def fenced_blocks(lang):
    return re.findall(rf"^```{lang}\n(.*?)^```", DOC.read_text(), re.S | re.M)


def external_ecompass_source():
    blocks = [b for b in fenced_blocks("python") if "ECOMPASS_FRAME" in b]
    assert len(blocks) == 1, "docs/validation.md: one python block reading ECOMPASS_FRAME"
    return blocks[0]


@pytest.fixture
def triad(tmp_path):
    path = tmp_path / "triad.py"
    path.write_text(external_ecompass_source())
    return path


def example_rows():
    """The table of rows under the worked example: frame, accel, mag, heading."""
    text = DOC.read_text().split("Rows it must answer", 1)[1]
    rows = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0] in ("ned", "android", "win8"):
            accel = [float(v) for v in cells[2].split(",")]
            mag = [float(v) for v in cells[3].split(",")]
            rows.append((cells[0], cells[1], accel, mag, cells[5]))
        elif rows and not line.startswith("|"):
            break
    return rows


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_documented_external_ecompass_passes_every_ecompass_scenario_of_its_frame(
    frame, triad, capsys
):
    code = main(
        ["validate", "--only", "ecompass", "--frame", frame, "--ecompass-cmd", f"{PY} {triad}"]
    )
    out = capsys.readouterr().out
    n = sum(s.kind == "ecompass" and s.frame == frame for s in ecompass.default_suite())
    assert n >= 7
    assert out.strip().splitlines()[-1] == f"{n} passed, 0 failed", out
    assert code == 0


def test_documented_rows_give_the_documented_heading(triad):
    rows = example_rows()
    assert {r[0] for r in rows} == {"ned", "android", "win8"} and len(rows) >= 10
    names = ["accel_x_g", "accel_y_g", "accel_z_g", "mag_x_ut", "mag_y_ut", "mag_z_ut"]
    for frame, pose, accel, mag, expected in rows:
        stdin = ",".join(names) + "\n" + ",".join(map(repr, accel + mag)) + "\n"
        proc = subprocess.run(
            [PY, str(triad)],
            input=stdin,
            capture_output=True,
            text=True,
            env=dict(os.environ, ECOMPASS_FRAME=frame),
            timeout=60,
        )
        assert proc.returncode == 0, proc.stderr
        (got,) = list(csv.DictReader(io.StringIO(proc.stdout)))
        if expected.startswith("nan"):
            status = re.search(r"`(\w+)`", expected).group(1)
            assert math.isnan(float(got["heading_deg"])) and got["status"] == status, (frame, pose)
        else:
            # independent of the program: the row is the simulation's reading of
            # the pose, rounded to 4 decimals (0.01 deg of heading at most)
            err = (float(got["heading_deg"]) - float(expected) + 180.0) % 360.0 - 180.0
            assert abs(err) < 0.01 and got["status"] == "ok", (frame, pose, got)


def test_first_example_suite_passes_with_its_own_thresholds(tmp_path, capsys):
    suite = tmp_path / "first.toml"
    suite.write_text(fenced_blocks("toml")[0])
    code = main(["validate", "--suite", str(suite)])
    out = capsys.readouterr().out
    assert out.strip().splitlines()[-1] == "2 passed, 0 failed", out
    assert code == 0
    # the bounds are the scenario's: the run's defaults alone fail its noise
    code = main(["validate", "--suite", str(suite), "--json"])
    rep = json.loads(capsys.readouterr().out)
    north = next(s for s in rep["scenarios"] if s["name"] == "our-board-north")
    assert north["metrics"]["heading_rms_deg"] > ecompass.Thresholds().max_heading_rms_deg
