"""Per-call cost of the online calibration engine, from callgrind.

Runs bench/c/bench_online (the firmware example's 3000-sample stream at
50 Hz, and a hand-held one with the accelerometer, whose rounds run the
aided fit) under valgrind --tool=callgrind with one dump per call of
ec_online_update(_accel) and ec_online_step, and prints the largest and the
mean x86 instruction count of each, for a few buffer capacities and slice
sizes.

usage: python bench/bench_online.py [--build build/host]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import machine  # noqa: E402

#: The bounds documented in c/include/ecompass/online.h (capacity 256, slice 24).
UPDATE_BOUND, STEP_BOUND = 6000, 20000


def per_call(exe: Path, capacity: int, slice_samples: int, aided: bool = False) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        run = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--combine-dumps=yes",
                f"--callgrind-out-file={out}",
                str(exe),
                str(capacity),
                str(slice_samples),
            ]
            + (["aided"] if aided else []),
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:
            raise SystemExit(f"bench_online failed: {run.stderr.strip().splitlines()[-1:]}")
        costs = {"update": [], "step": []}
        trigger = None
        for line in out.read_text().splitlines():
            if line.startswith("desc: Trigger: Client Request: "):
                trigger = line.rsplit(" ", 1)[-1]
            elif line.startswith("totals:") and trigger in costs:
                costs[trigger].append(int(line.split()[1]))
                trigger = None
        return costs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build/host")
    args = ap.parse_args()
    exe = Path(args.build) / "bench" / "c" / "bench_online"
    if not shutil.which("valgrind"):
        print("valgrind not found: no instruction counts")
        return 0
    print(f"machine: {machine()}")
    print("x86 instructions per call (callgrind), 3000 updates and 3000 steps at 50 Hz\n")
    print(
        f"{'stream':>9} {'capacity':>8} {'slice':>6} {'update max':>11} {'update mean':>12} "
        f"{'step max':>9} {'step mean':>10}"
    )
    worst = (0, 0)
    for aided in (False, True):
        for capacity, slice_samples in ((256, 24), (256, 12), (128, 24), (512, 24)):
            c = per_call(exe, capacity, slice_samples, aided)
            u, s = c["update"], c["step"]
            if (capacity, slice_samples) == (256, 24):
                worst = (max(worst[0], max(u)), max(worst[1], max(s)))
            print(
                f"{'hand+acc' if aided else 'full':>9} {capacity:>8} {slice_samples:>6} "
                f"{max(u):>11} {sum(u) / len(u):>12.0f} {max(s):>9} {sum(s) / len(s):>10.0f}"
            )
    ok = worst[0] <= UPDATE_BOUND and worst[1] <= STEP_BOUND
    print(
        f"\ndocumented bounds at capacity 256, slice 24 (online.h): update <= {UPDATE_BOUND}, "
        f"step <= {STEP_BOUND}: {'met' if ok else 'EXCEEDED'} (max {worst[0]}, {worst[1]})"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
