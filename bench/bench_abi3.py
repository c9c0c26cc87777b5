"""What the limited API (the cp311-abi3 wheel) costs against the same glue
built for one interpreter version, on call-heavy paths where the glue's
share of the time is largest.

Both extensions are built from one sdist of this tree, by the interpreter
running this script (CPython 3.11 or later), with ECOMPASS_LIMITED_API=1
and =0 (setup.py), each into its own directory. A child interpreter per
build and round times, best of the rounds, one call repeated:

  heading  ecompass.heading("ned", a, m) on one (3,) sample: the public
           API (argument checks and NumPy allocation in Python);
  glue     _core.compass_heading on one sample into preallocated buffers:
           the glue alone (argument parsing, four buffer acquisitions);
  record   _core.magcal_default_limits(): a named record built through
           PyStructSequence_SetItem, the calls that replace macros.

The rounds alternate the two builds, so a change of machine load reaches
both alike. Printed: ns per call for each and the ratio abi3 / version.

usage: python bench/bench_abi3.py [--calls 200000] [--rounds 5]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from common import machine  # noqa: E402

CHILD = r"""
import sys, time
import numpy as np
import ecompass
from ecompass import _core
calls = int(sys.argv[1])
a = np.array([0.1, -0.2, 0.97], np.float32)
m = np.array([20.0, 3.0, 40.0], np.float32)
h, st = np.empty(1, np.float32), np.empty(1, np.uint8)
ned = _core.EC_FRAME_NED
work = {
    "heading": lambda: ecompass.heading("ned", a, m),
    "glue": lambda: _core.compass_heading(ned, a, m, None, h, st),
    "record": _core.magcal_default_limits,
}
for name, fn in work.items():
    for _ in range(1000):
        fn()
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    print(name, (time.perf_counter() - t0) / calls * 1e9)
print("file", _core.__file__)
"""

WORK = ("heading", "glue", "record")


def build(sdist: Path, limited: bool, dest: Path) -> None:
    """Install the sdist's extension built with or without the limited API
    into dest (pip's own isolated build of the sdist)."""
    env = dict(os.environ, ECOMPASS_LIMITED_API="1" if limited else "0")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                    "--no-cache-dir", "--target", str(dest), str(sdist)],
                   env=env, check=True)


def run(dest: Path, calls: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(dest))
    out = subprocess.run([sys.executable, "-c", CHILD, str(calls)], env=env, cwd=dest,
                         capture_output=True, text=True, check=True).stdout
    rows = dict(line.split(None, 1) for line in out.splitlines())
    return {k: (v.strip() if k == "file" else float(v)) for k, v in rows.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    if sys.version_info < (3, 11):
        print("bench_abi3: needs CPython 3.11 or later (the abi3 build's floor)")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        subprocess.run([sys.executable, "-m", "build", "--sdist", "--outdir", tmp, str(ROOT)],
                       check=True, capture_output=True)
        sdist = next(tmp_path.glob("ecompass-*.tar.gz"))
        dests = {"abi3": tmp_path / "abi3", "version": tmp_path / "version"}
        for name, dest in dests.items():
            build(sdist, name == "abi3", dest)
        best = {name: {w: float("inf") for w in WORK} for name in dests}
        files = {}
        for _ in range(args.rounds):
            for name, dest in dests.items():
                r = run(dest, args.calls)
                files[name] = Path(r.pop("file")).name
                for w in WORK:
                    best[name][w] = min(best[name][w], r[w])
    print(f"machine: {machine()}")
    print(f"{args.calls} calls each, best of {args.rounds} alternating rounds; "
          f"abi3 = {files['abi3']}, version = {files['version']}")
    print()
    print(f"{'path':10} {'abi3 ns':>10} {'version ns':>11} {'abi3/version':>13}")
    for w in WORK:
        a, v = best["abi3"][w], best["version"][w]
        print(f"{w:10} {a:10.0f} {v:11.0f} {a / v:13.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
