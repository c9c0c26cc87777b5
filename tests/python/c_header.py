"""Read an exported C header with the C compiler: a program that includes
it prints the numbers the compiler read (the tests' independent parser)."""

import re
import shutil
import subprocess
from pathlib import Path

INCLUDE = Path(__file__).resolve().parents[2] / "c" / "include"


def printed(header: Path, body: str, tmp_path: Path) -> list:
    """Lines printed by ``int main(void) { int i, j; BODY return 0; }``
    compiled (strict C99, warnings as errors) with ``header`` included."""
    prog = tmp_path / "print_header.c"
    prog.write_text(
        f'#include <stdio.h>\n#include "{header}"\nint main(void) {{\n  int i, j;\n{body}\n'
        "  (void)i; (void)j;\n  return 0;\n}\n"
    )
    exe = tmp_path / "print_header"
    subprocess.run(
        [
            shutil.which("cc"),
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-Wmissing-field-initializers",
            "-I",
            str(INCLUDE),
            str(prog),
            "-o",
            str(exe),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return subprocess.run(
        [str(exe)], check=True, capture_output=True, text=True
    ).stdout.splitlines()


def names_defined(header: Path, tmp_path: Path):
    """(the macros and objects ``header`` defines, its code with comments
    removed), read by the compiler; the header must compile alone (strict
    C99, warnings as errors)."""
    cc = shutil.which("cc")
    prog = tmp_path / "include_header.c"
    prog.write_text(f'#include "{header}"\nint main(void) {{ return 0; }}\n')
    subprocess.run(
        [
            cc,
            "-std=c99",
            "-pedantic",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-Wno-unused-const-variable",
            "-I",
            str(INCLUDE),
            str(prog),
            "-o",
            str(tmp_path / "include_header"),
        ],
        check=True,
        capture_output=True,
        text=True,
    )

    def preprocess(text, *flags):
        src = tmp_path / "preprocess.c"
        src.write_text(text)
        return subprocess.run(
            [cc, "-std=c99", "-E", "-P", *flags, "-I", str(INCLUDE), str(src)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout

    base = '#include <stdint.h>\n#include "ecompass/frame.h"\n'
    own = f'#include "{header}"\n'

    def macros(text):
        return {line.split()[1].split("(")[0] for line in preprocess(text, "-dM").splitlines()}

    code, before = preprocess(own), preprocess(base)
    assert code.startswith(before)  # the header includes those two first
    code = code[len(before) :]
    return (macros(own) - macros(base)) | set(re.findall(r"static const \w+ (\w+)", code)), code
