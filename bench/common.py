"""Shared helpers of the benchmarks: machine description, best-of timing,
callgrind instruction counts, Cortex-M4F code size, and the builds of a
benchmark program for the host and for the counter's M4F image."""

from __future__ import annotations

import os
import platform
import re
import shutil
import subprocess
import time
from collections.abc import Callable, Sequence
from pathlib import Path


def machine() -> str:
    """One line naming the machine the numbers come from."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import numpy

    return (
        f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, NumPy {numpy.__version__}"
    )


def best_of(fn: Callable[[], object], repeats: int) -> float:
    """Smallest wall time of ``repeats`` calls, seconds."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def callgrind_inclusive(argv: Sequence[str], symbol: str, tag: str) -> int | None:
    """Inclusive x86 instructions of ``symbol`` in one run of ``argv`` under
    valgrind --tool=callgrind; None without valgrind, on a failed run or when
    the symbol is absent."""
    if not Path(argv[0]).exists() or not (
        shutil.which("valgrind") and shutil.which("callgrind_annotate")
    ):
        return None
    out_file = Path("/tmp") / f"ecompass_cg_{tag}.out"
    try:
        subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_file}", *map(str, argv)],
            check=True,
            capture_output=True,
            timeout=300,
        )
        ann = subprocess.run(
            ["callgrind_annotate", "--inclusive=yes", str(out_file)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    except (subprocess.SubprocessError, OSError):
        return None
    for line in ann.splitlines():
        if re.search(rf"\b{symbol}\b", line):
            return int(line.split()[0].replace(",", ""))
    return None


def arm_text_bytes(build: Path, object_pattern: str) -> list[int]:
    """Cortex-M4F .text of the objects of build/libecompass.a whose name
    matches ``object_pattern`` (arm-none-eabi-size); [] when not built."""
    lib = build / "libecompass.a"
    if not lib.exists() or not shutil.which("arm-none-eabi-size"):
        return []
    out = subprocess.run(
        ["arm-none-eabi-size", str(lib)], check=True, capture_output=True, text=True
    ).stdout
    return [int(line.split()[0]) for line in out.splitlines() if re.search(object_pattern, line)]


#: The host build of a benchmark program: the package's own flags (setup.py),
#: no contraction, so host and target compute the same floats.
HOST_CFLAGS = ["-std=c99", "-O3", "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off"]


def build_host(args: Sequence[str], exe: Path) -> None:
    """cc with HOST_CFLAGS: args are flags and sources."""
    subprocess.run(["cc", *HOST_CFLAGS, *args, "-lm", "-o", str(exe)], check=True)


def build_m4f(args: Sequence[str], elf: Path) -> None:
    """arm-none-eabi-gcc with validate --target m4f's flags, linked for the
    instruction counter (bench/m4f/m4f_bench.ld, no start files)."""
    from ecompass.target import M4F_CFLAGS

    ld = Path(__file__).resolve().parent / "m4f" / "m4f_bench.ld"
    subprocess.run(
        [
            "arm-none-eabi-gcc",
            *M4F_CFLAGS,
            *args,
            "-nostartfiles",
            "--specs=nano.specs",
            "--specs=nosys.specs",
            "-T",
            str(ld),
            "-Wl,--gc-sections",
            "-lm",
            "-o",
            str(elf),
        ],
        check=True,
    )
