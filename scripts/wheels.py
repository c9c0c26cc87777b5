"""Build the wheels from the sdist in dist/, and test them in fresh venvs
that have no C compiler (docs/packaging.md).

  python scripts/wheels.py build [--dist dist]
      One wheel per ABI the interpreters here need, each built by pip from
      the sdist in dist/ (so the wheels come from the released sources):
      cp310 (CPython 3.10) and cp311-abi3 (3.11 and later). On Linux each
      is repaired by auditwheel (patchelf) to the manylinux tag its glibc
      symbol versions allow; `auditwheel show` is printed for each.

  python scripts/wheels.py test [--dist dist] [--full PYTHON]
      For every interpreter found, a fresh venv whose PATH holds symlinks to
      the venv's python and to a fixed list of tools the tests use, none of
      them a C compiler; CC and its kin are unset. ecompass is installed
      from dist/ only (--no-index --only-binary=:all:), its dependencies and
      the test tools from the index as binaries only. The interpreter given
      by --full (default: $PYTHON or python3) runs the whole Python suite,
      the others tests/python/test_smoke.py.

The interpreters: $PYTHON (default python3), always, and CPython 3.10 to
3.13 from pyenv (`pyenv root`, else ~/.pyenv) where present; each absent
one is named as skipped. The tool itself runs in the project's .venv (it
needs auditwheel and, on 3.10, tomli).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
WORK = ROOT / "build" / "wheels"
MINORS = (10, 11, 12, 13)

#: Tools the Python tests run besides the interpreter (the shell scripts they
#: write use the POSIX utilities). None of them compiles C; the tests that
#: need a compiler carry the needs_cc marker and skip here.
TOOLS = (
    "sh",
    "bash",
    "env",
    "cat",
    "cp",
    "mv",
    "rm",
    "ln",
    "mkdir",
    "rmdir",
    "touch",
    "chmod",
    "head",
    "tail",
    "sleep",
    "echo",
    "printf",
    "true",
    "false",
    "test",
    "ls",
    "sort",
    "tr",
    "wc",
    "cut",
    "sed",
    "grep",
    "awk",
    "tee",
    "dd",
    "kill",
    "timeout",
    "mktemp",
    "dirname",
    "basename",
    "readlink",
    "realpath",
    "stat",
    "id",
    "uname",
    "date",
    "od",
    "cmp",
    "diff",
    "find",
    "xargs",
    "setpriv",
    "chattr",
    "yes",
    "tmux",
    "git",
    "chromium",
    "chromium-browser",
    "qemu-system-arm",
)

#: What a PATH must not reach in the test venvs (and what test_installed.py
#: checks is absent); matched against every file name on that PATH.
COMPILER = re.compile(
    r"^(cc|c89|c99|c\+\+|gcc|g\+\+|clang|clang\+\+|tcc|icc|icx|cl|"
    r"[\w.-]*-(gcc|g\+\+|cc|clang))([-.\d]*)$"
)

#: Environment variables that would point a build at a compiler.
COMPILER_ENV = (
    "CC",
    "CXX",
    "CPP",
    "LDSHARED",
    "LDCXXSHARED",
    "CFLAGS",
    "CPPFLAGS",
    "LDFLAGS",
    "PYTHONPATH",
    "PYTHONHOME",
    "VIRTUAL_ENV",
    "ECOMPASS_LIMITED_API",
)


class Interp(NamedTuple):
    path: str  # what to run
    real: str  # its sys.executable, resolved: one entry per real interpreter
    minor: int  # 3.minor
    free_threaded: bool
    version: str

    @property
    def abi(self) -> str:
        """The wheel's ABI tag this interpreter installs (setup.py's rule)."""
        return "abi3" if self.minor >= 11 and not self.free_threaded else f"cp3{self.minor}"


def probe(path: str) -> Interp | None:
    code = (
        "import os, sys, sysconfig; print(os.path.realpath(sys.executable)); "
        "print(sys.version_info[1]); print(bool(sysconfig.get_config_var('Py_GIL_DISABLED')));"
        "print(sys.implementation.name, sys.version.split()[0])"
    )
    try:
        out = subprocess.run(
            [path, "-c", code], capture_output=True, text=True, check=True, timeout=120
        ).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return None
    impl, version = out[3].split()
    if impl != "cpython" or not out[1].isdigit():
        return None
    return Interp(path, out[0], int(out[1]), out[2] == "True", version)


def pyenv_root() -> Path:
    exe = shutil.which("pyenv")
    if exe:
        try:
            out = subprocess.run(
                [exe, "root"], capture_output=True, text=True, check=True, timeout=60
            ).stdout.strip()
            if out:
                return Path(out)
        except (OSError, subprocess.SubprocessError):
            pass
    return Path.home() / ".pyenv"


def interpreters(default: str) -> list[Interp]:
    """The default interpreter first, then pyenv's newest 3.10-3.13 patch
    releases not already the same interpreter; the absent ones reported."""
    found: list[Interp] = []
    first = probe(shutil.which(default) or default)
    if first is None:
        sys.exit(f"wheels.py: {default} is not a CPython interpreter that runs")
    found.append(first)
    versions = pyenv_root() / "versions"
    for minor in MINORS:
        patches = []
        for d in versions.glob(f"3.{minor}.*"):
            m = re.fullmatch(rf"3\.{minor}\.(\d+)", d.name)  # no 't' (free-threaded), no -dev
            if m and (d / "bin" / "python").exists():
                patches.append((int(m.group(1)), d / "bin" / "python"))
        if not patches:
            if first.minor != minor:
                print(f"wheels.py: skipped CPython 3.{minor}: no {versions}/3.{minor}.*")
            continue
        it = probe(str(max(patches)[1]))
        if it and all(it.real != f.real for f in found):
            found.append(it)
    return found


def sdist(dist: Path) -> Path:
    found = sorted(dist.glob("ecompass-*.tar.gz"))
    if len(found) != 1:
        sys.exit(
            f"wheels.py: expected one ecompass sdist in {dist}, found {len(found)} "
            "(make dist writes it)"
        )
    return found[0]


def clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in COMPILER_ENV}
    env.update(extra)
    return env


def fresh_venv(it: Interp, where: Path) -> Path:
    """A new venv of interpreter it at where; its python."""
    shutil.rmtree(where, ignore_errors=True)
    subprocess.run([it.path, "-m", "venv", str(where)], check=True, env=clean_env(), timeout=600)
    return where / "bin" / "python"


def run(argv: list[str], **kw) -> None:
    print("+", " ".join(map(str, argv)), flush=True)
    subprocess.run(list(map(str, argv)), check=True, **kw)


def build(args) -> int:
    dist = Path(args.dist).resolve()
    src = sdist(dist)
    raw = WORK / "raw"
    shutil.rmtree(raw, ignore_errors=True)
    raw.mkdir(parents=True)
    builders: dict[str, Interp] = {}
    for it in interpreters(args.python):
        builders.setdefault(it.abi, it)
    for abi, it in builders.items():
        print(
            f"wheels.py: building the {abi} wheel with CPython {it.version} ({it.path})", flush=True
        )
        py = fresh_venv(it, WORK / f"build-{abi}")
        # pip's isolated build of the sdist (setuptools from the index)
        run(
            [py, "-m", "pip", "wheel", "-q", "--no-deps", "--wheel-dir", raw, src],
            env=clean_env(),
            timeout=1800,
        )
    wheels = sorted(raw.glob("*.whl"))
    if not sys.platform.startswith("linux"):
        for whl in wheels:
            shutil.copy2(whl, dist / whl.name)
        print("wheels.py: not Linux: the wheels are copied unrepaired (no manylinux tag)")
    else:
        tools = Path(sys.executable).parent  # auditwheel and patchelf of this venv
        env = dict(os.environ, PATH=f"{tools}{os.pathsep}{os.environ.get('PATH', '')}")
        for whl in wheels:
            # --strip: the debug sections of the interpreter's CFLAGS (-g)
            # are half the extension's size and no user's concern
            run(
                [tools / "auditwheel", "repair", "--strip", "--wheel-dir", dist, whl],
                env=env,
                timeout=600,
                stdout=subprocess.DEVNULL,
            )
        for whl in sorted(dist.glob("*.whl")):
            run([tools / "auditwheel", "show", whl], env=env, timeout=600)
    for whl in sorted(dist.glob("*.whl")):
        print(f"wheels.py: {whl.name}")
    return 0


def compilerless_bin(where: Path, python: Path) -> Path:
    """A directory of symlinks: the venv's python and the TOOLS found on
    this PATH; never a compiler."""
    shutil.rmtree(where, ignore_errors=True)
    where.mkdir(parents=True)
    for name in ("python", "python3"):
        (where / name).symlink_to(python)
    for name in TOOLS:
        exe = shutil.which(name)
        if exe and not COMPILER.match(name):
            (where / name).symlink_to(exe)
    return where


def requirements(extra: str | None) -> list[str]:
    """The package's dependencies (with their markers), and an extra's."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    if extra:
        reqs += project["optional-dependencies"][extra]
    return reqs


def test_one(it: Interp, dist: Path, full: bool) -> float:
    """Install the wheel for it into a fresh compiler-less venv and run the
    whole suite (full) or the smoke set; the seconds it took."""
    t0 = time.monotonic()
    tag = f"{it.minor}{'t' if it.free_threaded else ''}"
    venv = WORK / f"test-{tag}"
    py = fresh_venv(it, venv)
    path = os.pathsep.join([str(compilerless_bin(WORK / f"bin-{tag}", py)), str(venv / "bin")])
    env = clean_env(PATH=path, ECOMPASS_WHEEL_VENV="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    version = (ROOT / "VERSION").read_text().strip()
    pip = [py, "-m", "pip", "install", "-q", "--only-binary=:all:"]
    run(
        [*pip, *requirements("test" if full else None), *([] if full else ["pytest>=7"])],
        env=env,
        timeout=1800,
    )
    run(
        [*pip, "--no-index", "--find-links", dist, "--no-deps", f"ecompass=={version}"],
        env=env,
        timeout=600,
    )
    run([py, "-m", "pip", "check"], env=env, timeout=300)
    tests = (
        ["tests/python"]
        if full
        else ["tests/python/test_smoke.py", "tests/python/test_installed.py"]
    )
    run(
        [py, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests],
        env=env,
        cwd=ROOT,
        timeout=3600,
    )
    return time.monotonic() - t0


def test(args) -> int:
    dist = Path(args.dist).resolve()
    full = probe(shutil.which(args.full) or args.full)
    if full is None:
        sys.exit(f"wheels.py: --full {args.full} is not a CPython interpreter that runs")
    failed, times = [], []
    for it in interpreters(args.python):
        is_full = it.real == full.real
        kind = "the whole suite" if is_full else "the smoke set"
        print(
            f"wheels.py: CPython {it.version} ({it.path}): the {it.abi} wheel, {kind}", flush=True
        )
        try:
            times.append(f"CPython {it.version} ({kind}): {test_one(it, dist, is_full):.0f} s")
        except subprocess.SubprocessError as e:
            print(f"wheels.py: CPython {it.version} FAILED: {e}", flush=True)
            failed.append(it.version)
    for line in times:
        print(f"wheels.py: {line}")
    if failed:
        print(f"wheels.py: failed on CPython {', '.join(failed)}")
        return 1
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("command", choices=("build", "test"))
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    ap.add_argument(
        "--python",
        default=os.environ.get("PYTHON") or "python3",
        help="the interpreter always built for and tested (default $PYTHON or python3)",
    )
    ap.add_argument(
        "--full",
        default=os.environ.get("PYTHON") or "python3",
        help="the interpreter that runs the whole suite",
    )
    args = ap.parse_args()
    return build(args) if args.command == "build" else test(args)


if __name__ == "__main__":
    sys.exit(main())
