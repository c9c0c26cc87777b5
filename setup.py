"""Only the extension: the same C core sources as CMake, plus the glue file.

Metadata lives in pyproject.toml. The flags match CMakeLists.txt so that the
Python path and the C path give identical numbers.
"""
import glob
import shutil
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_py import build_py

core_sources = sorted(glob.glob("c/src/*.c"))

#: What `ecompass validate --target m4f` builds its image from: the C core and
#: cmake/m4f, shipped in the package (ecompass/_target) so that the installed
#: package builds its own sources, never a tree found near the working directory.
TARGET_FILES = ("c/src/*.c", "c/src/*.h", "c/include/ecompass/*.h", "cmake/m4f/m4f.ld",
                "cmake/m4f/run.sh", "cmake/m4f/startup.c", "cmake/m4f/validate_main.c")


class BuildPyWithTarget(build_py):
    def run(self):
        super().run()
        dest = Path(self.build_lib) / "ecompass" / "_target"
        for pattern in TARGET_FILES:
            for src in sorted(glob.glob(pattern)):
                out = dest / src
                out.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, out)


setup(
    cmdclass={"build_py": BuildPyWithTarget},
    ext_modules=[
        Extension(
            "ecompass._core",
            sources=["src/ecompass/_core.c", "src/ecompass/_online.c", *core_sources],
            include_dirs=["c/include", "c/src"],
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
