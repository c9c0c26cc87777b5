#!/usr/bin/env python3
"""The Cortex-M4F sizes of docs/target.md, from the build that page shows.

Configures and builds the core with cmake/arm-none-eabi.cmake and no build
type (the project's default there, MinSizeRel), as docs/target.md's
"The CMake package" does, then links the two firmware examples
(examples/c/online_demo.c and examples/consumer/main.c, 256-sample engines
as static arrays) against it with newlib-nano, and prints Markdown: the
compiler line, the library per module and the examples. Sizes are bytes as
arm-none-eabi-size counts them: text is code plus read-only data.

usage: scripts/m4f_sizes.py BUILD_DIR    (docs/target.md's cog block runs it)
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
#: The examples are compiled as cmake/arm-none-eabi.cmake and CMakeLists.txt
#: compile the core (-Os, sections for --gc-sections, the core's FP flags).
CFLAGS = [
    "-std=c99",
    *TARGET,
    "-Os",
    "-ffunction-sections",
    "-fdata-sections",
    "-fno-math-errno",
    "-fno-trapping-math",
    "-ffp-contract=off",
    "-Wall",
    "-Wextra",
]
LDFLAGS = ["--specs=nano.specs", "--specs=nosys.specs", "-Wl,--gc-sections"]
EXAMPLES = [
    ("examples/c/online_demo.c", "EC_EXAMPLE_QUIET"),
    ("examples/consumer/main.c", "CONSUMER_QUIET"),
]
#: Output sections counted as text, data and bss (as arm-none-eabi-size does).
KIND = {
    ".text": "text",
    ".init": "text",
    ".fini": "text",
    ".rodata": "text",
    ".ARM.exidx": "text",
    ".eh_frame": "text",
    ".init_array": "text",
    ".fini_array": "text",
    ".data": "data",
    ".bss": "bss",
}


def run(cmd: list[str]) -> str:
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        sys.exit(f"m4f_sizes: {' '.join(cmd)} exited {proc.returncode}:\n{proc.stdout}")
    return proc.stdout


def build_library(build: Path) -> Path:
    run(
        [
            "cmake",
            "-S",
            str(ROOT),
            "-B",
            str(build / "lib"),
            f"-DCMAKE_TOOLCHAIN_FILE={ROOT / 'cmake' / 'arm-none-eabi.cmake'}",
            "-DECOMPASS_TESTS=OFF",
        ]
    )
    cache = (build / "lib" / "CMakeCache.txt").read_text()
    # the page describes the default build; a cached type would be another
    if re.search(r"^CMAKE_BUILD_TYPE:STRING=.+$", cache, re.M):
        sys.exit("m4f_sizes: a build type is cached in " + str(build / "lib"))
    run(["cmake", "--build", str(build / "lib"), "-j2"])
    return build / "lib" / "libecompass.a"


def sizes(path: Path) -> list[tuple[str, int, int, int]]:
    """(member or file, text, data, bss) per row of arm-none-eabi-size."""
    rows = []
    for line in run(["arm-none-eabi-size", str(path)]).splitlines()[1:]:
        f = line.split()
        rows.append((f[5], int(f[0]), int(f[1]), int(f[2])))
    return rows


def core_share(map_file: Path) -> dict[str, int]:
    """The bytes of the linked image that come from libecompass.a, per kind,
    from the linker map's input sections."""
    share = {"text": 0, "data": 0, "bss": 0}
    kind, pending = None, None
    entry = re.compile(r"^ (\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$")
    text = map_file.read_text()
    text = text[text.index("Linker script and memory map") :]
    for line in text.splitlines():
        if re.match(r"^\.\S+", line):  # an output section
            kind = KIND.get(line.split()[0])
            pending = None
            continue
        m = entry.match(line)
        if m is None:
            # a long input section name stands alone, its address on the next line
            alone = re.match(r"^ (\.\S+)$", line)
            pending = alone.group(1) if alone else None
            continue
        name = m.group(1) or pending
        pending = None
        if kind and name and name != "*fill*" and "libecompass.a(" in m.group(4):
            share[kind] += int(m.group(3), 16)
    return share


def symbol_size(elf: Path, name: str) -> int:
    for line in run(["arm-none-eabi-nm", "-S", str(elf)]).splitlines():
        f = line.split()
        if len(f) == 4 and f[3] == name:
            return int(f[1], 16)
    sys.exit(f"m4f_sizes: no symbol {name} in {elf}")


def newlib_version() -> str:
    macros = subprocess.run(
        [
            "arm-none-eabi-gcc",
            *TARGET,
            "--specs=nano.specs",
            "-dM",
            "-E",
            "-include",
            "newlib.h",
            "-",
        ],
        input="",
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    ).stdout
    m = re.search(r'^#define _NEWLIB_VERSION "([^"]+)"', macros, re.M)
    if m is None:
        sys.exit(f"m4f_sizes: no _NEWLIB_VERSION in newlib.h:\n{macros}")
    return m.group(1)


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        sys.exit(__doc__.strip().splitlines()[-1])
    build = Path(argv[1]).resolve()
    lib = build_library(build)
    gcc = run(["arm-none-eabi-gcc", "--version"]).splitlines()[0]
    print(f"{gcc} with newlib-nano {newlib_version()}, `-Os` (MinSizeRel):")
    print()
    print("| module | text B | data B | bss B |")
    print("| --- | ---: | ---: | ---: |")
    rows = sizes(lib)
    for member, t, d, b in rows:
        print(f"| {member.removesuffix('.obj')} | {t} | {d} | {b} |")
    print(
        f"| **libecompass.a** | **{sum(r[1] for r in rows)}** | "
        f"**{sum(r[2] for r in rows)}** | **{sum(r[3] for r in rows)}** |"
    )
    print()
    print(
        "| example (linked, `--gc-sections`) | text B | data B | bss B "
        "| of which the core: text B | bss: engine B + storage B |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for src, quiet in EXAMPLES:
        stem = Path(src).parent.name if src.endswith("main.c") else Path(src).stem
        elf = build / f"{stem}.elf"
        map_file = build / f"{stem}.map"
        run(
            [
                "arm-none-eabi-gcc",
                *CFLAGS,
                f"-D{quiet}",
                f"-I{ROOT / 'c' / 'include'}",
                str(ROOT / src),
                str(lib),
                *LDFLAGS,
                f"-Wl,-Map={map_file}",
                "-lm",
                "-o",
                str(elf),
            ]
        )
        ((_, t, d, b),) = sizes(elf)
        core = core_share(map_file)
        if core["data"] or core["bss"]:
            sys.exit(f"m4f_sizes: the core brings data or bss into {elf}: {core}")
        engine, storage = symbol_size(elf, "engine"), symbol_size(elf, "storage")
        print(f"| `{src}` | {t} | {d} | {b} | {core['text']} | {engine} + {storage} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
