"""``ecompass validate --target m4f``: the eCompass scenarios run on an
emulated Cortex-M4F (QEMU mps2-an386) or on your board, scored on the host.

The image (cmake/m4f/validate_main.c with the C core, or your own built the
same way) reads the scenario's samples from a file through semihosting and
writes its results to another; a runner starts it as

    RUNNER IMAGE FRAME IN.bin OUT.bin

(the default runner is cmake/m4f/run.sh: QEMU with semihosting; --target-cmd
names yours, e.g. a debug-probe script with semihosting enabled).
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ecompass.compass import STATUS_NAMES
from ecompass.errors import AlgorithmError, InputError
from ecompass.shell import run_checked

TARGETS = ("m4f",)
M4F_CFLAGS = (
    "-std=c99",
    "-mcpu=cortex-m4",
    "-mthumb",
    "-mfloat-abi=hard",
    "-mfpu=fpv4-sp-d16",
    "-Os",
    "-ffunction-sections",
    "-fdata-sections",
    "-fno-math-errno",
    "-fno-trapping-math",
    "-ffp-contract=off",
)
BLOCK = 256  # samples per output block, as validate_main.c


def _is_tree(root: Path) -> bool:
    return (root / "cmake" / "m4f" / "m4f.ld").is_file() and (root / "c" / "src").is_dir()


def _own_trees() -> Iterator[Path]:
    """This package's own sources: the copy installed with it (setup.py puts
    the core and cmake/m4f in ecompass/_target), or the checkout this very
    module runs from (src/ecompass/target.py in it)."""
    here = Path(__file__).resolve()
    yield here.parent / "_target"
    if here.parent.name == "ecompass" and here.parent.parent.name == "src":
        yield here.parents[2]


def source_root(source: str | None = None) -> Path:
    """The tree the image is built from and whose run.sh runs it: ``source``
    (--source DIR) or ECOMPASS_SOURCE_DIR when given, else this package's
    own (_own_trees). Never a tree found from the working directory: a
    directory the user merely stands in must not choose the code that runs."""
    given, what = (
        (source, "--source")
        if source is not None
        else (os.environ.get("ECOMPASS_SOURCE_DIR"), "ECOMPASS_SOURCE_DIR")
    )
    if given:
        root = Path(given)
        if not _is_tree(root):
            raise InputError(
                f"{what}: {given} is not an ecompass source tree (no cmake/m4f/m4f.ld and c/src)"
            )
        return root.resolve()
    for root in _own_trees():
        if _is_tree(root):
            return root
    raise InputError(
        "--target m4f: this installation holds no target sources "
        "(ecompass/_target): give --source DIR, an ecompass checkout"
    )


def _sources(root: Path) -> tuple[list[Path], list[Path]]:
    """The image's C sources, and every file its build depends on."""
    m4f = root / "cmake" / "m4f"
    sources = sorted((root / "c" / "src").glob("*.c")) + [
        m4f / "startup.c",
        m4f / "validate_main.c",
    ]
    deps = (
        sources
        + sorted((root / "c" / "include" / "ecompass").glob("*.h"))
        + sorted((root / "c" / "src").glob("*.h"))
        + [m4f / "m4f.ld"]
    )
    return sources, deps


def _cache_dir(root: Path, gcc: str) -> Path:
    """Where the image of these sources is kept between runs: the user's
    cache (XDG_CACHE_HOME or ~/.cache), keyed by the compiler, the flags and
    every source's bytes; a temporary directory when there is none."""
    import hashlib

    h = hashlib.sha256("\0".join([os.path.realpath(gcc), *M4F_CFLAGS]).encode())
    for path in _sources(root)[1]:
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        out = base / "ecompass" / f"m4f-validate-{h.hexdigest()[:20]}"
        out.mkdir(parents=True, exist_ok=True)
        return out
    except (OSError, RuntimeError):  # no home, or not writable
        import atexit

        out = Path(tempfile.mkdtemp(prefix="ecompass-m4f-"))
        atexit.register(shutil.rmtree, out, True)
        return out


def build_image(root: Path, out_dir: Path | None = None) -> Path:
    """The validation image for Cortex-M4F built from ``root``: into
    ``out_dir``, or once per content into the user's cache (_cache_dir).
    Nothing is written into ``root``."""
    gcc = shutil.which("arm-none-eabi-gcc")
    if gcc is None:
        raise InputError(
            "--target m4f: arm-none-eabi-gcc not found (apt-get install "
            "gcc-arm-none-eabi libnewlib-arm-none-eabi)"
        )
    m4f = root / "cmake" / "m4f"
    sources, _ = _sources(root)
    cached = out_dir is None
    into = _cache_dir(root, gcc) if out_dir is None else out_dir
    elf = into / "validate.elf"
    if cached and elf.is_file():
        return elf
    into.mkdir(parents=True, exist_ok=True)
    tmp = into / f"validate.elf.{os.getpid()}.tmp"
    cmd = [
        gcc,
        *M4F_CFLAGS,
        f"-I{root / 'c' / 'include'}",
        *map(str, sources),
        "-nostartfiles",
        "--specs=nano.specs",
        "--specs=rdimon.specs",
        "-T",
        str(m4f / "m4f.ld"),
        "-Wl,--gc-sections",
        "-lm",
        "-o",
        str(tmp),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise InputError(f"--target m4f: building the image failed: {tail}")
    tmp.replace(elf)  # whole or absent, for a concurrent run
    return elf


def _read_results(data: bytes, n: int) -> tuple[NDArray[np.float32], NDArray[np.uint8]]:
    """(n, 4) heading, roll, pitch and inclination (deg), and n status
    codes, from the image's output blocks."""
    res = np.empty((n, 4), np.float32)
    status = np.empty(n, np.uint8)
    pos = done = 0
    while done < n:
        k = min(BLOCK, n - done)
        need = 17 * k
        if len(data) - pos < need:
            raise ValueError(f"{done} of {n} samples in the output")
        res[done : done + k] = np.frombuffer(data, "<f4", 4 * k, pos).reshape(k, 4)
        status[done : done + k] = np.frombuffer(data, np.uint8, k, pos + 16 * k)
        pos += need
        done += k
    if pos != len(data):
        raise ValueError(f"{len(data) - pos} bytes past {n} samples in the output")
    return res, status


def target_ecompass(
    target: str | None = "m4f",
    target_cmd: str | None = None,
    image: str | None = None,
    timeout_s: float = 30.0,
    source: str | None = None,
) -> Callable[[str, ArrayLike, ArrayLike], SimpleNamespace]:
    """An eCompass for validate() that runs on the target: ``run(frame,
    accel_g, mag_ut)`` writes the samples, runs the image and reads back
    heading, roll, pitch, inclination and status. The image and run.sh come
    from ``source`` (source_root)."""
    if target not in (None, *TARGETS):
        raise InputError(f"--target: unknown target {target!r} (have {', '.join(TARGETS)})")
    root = None
    if image is None:
        root = source_root(source)
        elf = build_image(root)
    else:
        elf = Path(image)
        if not elf.is_file():
            raise InputError(f"--target-image: no file {image}")
    if target_cmd is None:
        if shutil.which("qemu-system-arm") is None:
            raise InputError(
                "--target m4f: qemu-system-arm not found (apt-get install "
                "qemu-system-arm), or name your runner with --target-cmd"
            )
        root = root or source_root(source)
        runner = "bash " + shlex.quote(str(root / "cmake" / "m4f" / "run.sh"))
    else:
        runner = target_cmd

    def run(frame: str, accel_g: ArrayLike, mag_ut: ArrayLike) -> SimpleNamespace:
        accel = np.asarray(accel_g, np.float32).reshape(-1, 3)
        mag = np.asarray(mag_ut, np.float32).reshape(-1, 3)
        n = len(accel)
        with tempfile.TemporaryDirectory(prefix="ecompass-target-") as d:
            fin, fout = Path(d) / "in.bin", Path(d) / "out.bin"
            np.ascontiguousarray(np.hstack([accel, mag]), "<f4").tofile(fin)
            cmd = " ".join([runner, *map(shlex.quote, (str(elf), frame, str(fin), str(fout)))])
            # QEMU's own bound first (run.sh), the shell's 10 s later
            run_checked(
                cmd,
                "target run",
                timeout_s + 10,
                env={"ECOMPASS_QEMU_TIMEOUT": f"{max(1, int(timeout_s))}"},
            )
            try:
                res, status = _read_results(fout.read_bytes() if fout.exists() else b"", n)
            except ValueError as exc:
                raise AlgorithmError(f"malformed target output: {exc}") from None
        names = np.array(
            [STATUS_NAMES[s] if s < len(STATUS_NAMES) else f"status_{s}" for s in status],
            dtype=object,
        )
        cols = {
            k: (res[:, i] if np.isfinite(res[:, i]).any() else None)
            for i, k in enumerate(("heading_deg", "roll_deg", "pitch_deg", "inclination_deg"))
        }
        cols["heading_deg"] = res[:, 0]
        return SimpleNamespace(**cols, status=status.astype(np.int64), status_names=names)

    where = f"command {target_cmd}" if target_cmd else "QEMU mps2-an386"
    run.__name__ = f"{elf.name} on Cortex-M4F ({where})"
    return run
