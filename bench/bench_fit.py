"""The 10-element algebraic fit's cost against N (ec_magcal_fit_algebraic,
bench/c/bench_fit.c): x86 instructions (callgrind), Cortex-M4F instructions
and VDIV/VSQRT (bench/m4f_count.py; cycles counted as instructions + 13 per
VDIV/VSQRT, 14 cycles each) and wall time (min and median of interleaved
repetitions), beside NXP's published figures for fUpdateCalibration10EIG
(the targets: 425 x86 instructions a sample; 20 / 25 / 45 us at N = 100 /
300 / 1000 on this machine class, docs/performance.md).

With --baseline REV the same driver is also built against c/ of git
revision REV and every cell is measured for both in the same run, the
repetitions interleaved; the ratio column is this tree over REV.

usage: python bench/bench_fit.py [--baseline REV] [--reps 7] [--ns 50,100,300,1000,3000]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tarfile
from io import BytesIO
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from common import build_host, build_m4f, callgrind_inclusive, machine  # noqa: E402

NXP_X86_PER_SAMPLE = 425
NXP_WALL_US = {100: 20.0, 300: 25.0, 1000: 45.0}
FN = "ec_magcal_fit_algebraic"


def tree_of(rev: str, out: Path) -> Path:
    """c/ of git revision ``rev``, extracted under ``out``."""
    blob = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "c"], check=True, capture_output=True
    ).stdout
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    with tarfile.open(fileobj=BytesIO(blob)) as t:
        t.extractall(out, filter="data")
    return out


def build(c_dir: Path, out: Path) -> tuple[Path, Path | None]:
    out.mkdir(parents=True, exist_ok=True)
    srcs = [*map(str, sorted((c_dir / "src").glob("*.c"))), str(HERE / "c" / "bench_fit.c")]
    inc = f"-I{c_dir / 'include'}"
    host = out / "bench_fit"
    build_host([inc, *srcs], host)
    if not shutil.which("arm-none-eabi-gcc"):
        return host, None
    elf = out / "bench_fit.elf"
    build_m4f([inc, *srcs], elf)
    return host, elf


def m4f(elf: Path | None, n: int) -> tuple[int, int] | None:
    if elf is None:
        return None
    try:
        import unicorn  # noqa: F401
    except ImportError:
        return None
    from m4f_count import count_calls

    slow: dict[int, list[int]] = {}
    got = count_calls(elf, "bench_main", n, "bench_case", {1: FN}, slow=slow)
    return got[1][0], slow[1][0]


def wall(exes: list[Path], n: int, reps: int, inner: int) -> list[tuple[float, float]]:
    """Interleaved: each repetition runs every build once; min of the
    per-run minima, median of the per-run medians (us)."""
    runs: list[list[tuple[float, float]]] = [[] for _ in exes]
    for _ in range(reps):
        for k, exe in enumerate(exes):
            out = subprocess.run(
                [str(exe), "time", str(n), str(inner)], check=True, capture_output=True, text=True
            ).stdout.split()
            runs[k].append((float(out[0]), float(out[1])))
    return [(min(a for a, _ in r), statistics.median(b for _, b in r)) for r in runs]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="a git revision to measure beside this tree")
    ap.add_argument("--reps", type=int, default=7, help="interleaved repetitions")
    ap.add_argument("--ns", default="50,100,300,1000,3000")
    ap.add_argument("--build", default=str(ROOT / "build" / "bench-fit"))
    args = ap.parse_args()
    ns = [int(x) for x in args.ns.split(",")]
    bdir = Path(args.build)
    builds = {"this tree": build(ROOT / "c", bdir / "tree")}
    if args.baseline:
        base = tree_of(args.baseline, bdir / "base-src")
        builds[args.baseline] = build(base / "c", bdir / "base")
    names = list(builds)
    print(f"machine: {machine()}")
    print(f"{FN}, 10 elements; wall: min / median of {args.reps} interleaved runs")
    head = f"{'N':>5} {'build':<12} {'x86 instr':>10} {'/sample':>8} {'M4F instr':>10} "
    head += f"{'VDIV+VSQRT':>10} {'M4F cycles':>10} {'/sample':>8} {'min us':>8} {'med us':>8}"
    print(head + f" {'NXP us':>7}")
    rows: dict[tuple[str, int], dict] = {}
    for n in ns:
        inner = max(5, 30000 // n)
        times = wall([builds[k][0] for k in names], n, args.reps, inner)
        for k, (tmin, tmed) in zip(names, times, strict=True):
            x86 = callgrind_inclusive([builds[k][0], "once", str(n)], FN, f"fit_{n}")
            mc = m4f(builds[k][1], n)
            cyc = mc[0] + 13 * mc[1] if mc else None
            rows[(k, n)] = dict(x86=x86, m4f=mc, cyc=cyc, tmin=tmin, tmed=tmed)

            def f(v, w, per=False, n=n):
                if v is None:
                    return f"{'-':>{w}}"
                return f"{v / n:>{w}.0f}" if per else f"{v:>{w}}"

            line = f"{n:>5} {k:<12} {f(x86, 10)} {f(x86, 8, True)} "
            line += f"{f(mc and mc[0], 10)} {f(mc and mc[1], 10)} {f(cyc, 10)} {f(cyc, 8, True)} "
            line += f"{tmin:>8.1f} {tmed:>8.1f} {NXP_WALL_US.get(n, float('nan')):>7.0f}"
            print(line)
    for k in names:
        x = [rows[(k, n)]["x86"] for n in ns]
        c = [rows[(k, n)]["cyc"] for n in ns]
        if len(ns) > 1 and None not in x:
            marg = (x[-1] - x[-2]) / (ns[-1] - ns[-2])
            msg = f"{k}: marginal x86 instructions a sample (N {ns[-2]} -> {ns[-1]}) {marg:.0f}"
            msg += f" (NXP {NXP_X86_PER_SAMPLE})"
            if None not in c:
                msg += f"; marginal M4F cycles a sample {(c[-1] - c[-2]) / (ns[-1] - ns[-2]):.0f}"
            print(msg)
    if args.baseline:
        b = args.baseline
        print(f"ratios, this tree / {b}:")
        for n in ns:
            t, o = rows[(names[0], n)], rows[(b, n)]
            parts = [f"N {n:>5}"]
            if t["x86"] and o["x86"]:
                parts.append(f"x86 instr {t['x86'] / o['x86']:.3f}")
            if t["cyc"] and o["cyc"]:
                parts.append(f"M4F cycles {t['cyc'] / o['cyc']:.3f}")
            parts.append(f"wall min {t['tmin'] / o['tmin']:.3f} median {t['tmed'] / o['tmed']:.3f}")
            print("  " + ", ".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
