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
