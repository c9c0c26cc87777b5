#!/usr/bin/env python3
"""Assemble the Arduino library (1.5 format, also a PlatformIO library) from
the C core: OUT/ecompass/ and OUT/ecompass-arduino-VERSION.zip.

    scripts/arduino.py [OUT]            (default build/arduino)

Layout (docs/arduino.md): library.properties and library.json from the
templates in arduino/ with the version from VERSION; src/ecompass.h (the
header Arduino finds the library by); src/ecompass/*.h the public headers,
so that <ecompass/xxx.h> resolves with only src/ on the include path;
src/*.c with the core's private headers beside them; examples/NAME/NAME.ino.
The folder is built beside its destination and renamed into place, and the
zip written to a temporary name and renamed: a failed run leaves what was
there before. Standard library only."""

from __future__ import annotations

import os
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NAME = "ecompass"
# a fixed timestamp: the same sources give the same zip
ZIP_DATE = (2020, 1, 1, 0, 0, 0)


class AssembleError(Exception):
    pass


def read_version(root: Path = ROOT) -> str:
    text = (root / "VERSION").read_text(encoding="utf-8").strip()
    # Arduino's Library Manager takes semver; the templates are filled with it verbatim
    if not re.fullmatch(r"\d+\.\d+\.\d+", text):
        raise AssembleError(f"VERSION: {text!r} is not MAJOR.MINOR.PATCH")
    return text


def fill(template: Path, version: str) -> str:
    text = template.read_text(encoding="utf-8")
    if "@VERSION@" not in text:
        raise AssembleError(f"{template}: no @VERSION@ placeholder")
    return text.replace("@VERSION@", version)


def _copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src, dst)


def populate(lib: Path, version: str, root: Path = ROOT) -> None:
    """Write the library's files into the empty folder lib."""
    tmpl = root / "arduino"
    (lib / "library.properties").write_text(
        fill(tmpl / "library.properties.in", version), encoding="utf-8"
    )
    (lib / "library.json").write_text(fill(tmpl / "library.json.in", version), encoding="utf-8")
    _copy(root / "LICENSE", lib / "LICENSE")
    _copy(tmpl / "ecompass.h", lib / "src" / "ecompass.h")
    for h in sorted((root / "c" / "include" / "ecompass").glob("*.h")):
        _copy(h, lib / "src" / "ecompass" / h.name)
    for f in sorted((root / "c" / "src").iterdir()):
        if f.suffix in (".c", ".h"):
            _copy(f, lib / "src" / f.name)
    examples = sorted(p for p in (tmpl / "examples").iterdir() if p.is_dir())
    if not examples:
        raise AssembleError("arduino/examples: no example")
    for ex in examples:
        if not (ex / f"{ex.name}.ino").is_file():
            raise AssembleError(f"{ex}: no {ex.name}.ino (Arduino needs NAME/NAME.ino)")
        for f in sorted(ex.iterdir()):
            _copy(f, lib / "examples" / ex.name / f.name)


def write_zip(lib: Path, dest: Path) -> None:
    """dest holds lib under its own top folder (what Add .ZIP Library expects)."""
    fd, tmp = tempfile.mkstemp(prefix=dest.name + ".", dir=dest.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(p for p in lib.rglob("*") if p.is_file()):
                info = zipfile.ZipInfo(f"{NAME}/{f.relative_to(lib).as_posix()}", ZIP_DATE)
                info.external_attr = 0o644 << 16
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, f.read_bytes())
        os.replace(tmp, dest)
    except BaseException:
        os.unlink(tmp)
        raise


def assemble(out: Path, root: Path = ROOT) -> tuple:
    """(library folder, zip) under out."""
    version = read_version(root)
    out.mkdir(parents=True, exist_ok=True)
    lib = out / NAME
    stage = Path(tempfile.mkdtemp(prefix=f".{NAME}.", dir=out))
    try:
        stage.chmod(0o755)  # mkdtemp's 0700 would become the library's
        populate(stage, version, root)
        old = None
        if lib.exists():
            old = out / f".{NAME}.old"
            shutil.rmtree(old, ignore_errors=True)
            os.replace(lib, old)
        os.replace(stage, lib)
        if old is not None:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    dest = out / f"{NAME}-arduino-{version}.zip"
    write_zip(lib, dest)
    return lib, dest


def main(argv: list) -> int:
    if len(argv) > 2:
        print("usage: scripts/arduino.py [OUT]", file=sys.stderr)
        return 2
    out = Path(argv[1]) if len(argv) > 1 else ROOT / "build" / "arduino"
    try:
        lib, dest = assemble(out)
    except (AssembleError, OSError) as exc:
        print(f"arduino.py: error: {exc}", file=sys.stderr)
        return 2
    print(f"{lib}/\n{dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
