"""How the CLI reads its input: standard input like a file, RFC 4180
quoting, the schema's saturated flag, a pipe like a file, the bounds on
lines and files, one stderr line on error, ASCII numbers only.

Commands run in-process through ``main(argv)`` (warnings are errors);
standard input is replaced by a byte stream where a test reads it, and a
real pipe (subprocess) is used where the pipe itself is the point.
"""
import io
import pathlib
import subprocess
import sys
import warnings

import numpy as np
import pytest

import ecompass
from ecompass.cli import main


def run(argv, capsys):
    """main(argv) with every warning an error; (code, stdout, stderr)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def refused(result, *fragments):
    code, out, err = result
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error: "), err
    for fragment in fragments:
        assert fragment in err, err


def with_stdin(monkeypatch, data: bytes):
    """Standard input holding ``data``, with a binary buffer as a real one has."""
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8"))


def sim_csv(path, n=300, seed=3, **kw):
    ecompass.simulate("ned", n=n, seed=seed, orientations="uniform", **kw).to_csv(path)
    return path


# -- standard input is read like the same file by name ----------------------

def test_accel_calibration_reads_stdin_like_the_file(tmp_path, capsys, monkeypatch):
    path = sim_csv(tmp_path / "s.csv", n=200)
    by_name = run(["calibrate", "--sensor", "accel", path], capsys)
    assert by_name[0] == 0, by_name[2]
    with_stdin(monkeypatch, path.read_bytes())
    piped = run(["calibrate", "--sensor", "accel", "-"], capsys)
    assert piped == by_name


# -- RFC 4180 quoting in headers and cells ----------------------------------

PHYPHOX_HEADER = ('"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)",'
                  '"Acceleration z (m/s^2)","Magnetic field x (\u00b5T)",'
                  '"Magnetic field y (\u00b5T)","Magnetic field z (\u00b5T)"')


def _phyphox_rows(n=50):
    sim = ecompass.simulate("ned", n=n, seed=5, orientations="uniform")
    accel = sim.accel_g.astype(float) * 9.80665
    mag = sim.mag_ut.astype(float)
    return [[f"{0.01 * i:.2f}", *(f"{v:.6f}" for v in accel[i]), *(f"{v:.4f}" for v in mag[i])]
            for i in range(n)]


def test_quoted_phyphox_header_reads_as_the_same_names_unquoted(tmp_path, capsys):
    rows = _phyphox_rows()
    plain = tmp_path / "plain.csv"
    plain.write_text(PHYPHOX_HEADER.replace('"', "") + "\n"
                     + "".join(",".join(r) + "\n" for r in rows), encoding="utf-8")
    quoted = tmp_path / "quoted.csv"
    quoted.write_text(PHYPHOX_HEADER + "\n" + "".join(",".join(r) + "\n" for r in rows),
                      encoding="utf-8")
    want = run(["heading", "--frame", "ned", plain], capsys)
    assert want[0] == 0, want[2]
    assert "m/s2" in want[2] and "uT" in want[2]
    got = run(["heading", "--frame", "ned", quoted], capsys)
    assert got[0] == 0, got[2]
    assert got[1] == want[1]
    assert got[1].splitlines()[0].startswith("Time (s),roll_deg,")
    assert got[2].replace("quoted.csv", "plain.csv") == want[2]


def test_quoted_cells_may_hold_the_delimiter_a_hash_and_a_doubled_quote(tmp_path, capsys):
    rows = _phyphox_rows(20)
    plain = tmp_path / "plain.csv"
    plain.write_text("note," + PHYPHOX_HEADER.replace('"', "") + "\n"
                     + "".join("x," + ",".join(r) + "\n" for r in rows), encoding="utf-8")
    quoted = tmp_path / "quoted.csv"
    cells = ['"a, b # not a comment"', '"say ""hi"""', '""']
    quoted.write_text(
        '"note, free text",' + PHYPHOX_HEADER + "\n"
        + "".join(cells[i % 3] + "," + ",".join(f'"{c}"' if i % 2 else c for c in r)
                  + ("  # a comment\n" if i == 4 else "\n")
                  for i, r in enumerate(rows)), encoding="utf-8")
    want = run(["heading", "--frame", "ned", plain], capsys)
    got = run(["heading", "--frame", "ned", quoted], capsys)
    assert want[0] == 0 and got[0] == 0, got[2]
    assert got[1] == want[1]


@pytest.mark.parametrize("line, fragment", [
    ('"0.5,1,2,3,4,5,6', "a quote is not closed"),
    ('0.5,"1"x,2,3,4,5,6', "text after a closing quote"),
])
def test_malformed_quotes_are_refused_naming_the_line(line, fragment, tmp_path, capsys):
    rows = _phyphox_rows(3)
    path = tmp_path / "bad.csv"
    path.write_text(PHYPHOX_HEADER + "\n" + ",".join(rows[0]) + "\n" + line + "\n",
                    encoding="utf-8")
    refused(run(["heading", "--frame", "ned", path], capsys), "bad.csv: line 3", fragment)


# -- the schema's saturated column: one status, file and pipe alike --------

ECOMPASS = [sys.executable, "-W", "error", "-m", "ecompass"]


def _saturated_log(tmp_path):
    path = tmp_path / "sat.csv"
    assert main(["simulate", "--frame", "ned", "--n", "400", "--seed", "9", "--orientations",
                 "uniform", "--accel-range-g", "0.6", "-o", str(path)]) == 0
    return path


def _cells(text):
    lines = text.splitlines()
    head = lines[0].split(",")
    return head, [dict(zip(head, line.split(","))) for line in lines[1:]]


def test_saturated_rows_get_their_own_status_from_a_file_and_a_pipe(tmp_path):
    path = _saturated_log(tmp_path)
    _, rows_in = _cells(path.read_text())
    flagged = [r["saturated"] != "0" for r in rows_in]
    assert 0 < sum(flagged) < len(flagged)
    by_name = subprocess.run(ECOMPASS + ["heading", "--frame", "ned", str(path)],
                             capture_output=True, check=True).stdout
    with open(path, "rb") as f:
        piped = subprocess.run(ECOMPASS + ["heading", "--frame", "ned", "-"], stdin=f,
                               capture_output=True, check=True).stdout
    assert piped == by_name
    # the rows not flagged: as the same log with its flags cleared
    cleared = tmp_path / "cleared.csv"
    head, _ = _cells(path.read_text())
    k = head.index("saturated")
    cleared.write_text("".join(
        ",".join(c if i != k or n == 0 else "0" for i, c in enumerate(line.split(","))) + "\n"
        for n, line in enumerate(path.read_text().splitlines())))
    plain = subprocess.run(ECOMPASS + ["heading", "--frame", "ned", str(cleared)],
                           capture_output=True, check=True, text=True).stdout
    _, got = _cells(by_name.decode())
    _, want = _cells(plain)
    for flag, g, w in zip(flagged, got, want):
        if flag:
            assert g["status"] == "saturated"
            assert all(g[c] == "nan" for c in g if c != "status"), g
        else:
            assert g == w
