"""eCompass speed and accuracy: ecompass (C batch loop, Python API) against
x-io Fusion (``imufusion.compass``, per sample) and ``ahrs.filters.Tilt``
(vectorised), in one run, on the same noise-free data per frame.

Each peer is fed the data mapped to its convention and scored against the
truth of its own convention (the exact heading a perfect implementation of
that convention would report, from the true R through SciPy's Euler
decomposition). Samples within 1 deg of gimbal lock are left out of the
error figures for everyone: the heading is undefined there.

Also printed: x86 instructions per call (valgrind --tool=callgrind) and the
Cortex-M4F code size of the eCompass object.

usage: python bench/bench_compass.py [--n 1000000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
from common import arm_text_bytes, best_of, callgrind_inclusive, machine  # noqa: E402
from reference import rotation  # noqa: E402  (float64 Table 1 compositions)

import ecompass  # noqa: E402

# ahrs works in NED with +1 g on z when flat; these proper signed
# permutations P map each frame's device axes onto ahrs's so that its ZYX
# sequence matches the frame's own, and s flips an acceleration-positive
# accelerometer. Earth ENU -> NED is E.
AHRS_MAP = {
    "ned": (np.eye(3), 1.0),
    "android": (np.diag([1.0, -1.0, -1.0]), -1.0),
    "win8": (np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]), 1.0),
}
E_ENU_TO_NED = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])


def zyx_yaw_deg(r_earth_to_device: np.ndarray) -> np.ndarray:
    """Yaw of the ZYX decomposition of the device -> earth rotation."""
    return Rotation.from_matrix(np.swapaxes(r_earth_to_device, 1, 2)).as_euler("ZYX", degrees=True)[
        :, 0
    ]


def wrap_err(a, b):
    d = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64)) % 360.0
    return np.minimum(d, 360.0 - d)


def c_speed(exe: Path, n: int, repeats: int) -> dict:
    out = subprocess.run(
        [str(exe), str(n), str(repeats)], check=True, capture_output=True, text=True
    ).stdout
    return {line.split()[0]: float(line.split()[1]) for line in out.splitlines()}


def callgrind_per_call(exe: Path, mode: str, n: int, symbol: str) -> float:
    """Inclusive instructions of ``symbol`` per sample, from callgrind."""
    ins = callgrind_inclusive([exe, mode, n], symbol, mode)
    return float("nan") if ins is None else ins / n


def arm_size(build: Path) -> str:
    text = arm_text_bytes(build, r"\bcompass\.c")
    return (
        f"{text[0]} B .text (compass.c, -Os, all outputs)"
        if text
        else "n/a (run scripts/arm_check.sh)"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--build", default="build/host")
    ap.add_argument("--arm-build", default="build/arm")
    args = ap.parse_args()
    import ahrs
    import imufusion

    n = args.n
    exe = Path(args.build) / "bench" / "c" / "bench_compass"
    print(f"machine: {machine()}")
    print(f"{n} Haar-random samples per frame, noise-free, best of {args.repeats}\n")
    c_ns = c_speed(exe, n, args.repeats)
    fusion_conv = {
        "ned": (imufusion.CONVENTION_NED, -1.0),
        "android": (imufusion.CONVENTION_ENU, 1.0),
        "win8": (imufusion.CONVENTION_ENU, -1.0),
    }
    print(
        f"{'frame':<8} {'implementation':<34} {'ns/sample':>10} {'heading max':>12} "
        f"{'heading RMS':>12}"
    )
    worst_c, worst_py = 0.0, 0.0
    for frame in ("ned", "android", "win8"):
        sim = ecompass.simulate(frame, n=n, seed=1, orientations="uniform")
        truth_r = rotation(frame, sim.roll_deg, sim.pitch_deg, sim.yaw_deg)
        t0 = time.perf_counter()
        att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut)
        first = (time.perf_counter() - t0) * 1e9 / n  # output pages not yet touched
        middle = np.abs(att.roll_deg if frame == "android" else att.pitch_deg)
        keep = np.abs(np.where(middle > 90, 180 - middle, middle) - 90) > 1.0

        def report(name, ns, err, frame=frame, keep=keep):
            e = err[keep]
            print(
                f"{frame:<8} {name:<34} {ns:>10.1f} {e.max():>11.2e}° "
                f"{np.sqrt(np.mean(e**2)):>11.2e}°"
            )

        py_ns = (
            best_of(
                lambda frame=frame, sim=sim: ecompass.attitude(frame, sim.accel_g, sim.mag_ut),
                args.repeats,
            )
            * 1e9
            / n
        )
        err = wrap_err(att.heading_deg, sim.heading_deg)
        report("ecompass C batch loop", c_ns[frame], err)
        report("ecompass Python API", py_ns, err)
        print(f"{frame:<8} {'  (first call, fresh pages)':<34} {first:>10.1f}")
        worst_c, worst_py = max(worst_c, c_ns[frame]), max(worst_py, py_ns)

        conv, a_sign = fusion_conv[frame]
        acc64 = (a_sign * sim.accel_g).astype(np.float64)  # a per-call Python loop over all
        mag64 = sim.mag_ut.astype(np.float64)
        t0 = time.perf_counter()
        fusion = np.array([imufusion.compass(acc64[i], mag64[i], conv) for i in range(n)])
        f_ns = (time.perf_counter() - t0) * 1e9 / n
        report(f"x-io Fusion compass ({n} calls)", f_ns, wrap_err(fusion, zyx_yaw_deg(truth_r)))

        p, s = AHRS_MAP[frame]
        acc_p = (s * sim.accel_g.astype(np.float64)) @ p.T
        mag_p = sim.mag_ut.astype(np.float64) @ p.T
        tilt = {}
        t_ahrs = best_of(
            lambda tilt=tilt, acc_p=acc_p, mag_p=mag_p: tilt.update(
                out=ahrs.filters.Tilt(acc=acc_p, mag=mag_p, representation="angles")
            ),
            max(1, args.repeats // 2),
        )
        yaw = np.degrees(tilt["out"].Q[:, 2])
        earth = np.eye(3) if frame == "ned" else E_ENU_TO_NED
        r_mapped = p @ truth_r @ earth.T  # NED earth -> mapped device
        report(
            "ahrs.filters.Tilt (vectorised)", t_ahrs * 1e9 / n, wrap_err(yaw, zyx_yaw_deg(r_mapped))
        )
        print()
    ins_call = callgrind_per_call(exe, "callgrind", 2000, "ec_compass_solve")
    ins_batch = callgrind_per_call(exe, "callgrind-batch", 20000, "ec_compass_batch")
    print(
        f"x86 instructions (callgrind): {ins_call:.0f} per single-sample call (ec_compass_solve), "
        f"{ins_batch / 3:.0f} per sample in a batch (ec_compass_batch)"
    )
    print(f"Cortex-M4F code size: {arm_size(Path(args.arm_build))}")
    print(
        f"\nworst C batch {worst_c:.1f} ns/sample (target <= 60); worst Python API "
        f"{worst_py:.1f} ns/sample (target <= 100)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
