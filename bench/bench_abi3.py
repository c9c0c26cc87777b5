"""What the limited API (the cp311-abi3 wheel) costs against the same glue
built for one interpreter version, on call-heavy paths where the glue's
share of the time is largest.

Both extensions are built from one sdist of this tree, by the interpreter
running this script (CPython 3.11 or later), with ECOMPASS_LIMITED_API=1
and =0 (setup.py), each into its own directory. One child interpreter loads
both (the same package, either extension as ecompass._core) and times, in
blocks of calls, best block per build:

  heading  ecompass.heading("ned", a, m) on one (3,) sample: the public
           API (argument checks and NumPy allocation in Python);
  glue     _core.compass_heading on one sample into preallocated buffers:
           the glue alone (argument parsing, four buffer acquisitions);
  record   _core.magcal_default_limits(): a named record built through
           PyStructSequence_SetItem, the calls that replace macros.

The blocks alternate between the two builds, so a change of machine load
reaches both alike. Printed: ns per call for each and the ratio abi3 /
version.

usage: python bench/bench_abi3.py [--block 2000] [--blocks 100]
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
import importlib.machinery, importlib.util, sys, time
import numpy as np
import ecompass
import ecompass.compass

def load(path):  # the extension at path as ecompass._core, beside the other
    loader = importlib.machinery.ExtensionFileLoader("ecompass._core", path)
    spec = importlib.util.spec_from_file_location("ecompass._core", path, loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod

mods = {"abi3": load(sys.argv[1]), "version": load(sys.argv[2])}
block, blocks = int(sys.argv[3]), int(sys.argv[4])
a = np.array([0.1, -0.2, 0.97], np.float32)
m = np.array([20.0, 3.0, 40.0], np.float32)
h, st = np.empty(1, np.float32), np.empty(1, np.uint8)

def work(core):
    ned = core.EC_FRAME_NED
    return {"heading": lambda: ecompass.heading("ned", a, m),
            "glue": lambda: core.compass_heading(ned, a, m, None, h, st),
            "record": core.magcal_default_limits}

fns = {name: work(core) for name, core in mods.items()}
best = {(name, w): float("inf") for name in mods for w in fns["abi3"]}
for k in range(blocks):
    for name in (("abi3", "version") if k % 2 == 0 else ("version", "abi3")):
        ecompass.compass._core = mods[name]  # the public call through this build
        for w, fn in fns[name].items():
            t0 = time.perf_counter()
            for _ in range(block):
                fn()
            best[name, w] = min(best[name, w], (time.perf_counter() - t0) / block * 1e9)
for (name, w), ns in best.items():
    print(name, w, ns)
"""

WORK = ("heading", "glue", "record")


def build(sdist: Path, limited: bool, dest: Path) -> None:
    """Install the sdist's extension built with or without the limited API
    into dest (pip's own isolated build of the sdist)."""
    env = dict(os.environ, ECOMPASS_LIMITED_API="1" if limited else "0")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-cache-dir",
            "--target",
            str(dest),
            str(sdist),
        ],
        env=env,
        check=True,
    )


def extension(dest: Path) -> Path:
    found = sorted((dest / "ecompass").glob("_core.*.so"))
    if len(found) != 1:
        sys.exit(f"bench_abi3: expected one extension in {dest}, found {found}")
    return found[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--block", type=int, default=2000, help="calls per timed block")
    ap.add_argument("--blocks", type=int, default=100, help="blocks per build and path")
    args = ap.parse_args()
    if sys.version_info < (3, 11):
        print("bench_abi3: needs CPython 3.11 or later (the abi3 build's floor)")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        subprocess.run(
            [sys.executable, "-m", "build", "--sdist", "--outdir", tmp, str(ROOT)],
            check=True,
            capture_output=True,
        )
        sdist = next(tmp_path.glob("ecompass-*.tar.gz"))
        dests = {"abi3": tmp_path / "abi3", "version": tmp_path / "version"}
        for name, dest in dests.items():
            build(sdist, name == "abi3", dest)
        exts = {name: extension(dest) for name, dest in dests.items()}
        env = dict(os.environ, PYTHONPATH=str(dests["abi3"]))
        out = subprocess.run(
            [
                sys.executable,
                "-c",
                CHILD,
                str(exts["abi3"]),
                str(exts["version"]),
                str(args.block),
                str(args.blocks),
            ],
            env=env,
            cwd=tmp,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    best = {}
    for line in out.splitlines():
        name, w, ns = line.split()
        best[name, w] = float(ns)
    print(f"machine: {machine()}")
    print(
        f"one process, both extensions loaded; best of {args.blocks} blocks of {args.block} "
        f"calls per build and path, the builds alternating block by block"
    )
    print(f"abi3 = {exts['abi3'].name}, version = {exts['version'].name}")
    print()
    print(f"{'path':10} {'abi3 ns':>10} {'version ns':>11} {'abi3/version':>13}")
    for w in WORK:
        a, v = best["abi3", w], best["version", w]
        print(f"{w:10} {a:10.0f} {v:11.0f} {a / v:13.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
