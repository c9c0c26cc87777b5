"""Magnetometer calibration: ecompass.calibrate (4/7/10/auto, with and
without refinement) against PyPI magcal, the textbook algebraic ellipsoid fit
and a SciPy geometric fit, on one seeded grid, in one run.

Grid: noise x N x coverage x |V| max, several seeded trials per cell. Every
method sees the same data in a trial and is scored on the same independent
orientations:

- hard-iron error |V_est - V| (uT) and soft-iron error
  ||W^-1_est W / det^(1/3) - I||_F (tests/python/calib_peers.py);
- heading RMS (deg) on 1000 independent Haar orientations, noise-free, with
  the TRUE distortion and the ESTIMATED calibration, exact tilt, samples
  within 1 deg of gimbal lock left out;
- accepted rate (ours) and false-accept rate: accepted AND heading RMS > 2
  deg, over all trials. The peers have no acceptance test: for them the
  "would-be false accept" rate, in parentheses, is the share of trials with
  heading RMS > 2 deg (what accepting every fit would let through);
- fail rate: the fit raised or returned non-finite parameters. Failed fits
  are left out of the error medians;
- microseconds per fit (median; best of 3 for fits under 2 ms).

Also printed when the C pieces exist: x86 instructions of one 10-element
fit at N = 300 (valgrind --tool=callgrind on build/host/bench/c/bench_magcal)
and the Cortex-M4F .text of magcal_*.c (arm-none-eabi-size build/arm/libecompass.a).

usage: python bench/bench_calibrate.py [--trials 10] [--quick] [--csv OUT.csv]
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
import calib_peers as cp  # noqa: E402
from common import arm_text_bytes, best_of, callgrind_inclusive, machine  # noqa: E402

import ecompass  # noqa: E402
from ecompass.progress import Progress  # noqa: E402

NOISES = (0.3, 1.0)
NS = (10, 20, 50, 100, 300, 1000)
COVERAGES = ("full", "cap90", "cap60", "flat", "handheld", "vehicle")
V_MAXES = (50.0, 500.0)
QUICK = dict(noises=(0.3, 1.0), ns=(20, 300), trials=2)
BAD_DEG = 2.0
FIELD_UT, INCL_DEG = 50.0, 50.0


@dataclass
class Method:
    name: str
    fit: Callable[[np.ndarray], tuple]  # -> (V, W^-1, accepted or None, model or None)
    ours: bool
    aided: bool = False  # fit(mag, accel): uses the accelerometer readings


def our_methods() -> list:
    calibrate = getattr(ecompass, "calibrate", None)
    if calibrate is None:
        return []
    out = []
    for model in (4, 7, 10, "auto"):
        for refine in (True, False):

            def fit(mag, model=model, refine=refine):
                r = calibrate(mag, model=model, refine=refine)
                return r.hard_iron_ut, r.inv_soft_iron, bool(r.accepted), int(r.model)

            out.append(Method(f"ours {model}{'' if refine else ' norefine'}", fit, True))
    for model in (10, "auto"):

        def fit_aided(mag, accel, model=model):
            r = calibrate(mag, accel=accel, model=model)
            return r.hard_iron_ut, r.inv_soft_iron, bool(r.accepted), int(r.model)

        out.append(Method(f"ours aided {model}", fit_aided, True, aided=True))
    return out


def peer_methods() -> list:
    def wrap(f):
        def fit(mag):
            v, winv, _ = f(mag)
            return v, winv, None, None

        return fit

    out = []
    try:
        import magcal.core  # noqa: F401

        out.append(Method("PyPI magcal 1.0.1", wrap(cp.magcal_fit), False))
    except ImportError:
        print("note: PyPI magcal not installed; skipped")
    out.append(Method("textbook algebraic", wrap(cp.textbook_ellipsoid_fit), False))
    out.append(Method("companion 10 (NXP eigen)", wrap(cp.companion_fit10), False))
    out.append(Method("SciPy geometric", wrap(cp.scipy_geometric_fit), False))
    return out


def timed_fit(method: Method, mag: np.ndarray, accel=None):
    """(result, microseconds): one call, then best of 3 when it is fast."""
    call = (lambda: method.fit(mag, accel)) if method.aided else (lambda: method.fit(mag))
    t0 = time.perf_counter()
    res = call()
    dt = time.perf_counter() - t0
    if dt < 2e-3:
        dt = min(dt, best_of(call, 3))
    return res, dt * 1e6


def outside_cap_rms(frame, sc, v, winv, seed, n):
    """Heading RMS (deg) on independent Haar orientations whose field
    direction lies OUTSIDE the cap the fit saw: how a cap's fit generalises
    to the unseen part of the sphere. NaN for kinds that are not caps."""
    if sc.kind not in cp.CAP_HALF_ANGLE_DEG:
        return math.nan
    half = cp.CAP_HALF_ANGLE_DEG[sc.kind]
    axis = cp.reference_axes(frame, INCL_DEG)[0]
    s = ecompass.simulate(
        frame, n=n, seed=seed, orientations="uniform", field_ut=FIELD_UT, inclination_deg=INCL_DEG
    )
    out = (cp.field_angle_deg(frame, s.roll_deg, s.pitch_deg, s.yaw_deg, INCL_DEG, axis) > half) & (
        np.abs(s.pitch_deg) < 89
    )
    raw = (s.mag_ut.astype(np.float64) @ sc.soft_iron.T) + sc.hard_iron_ut
    bc = (raw - v) @ winv.T
    with np.errstate(over="ignore", invalid="ignore"):
        att = ecompass.attitude(frame, s.accel_g, bc.astype(np.float32))
    err = cp.wrap_deg(att.heading_deg.astype(np.float64) - s.heading_deg)
    err = np.where((np.asarray(att.status) == 0) & np.isfinite(err), err, 180.0)[out]
    return float(np.sqrt(np.mean(err * err))) if err.size else math.nan


def run_grid(methods, noises, ns, coverages, v_maxes, trials, seed, eval_n, frame):
    """One record per (cell, trial, method)."""
    records = []
    cells = [(nz, n, cov, vm) for nz in noises for n in ns for cov in coverages for vm in v_maxes]
    progress = Progress("cells")
    for ci, (noise, n, cov, vmax) in enumerate(cells):
        for trial in range(trials):
            # the seed names the cell and the trial, not the position in the grid
            ss = np.random.SeedSequence(
                [
                    seed,
                    int(noise * 1000),
                    n,
                    COVERAGES.index(cov) if cov in COVERAGES else 99,
                    int(vmax),
                    trial,
                ]
            )
            data_rng, eval_seed = (
                np.random.default_rng(ss.spawn(1)[0]),
                int(ss.generate_state(1)[0]),
            )
            sc = cp.scenario(
                cov,
                n,
                data_rng,
                v_max_ut=vmax,
                noise_ut=noise,
                frame=frame,
                field_ut=FIELD_UT,
                inclination_deg=INCL_DEG,
            )
            mag32 = sc.mag_ut.astype(np.float32)
            for m in methods:
                rec = dict(
                    noise_ut=noise,
                    n=n,
                    coverage=cov,
                    v_max_ut=vmax,
                    trial=trial,
                    method=m.name,
                    ours=m.ours,
                    v_norm_ut=float(np.linalg.norm(sc.hard_iron_ut)),
                    fail=False,
                    error="",
                    hard=math.nan,
                    soft=math.nan,
                    heading=math.nan,
                    outside=math.nan,
                    accepted=None,
                    model=None,
                    us=math.nan,
                )
                try:
                    (v, winv, acc, model), us = timed_fit(
                        m, mag32 if m.ours else sc.mag_ut, sc.accel_g
                    )
                    v = np.asarray(v, np.float64).reshape(3)
                    winv = np.asarray(winv, np.float64).reshape(3, 3)
                    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(winv))):
                        raise ValueError("non-finite parameters")
                except Exception as exc:  # noqa: BLE001 - any raise is a failed fit
                    rec.update(
                        fail=True,
                        error=f"{type(exc).__name__}: {exc}"[:120],
                        accepted=False if m.ours else None,
                    )
                    records.append(rec)
                    continue
                rec.update(
                    us=us,
                    accepted=acc,
                    model=model,
                    hard=cp.hard_iron_error(v, sc.hard_iron_ut),
                    soft=cp.soft_iron_error(winv, sc.soft_iron),
                    heading=cp.heading_rms_deg(
                        frame,
                        sc.hard_iron_ut,
                        sc.soft_iron,
                        v,
                        winv,
                        np.random.default_rng(eval_seed),
                        n=eval_n,
                        field_ut=FIELD_UT,
                        inclination_deg=INCL_DEG,
                    ),
                    outside=outside_cap_rms(frame, sc, v, winv, eval_seed, eval_n),
                )
                if m.aided:  # the truth-free figure beside the truth
                    dip = ecompass.dip_figures(
                        sc.accel_g,
                        sc.mag_ut,
                        calibration={"hard_iron_ut": v, "inv_soft_iron": winv},
                    )
                    rec["dip_std_deg"] = dip["dip_std_deg"]
                records.append(rec)
        progress(ci + 1, len(cells))
    progress.close()
    return records


# --------------------------------------------------------------------------
# statistics and tables
# --------------------------------------------------------------------------


def _median(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return float(np.median(xs)) if xs else math.nan


def _pct(xs, q):
    xs = [x for x in xs if not math.isnan(x)]
    return float(np.percentile(xs, q)) if xs else math.nan


def stats(recs):
    n = len(recs)
    ok = [r for r in recs if not r["fail"]]
    ours = bool(recs and recs[0]["ours"])
    bad = sum(1 for r in ok if r["heading"] > BAD_DEG)
    s = dict(
        trials=n,
        fail=sum(r["fail"] for r in recs) / n if n else math.nan,
        hard=_median([r["hard"] for r in ok]),
        soft=_median([r["soft"] for r in ok]),
        heading=_median([r["heading"] for r in ok]),
        heading_p90=_pct([r["heading"] for r in ok], 90),
        outside=_median([r["outside"] for r in ok]),
        bad=bad / n if n else math.nan,
        us=_median([r["us"] for r in ok]),
        ours=ours,
        accept=math.nan,
        false_accept=math.nan,
        false_reject=math.nan,
        models="",
    )
    if ours:
        s["accept"] = sum(1 for r in recs if r["accepted"]) / n
        s["false_accept"] = sum(1 for r in ok if r["accepted"] and r["heading"] > BAD_DEG) / n
        s["false_reject"] = sum(1 for r in ok if not r["accepted"] and r["heading"] <= BAD_DEG) / n
        hist = defaultdict(int)
        for r in ok:
            hist[r["model"]] += 1
        s["models"] = " ".join(f"{k}:{hist[k]}" for k in sorted(hist))
    return s


def group(records, keys):
    out = defaultdict(list)
    for r in records:
        out[tuple(r[k] for k in keys)].append(r)
    return out


def fnum(x, width=8, prec=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return f"{'-':>{width}}"
    if x != 0 and (abs(x) >= 10 ** (width - 3) or abs(x) < 10 ** -(prec - 1)):
        return f"{x:>{width}.{max(prec - 2, 0)}e}"
    return f"{x:>{width}.{prec}g}"


def fpct(x, width=6):
    return f"{'n/a':>{width}}" if math.isnan(x) else f"{100 * x:>{width - 1}.0f}%"


def fa_cell(s, width=8):
    if s["ours"]:
        return fpct(s["false_accept"], width)
    return f"{'(' + format(100 * s['bad'], '.0f') + '%)':>{width}}"


def print_tables(records, methods, ns):
    names = [m.name for m in methods]
    wname = max(len(n) for n in names) + 1
    by_cov_m = group(records, ("coverage", "method"))
    covs = [c for c in COVERAGES if any(k[0] == c for k in by_cov_m)]

    print(
        "\nTable 1. Per coverage and method, pooled over noise, N and |V| max "
        "(medians over fits that did not fail)"
    )
    print(
        f"{'coverage':<9}{'method':<{wname}}{'fail':>6}{'|dV| uT':>9}{'soft err':>9}"
        f"{'hdg med':>9}{'hdg p90':>9}{'>2deg':>7}{'accept':>7}{'f.acc':>8}{'f.rej':>7}"
        f"{'us/fit':>9}"
    )
    for cov in covs:
        for name in names:
            recs = by_cov_m.get((cov, name))
            if not recs:
                continue
            s = stats(recs)
            print(
                f"{cov:<9}{name:<{wname}}{fpct(s['fail'])}{fnum(s['hard'], 9)}{fnum(s['soft'], 9)}"
                f"{fnum(s['heading'], 9)}{fnum(s['heading_p90'], 9)}{fpct(s['bad'], 7)}"
                f"{fpct(s['accept'], 7)}{fa_cell(s)}{fpct(s['false_reject'], 7)}{fnum(s['us'], 9)}"
            )
        print()

    by_cov_m_n = group(records, ("coverage", "method", "n"))

    def by_n_table(title, cell):
        """Coverage x method rows, one 10-wide column per N; cell(records) -> str."""
        print(title)
        print(f"{'coverage':<9}{'method':<{wname}}" + "".join(f"{'N=' + str(n):>10}" for n in ns))
        for cov in covs:
            for name in names:
                row = "".join(
                    cell(recs) if recs else f"{'-':>10}"
                    for recs in (by_cov_m_n.get((cov, name, n)) for n in ns)
                )
                print(f"{cov:<9}{name:<{wname}}{row}")
            print()

    def heading_cell(recs):
        s = stats(recs)
        if s["fail"] == 1.0:
            return f"{'fail':>10}"
        return fnum(s["heading"], 9) + ("*" if s["fail"] > 0 else " ")

    by_n_table(
        "Table 2. Median heading RMS (deg) by N, pooled over noise and |V| max "
        "('fail' = every fit failed; '*' = some failed)",
        heading_cell,
    )
    by_n_table(
        "Table 3. False accepts by N: ours = accepted with heading RMS > 2 deg; "
        "(peers) = would-be, heading RMS > 2 deg; share of all trials",
        lambda recs: fa_cell(stats(recs), 10),
    )

    def outside_cell(recs):
        s = stats(recs)
        return f"{'-':>10}" if math.isnan(s["outside"]) else fnum(s["outside"], 9) + " "

    by_n_table(
        "Table 5. Out of coverage: median heading RMS (deg) of a cap's fit on the "
        "orientations whose field lies outside the cap ('-': not a cap)",
        outside_cell,
    )

    # |V| near B is where "right-hand side = 1" algebraic fits break
    print(
        "Table 4. Full-sphere and cap90 coverage, N >= 50, by |V| max "
        "(|V| drawn uniformly in [0, max]): fail rate, heading RMS > 2 deg, p90 heading RMS"
    )
    sel = [r for r in records if r["coverage"] in ("full", "cap90") and r["n"] >= 50]
    vmaxes = sorted({r["v_max_ut"] for r in sel})
    near = [r for r in sel if abs(r["v_norm_ut"] - FIELD_UT) < 0.2 * FIELD_UT]
    head = (
        "".join(f"{'|V| <= ' + format(v, 'g'):>24}  " for v in vmaxes)
        + f"{'|V| within 20% of B':>24}"
    )
    print(f"{'method':<{wname}}{head}")
    print(f"{'':<{wname}}" + f"{'fail':>8}{'>2deg':>7}{'p90':>9}  " * (len(vmaxes) + 1))
    gv = group(sel, ("method", "v_max_ut"))
    gn = group(near, ("method",))
    for name in names:
        row = ""
        for recs in [gv.get((name, v)) for v in vmaxes] + [gn.get((name,))]:
            if not recs:
                row += f"{'-':>26}"
                continue
            s = stats(recs)
            row += f"{fpct(s['fail'], 8)}{fpct(s['bad'], 7)}{fnum(s['heading_p90'], 9)}  "
        print(f"{name:<{wname}}{row}")
    print(f"({len(near)} of {len(sel)} fits had |V| within 20% of B = {FIELD_UT:g} uT)")


def write_csv(records, path):
    cells = group(records, ("noise_ut", "n", "coverage", "v_max_ut", "method"))
    cols = [
        "noise_ut",
        "n",
        "coverage",
        "v_max_ut",
        "method",
        "trials",
        "fail_rate",
        "hard_iron_err_med_ut",
        "soft_iron_err_med",
        "heading_rms_med_deg",
        "heading_rms_p90_deg",
        "outside_cap_heading_rms_med_deg",
        "heading_gt2_rate",
        "accept_rate",
        "false_accept_rate",
        "false_reject_rate",
        "us_per_fit_med",
        "models_chosen",
        "first_error",
    ]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for key, recs in cells.items():
            s = stats(recs)
            errors = [r["error"] for r in recs if r["error"]]
            w.writerow(
                list(key)
                + [
                    s["trials"],
                    s["fail"],
                    s["hard"],
                    s["soft"],
                    s["heading"],
                    s["heading_p90"],
                    s["outside"],
                    s["bad"],
                    s["accept"],
                    s["false_accept"],
                    s["false_reject"],
                    s["us"],
                    s["models"],
                    errors[0] if errors else "",
                ]
            )


# --------------------------------------------------------------------------
# C side: callgrind and Cortex-M4F size (if built)
# --------------------------------------------------------------------------


def callgrind_fit(exe: Path, n: int, symbol: str = "ec_magcal_fit", mode: str = "callgrind") -> str:
    """Inclusive instructions of ``symbol`` in ``exe mode n`` (one fit)."""
    ins = callgrind_inclusive([exe, mode, n], symbol, f"magcal_{n}")
    if ins is None:
        return f"n/a (no {exe}, no valgrind, or no symbol {symbol})"
    return f"{ins} instructions per 10-element fit at N = {n} ({symbol}, inclusive)"


def arm_size(build: Path) -> str:
    text = arm_text_bytes(build, r"\bmagcal_\w+\.c")
    if not text:
        return "n/a (no magcal_*.c objects in build/arm/libecompass.a or no arm-none-eabi-size)"
    return f"{sum(text)} B .text (magcal_*.c, {len(text)} files, -Os)"


def aided_fit_ms(frame: str) -> str:
    """Median of the best-of-5 time (ms) of one aided 10-element fit
    (ec_aided_fit through ecompass._core, all samples static) over 3 seeds,
    per coverage and N, without and with the mounting rotation."""
    from ecompass import _core

    lines = []
    for cov in ("full", "cap60", "handheld", "vehicle"):
        cells = []
        for n in (300, 1000, 3000):
            per = []
            for seed in range(3):
                sc = cp.scenario(
                    cov, n, np.random.default_rng(seed), v_max_ut=300.0, noise_ut=0.3, frame=frame
                )
                b, a = sc.mag_ut.astype(np.float32), sc.accel_g.astype(np.float32)
                st = np.ones(n, np.uint8)
                per.append(
                    [
                        best_of(
                            lambda r=r, b=b, a=a, st=st: _core.magcal_aided(10, b, a, st, 0.0, r), 5
                        )
                        * 1e3
                        for r in (0, 1)
                    ]
                )
            med = np.median(np.array(per), axis=0)
            cells.append(f"N={n}: {med[0]:.2f} / {med[1]:.2f}")
        lines.append(f"  {cov:<9}" + "   ".join(cells))
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10, help="seeded trials per cell (default 10)")
    ap.add_argument(
        "--quick",
        action="store_true",
        help=f"N in {QUICK['ns']}, {QUICK['trials']} trials per cell",
    )
    ap.add_argument("--seed", type=int, default=2027)
    ap.add_argument(
        "--eval-n", type=int, default=1000, help="independent orientations for the heading RMS"
    )
    ap.add_argument("--frame", default="ned", choices=("ned", "android", "win8"))
    ap.add_argument("--csv", metavar="OUT", help="write every cell x method to OUT")
    ap.add_argument("--build", default="build/host")
    ap.add_argument("--arm-build", default="build/arm")
    ap.add_argument("--peers-only", action="store_true", help="skip ecompass.calibrate")
    args = ap.parse_args()

    noises, ns, trials = NOISES, NS, args.trials
    if args.quick:
        noises, ns, trials = QUICK["noises"], QUICK["ns"], QUICK["trials"]
    ours = [] if args.peers_only else our_methods()
    methods = ours + peer_methods()
    print(f"machine: {machine()}")
    if not ours:
        print("ecompass.calibrate: not available (or --peers-only): peers only")
    print(
        f"grid: noise {list(noises)} uT x N {list(ns)} x coverage {list(COVERAGES)} x "
        f"|V| max {[int(v) for v in V_MAXES]} uT, {trials} trials per cell, seed {args.seed}"
    )
    print(
        f"frame {args.frame}, B = {FIELD_UT:g} uT, inclination {INCL_DEG:g} deg; W symmetric, "
        f"diagonal 1 +- 0.3, off-diagonal +- 0.1; |V| uniform in [0, max], direction uniform"
    )
    print(
        f"heading RMS on {args.eval_n} independent Haar orientations, noise-free, exact tilt, "
        f"true distortion, estimated calibration; 'bad' = heading RMS > {BAD_DEG:g} deg"
    )
    t0 = time.perf_counter()
    records = run_grid(
        methods, noises, ns, COVERAGES, V_MAXES, trials, args.seed, args.eval_n, args.frame
    )
    elapsed = time.perf_counter() - t0
    print_tables(records, methods, ns)
    if args.csv:
        write_csv(records, args.csv)
        print(f"\nwrote {args.csv}")
    x86_fit = callgrind_fit(Path(args.build) / "bench" / "c" / "bench_magcal", 300)
    print(f"\nx86 (callgrind): {x86_fit}")
    print(
        "  anchor (docs/references.md section 7, measured elsewhere): NXP 10-element ~126k + 505 N "
        f"= {126000 + 505 * 300} at N = 300"
    )
    print(f"Cortex-M4F code size: {arm_size(Path(args.arm_build))}")
    print(
        "  anchor (docs/references.md section 7): NXP 4+7+10 solvers 7.0 KB, "
        "10-element alone 4.8 KB"
    )
    print(
        "aided fit, ms per fit through Python (analytic Jacobian; without / with the "
        "mounting rotation):"
    )
    print(aided_fit_ms(args.frame))
    print(f"\n{len(records)} fits in {elapsed:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
