"""Per-call cost on Cortex-M4F: exact instruction counts (unicorn, block
hook; bench/m4f_count.py) of the entry points firmware calls per sample or
per fit, beside the same calls' x86 instructions (callgrind) and x-io
Fusion's heading built the same way; and the worst-case stack per entry
point (cmake/m4f/stack.py, -fstack-usage call graph).

Fusion's MIT C sources (LICENSE.md in the sdist) come from the imufusion
sdist (PyPI), downloaded into build/fusion unless --fusion-dir names a
Fusion/ folder; they are compiled here, never committed.

usage: python bench/bench_m4f.py [--fusion-dir DIR] [--no-fusion]
"""

from __future__ import annotations

import argparse
import glob
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "cmake" / "m4f"))
from common import build_host, build_m4f, callgrind_inclusive, machine  # noqa: E402
from m4f_count import count_calls  # noqa: E402

from ecompass.target import M4F_CFLAGS  # noqa: E402

M4F = list(M4F_CFLAGS)  # validate --target m4f's flags (the toolchain file's)
NC, NSTREAM = 200, 3000  # bench_cost.c
# case id (bench_cost.c) -> (row, measured function, samples per call, calls of a host run)
CASES = {
    1: ("ec_compass_solve, one sample (all outputs)", "ec_compass_solve", 1, NC),
    2: ("ec_compass_batch per sample (all outputs)", "ec_compass_batch", NC, 1),
    3: ("ec_compass_batch per sample, no R, no q", "ec_compass_batch", NC, 1),
    14: ("ec_compass_heading, one sample (heading only)", "ec_compass_heading", 1, NC),
    11: ("x-io Fusion FusionCompass (heading only)", "FusionCompass", 1, NC),
    4: ("ec_online_update", "ec_online_update", 1, NSTREAM),
    5: ("ec_online_step (3000 steps, cap 256, slice 24)", "ec_online_step", 1, NSTREAM),
    6: ("ec_magcal_fit 4-element, N = 300, refined", "ec_magcal_fit", 1, 1),
    7: ("ec_magcal_fit 7-element, N = 300, refined", "ec_magcal_fit", 1, 1),
    8: ("ec_magcal_fit 10-element, N = 300, refined", "ec_magcal_fit", 1, 1),
    9: ("ec_aided_fit 10-element, N = 300", "ec_aided_fit", 1, 1),
    10: ("ec_sim_random_sample (noisy), per sample", "ec_sim_random_sample", 1, NC),
}
KNOWN = {12: "bench_known_22", 13: "bench_known_48"}


def fusion_sources(fusion_dir: str | None, build: Path) -> Path | None:
    if fusion_dir:
        d = Path(fusion_dir)
        return d if (d / "FusionCompass.c").is_file() else None
    found = glob.glob(str(build / "fusion" / "imufusion-*" / "Fusion" / "FusionCompass.c"))
    if not found:
        dl = build / "fusion"
        dl.mkdir(parents=True, exist_ok=True)
        # the sdist only (its build dependencies as wheels)
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "download",
                "-q",
                "--no-deps",
                "--no-binary",
                "imufusion",
                "imufusion",
                "-d",
                str(dl),
            ],
            capture_output=True,
        )
        for sdist in dl.glob("imufusion-*.tar.gz"):
            with tarfile.open(sdist) as t:
                t.extractall(dl, filter="data")
        found = glob.glob(str(dl / "imufusion-*" / "Fusion" / "FusionCompass.c"))
    return Path(found[0]).parent if found else None


def build(out: Path, fusion: Path | None):
    out.mkdir(parents=True, exist_ok=True)
    srcs = sorted(map(str, (ROOT / "c" / "src").glob("*.c"))) + [str(HERE / "m4f" / "bench_cost.c")]
    defs = [f"-I{ROOT / 'c' / 'include'}"]
    if fusion:
        srcs.append(str(fusion / "FusionCompass.c"))
        defs += [f"-I{fusion}", "-DHAVE_FUSION"]
        if "FusionCompassCalculateHeading" in (fusion / "FusionCompass.c").read_text():
            defs.append("-DFUSION_HEADING=FusionCompassCalculateHeading")
    elf, host = out / "bench_cost.elf", out / "bench_cost_host"
    build_m4f([*defs, *srcs], elf)
    build_host([*defs, *srcs], host)
    return elf, host


def stack_table(out: Path):
    import stack

    su = out / "su"
    su.mkdir(parents=True, exist_ok=True)
    for c in (ROOT / "c" / "src").glob("*.c"):
        subprocess.run(
            [
                "arm-none-eabi-gcc",
                *M4F,
                f"-I{ROOT / 'c' / 'include'}",
                "-fstack-usage",
                "-fcallgraph-info=su",
                "-c",
                str(c),
                "-o",
                str(su / (c.stem + ".o")),
            ],
            check=True,
        )
    frames, edges = stack.read_graph(su)
    return stack.worst(frames, edges, {}), frames


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fusion-dir", help="a Fusion/ source folder (default: the imufusion sdist)")
    ap.add_argument("--no-fusion", action="store_true")
    ap.add_argument("--build", default=str(ROOT / "build" / "bench-m4f"))
    args = ap.parse_args()
    if not shutil.which("arm-none-eabi-gcc"):
        print("arm-none-eabi-gcc not found: no Cortex-M4F figures")
        return 0
    try:
        import unicorn  # noqa: F401
    except ImportError:
        print("unicorn not installed (pip install 'ecompass[bench]'): no Cortex-M4F figures")
        return 0
    out = Path(args.build)
    fusion = None if args.no_fusion else fusion_sources(args.fusion_dir, out)
    elf, host = build(out, fusion)
    measured = {k: v[1] for k, v in CASES.items()}
    measured.update(KNOWN)
    counts = count_calls(elf, "bench_main", 0, "bench_case", measured)
    assert counts[12] == [22] and counts[13] == [48], "instruction counter off"
    visit, frames = stack_table(out)
    print(f"machine: {machine()}")
    print(
        "Cortex-M4F: arm-none-eabi-gcc -Os, unicorn instruction counts (exact, inclusive of "
        "callees); x86-64: gcc -O3, callgrind\n"
    )
    print(f"{'call':50} {'M4F mean':>10} {'M4F max':>10} {'x86 mean':>10} {'stack B':>8}")
    rows = {}
    for cid, (label, fn, per, host_calls) in CASES.items():
        c = counts.get(cid) or []
        if not c:
            print(f"{label:50} {'(not built)':>10}")
            continue
        mean, mx = sum(c) / len(c) / per, max(c) / per
        x86 = callgrind_inclusive([host, cid], fn, f"m4f_{cid}")
        x86s = f"{x86 / host_calls / per:10.0f}" if x86 else f"{'-':>10}"
        st = visit(fn, []) if frames.get(fn) is not None else None  # Fusion: not the core's
        sts = f"{st[0]}{'+cb' if st[2] else ''}" if st else "-"
        rows[cid] = (mean, mx)
        print(f"{label:50} {mean:10.0f} {mx:10.0f} {x86s} {sts:>8}")
    if 11 in rows:
        f = rows[11][0]
        print(f"\ntargets, against Fusion's heading-only call ({f:.0f} instructions):")
        for cid, what, limit in (
            (1, "ec_compass_solve, all outputs", 1.5),
            (14, "ec_compass_heading", 1.0),
            (3, "batch without R and q, per sample", 1.0),
        ):
            if cid in rows:
                r = rows[cid][0] / f
                print(
                    f"  {what:36} {rows[cid][0]:6.0f} = {r:.2f}x (target <= {limit}x: "
                    f"{'met' if r <= limit else 'NOT met'})"
                )
    if 5 in rows:
        w = rows[5][1]
        print(
            f"ec_online_step worst case: {w:.0f} instructions; Cortex-M4 runs about 1-1.5 "
            f"cycles per instruction from zero-wait memory (2 as a safe budget): <= {2 * w:.0f} "
            f"cycles = {2 * w / 64e3:.2f} ms at 64 MHz, "
            f"{100 * 2 * w / 64e3 / 10:.1f} % of a 10 ms tick"
        )
    print(
        "stack: worst case over the call graph (-fstack-usage); every entry point: "
        "python3 cmake/m4f/stack.py build/bench-m4f/su"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
