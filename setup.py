"""Only the extension: the same C core sources as CMake, plus the glue file.

Metadata lives in pyproject.toml. The flags match CMakeLists.txt so that the
Python path and the C path give identical numbers.
"""

import glob
import os
import shutil
import sys
import sysconfig
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

core_sources = sorted(glob.glob("c/src/*.c"))

#: What `ecompass validate --target m4f` builds its image from: the C core and
#: cmake/m4f, shipped in the package (ecompass/_target) so that the installed
#: package builds its own sources, never a tree found near the working directory.
TARGET_FILES = (
    "c/src/*.c",
    "c/src/*.h",
    "c/include/ecompass/*.h",
    "cmake/m4f/m4f.ld",
    "cmake/m4f/run.sh",
    "cmake/m4f/startup.c",
    "cmake/m4f/validate_main.c",
)


def use_limited_api():
    """The glue is built for the stable ABI (one abi3 wheel for CPython 3.11
    and later: the buffer protocol is in the limited API from 3.11) unless the
    interpreter is 3.10, a free-threaded build (no stable ABI before 3.15) or
    not CPython, or ECOMPASS_LIMITED_API=0 asks for the version-specific build
    (bench/bench_abi3.py compares the two)."""
    env = os.environ.get("ECOMPASS_LIMITED_API", "").strip()
    if env not in ("", "0", "1"):
        sys.exit(f"setup.py: ECOMPASS_LIMITED_API must be 0 or 1, not {env!r}")
    if env == "0":
        return False
    return (
        sys.implementation.name == "cpython"
        and sys.version_info >= (3, 11)
        and not sysconfig.get_config_var("Py_GIL_DISABLED")
    )


LIMITED_API = use_limited_api()


class BuildExtFlags(build_ext):
    """MSVC (the Windows wheels) knows none of the GCC spellings: /O2, and
    /fp:precise, under which it does not contract a*b+c into an FMA, as
    -ffp-contract=off keeps GCC and clang from doing."""

    def build_extensions(self):
        if self.compiler.compiler_type == "msvc":
            for ext in self.extensions:
                ext.extra_compile_args = ["/O2", "/fp:precise"]
        super().build_extensions()
        # Only the extension just built: a build directory kept from a build
        # of the other ABI (abi3 or version-specific) still holds that one,
        # which the interpreter would prefer or find beside this one.
        for ext in self.extensions:
            built = Path(self.get_ext_fullpath(ext.name))
            stem = built.name.split(".")[0]
            for other in built.parent.glob(stem + ".*"):
                if other != built and other.suffix in (".so", ".pyd"):
                    other.unlink()


class BuildPyWithTarget(build_py):
    def run(self):
        # A build directory left by an earlier build keeps the modules that
        # src/ecompass no longer has (a module split, a rename), and they
        # would be installed beside the current ones: the package's Python
        # files are copied afresh each time (the extension stays).
        stale = Path(self.build_lib) / "ecompass"
        if stale.is_dir():
            for old in stale.glob("*.py*"):
                if old.suffix in (".py", ".pyi"):
                    old.unlink()
        super().run()
        dest = Path(self.build_lib) / "ecompass" / "_target"
        for pattern in TARGET_FILES:
            for src in sorted(glob.glob(pattern)):
                out = dest / src
                out.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, out)


setup(
    cmdclass={"build_py": BuildPyWithTarget, "build_ext": BuildExtFlags},
    # the wheel's tag: cp311-abi3 (installs on every CPython from 3.11)
    options={"bdist_wheel": {"py_limited_api": "cp311"}} if LIMITED_API else {},
    ext_modules=[
        Extension(
            "ecompass._core",
            sources=["src/ecompass/_core.c", "src/ecompass/_online.c", *core_sources],
            include_dirs=["c/include", "c/src"],
            py_limited_api=LIMITED_API,
            define_macros=[("Py_LIMITED_API", "0x030B0000")] if LIMITED_API else [],
            extra_compile_args=[
                "-std=c99",
                "-O3",
                "-fno-math-errno",
                "-fno-trapping-math",
                "-ffp-contract=off",
            ],
        )
    ],
)
