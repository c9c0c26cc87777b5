"""The Arduino library that scripts/arduino.py assembles: its layout against
the Arduino 1.5 library format and PlatformIO's library.json, and the
example sketch run on the host against the stand-in core of
tests/arduino/stub (its Serial reads standard input and writes standard
output): MotionCal's Raw: lines, the calibration packet adopted and echoed,
a corrupt packet refused. scripts/arduino_check.sh builds the same for
Cortex-M4F (make test-arduino)."""

from __future__ import annotations

import importlib.util
import json
import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ecompass import motioncal

ROOT = Path(__file__).resolve().parent.parent.parent
STUB = ROOT / "tests" / "arduino" / "stub"

# The 1.5 format's fields (arduino.github.io/arduino-cli library-specification)
FIELDS = (
    "name",
    "version",
    "author",
    "maintainer",
    "sentence",
    "paragraph",
    "category",
    "url",
    "architectures",
    "includes",
)
CATEGORIES = {
    "Display",
    "Communication",
    "Signal Input/Output",
    "Sensors",
    "Device Control",
    "Timing",
    "Data Storage",
    "Data Processing",
    "Other",
}


def _load_script():
    spec = importlib.util.spec_from_file_location("arduino_script", ROOT / "scripts" / "arduino.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def assembled(tmp_path_factory):
    out = tmp_path_factory.mktemp("arduino")
    lib, zip_path = _load_script().assemble(out)
    return lib, zip_path


def _properties(lib: Path) -> dict:
    props = {}
    for line in (lib / "library.properties").read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            key, sep, value = line.partition("=")
            assert sep, f"not key=value: {line!r}"
            props[key] = value
    return props


def test_library_properties_carry_every_field_and_the_version(assembled):
    lib, _ = assembled
    props = _properties(lib)
    version = (ROOT / "VERSION").read_text(encoding="utf-8").strip()
    assert set(FIELDS) <= set(props)
    assert props["name"] == "ecompass" and props["version"] == version
    assert props["category"] in CATEGORIES
    for key in ("author", "maintainer", "sentence", "paragraph", "architectures"):
        assert props[key].strip()
    for header in props["includes"].split(","):
        assert (lib / "src" / header.strip()).is_file()


def test_library_json_is_valid_with_the_same_version(assembled):
    lib, _ = assembled
    meta = json.loads((lib / "library.json").read_text(encoding="utf-8"))
    assert meta["name"] == _properties(lib)["name"]
    assert meta["version"] == (ROOT / "VERSION").read_text(encoding="utf-8").strip()
    for key in ("description", "keywords", "frameworks", "platforms"):
        assert meta[key]
    for ex in meta["examples"]:
        for f in ex["files"]:
            assert (lib / ex["base"] / f).is_file()
    # the core's floating-point flags (CMakeLists.txt) for PlatformIO builds
    assert {"-ffp-contract=off", "-fno-math-errno"} <= set(meta["build"]["flags"])


def test_layout_holds_every_core_source_and_header(assembled):
    lib, _ = assembled
    core = {p.name for p in (ROOT / "c" / "src").iterdir() if p.suffix in (".c", ".h")}
    public = {p.name for p in (ROOT / "c" / "include" / "ecompass").glob("*.h")}
    assert core and public
    assert {p.name for p in (lib / "src").iterdir() if p.is_file()} == core | {"ecompass.h"}
    assert {p.name for p in (lib / "src" / "ecompass").iterdir()} == public
    for name in core | public:  # copies, byte for byte
        src = ROOT / "c" / ("src" if name in core else "include/ecompass") / name
        dst = lib / "src" / (name if name in core else f"ecompass/{name}")
        assert dst.read_bytes() == src.read_bytes(), name
    examples = [p for p in (lib / "examples").iterdir() if p.is_dir()]
    assert examples and all((p / f"{p.name}.ino").is_file() for p in examples)
    assert (lib / "LICENSE").read_bytes() == (ROOT / "LICENSE").read_bytes()


def test_umbrella_header_includes_every_public_header_but_compat(assembled):
    lib, _ = assembled
    text = (lib / "src" / "ecompass.h").read_text(encoding="utf-8")
    included = set(re.findall(r'#include "ecompass/(\w+\.h)"', text))
    public = {p.name for p in (ROOT / "c" / "include" / "ecompass").glob("*.h")}
    assert included == public - {"compat.h"}


def test_zip_holds_the_folder_under_its_name(assembled):
    lib, zip_path = assembled
    version = (ROOT / "VERSION").read_text(encoding="utf-8").strip()
    assert zip_path.name == f"ecompass-arduino-{version}.zip"
    files = {p.relative_to(lib).as_posix(): p.read_bytes() for p in lib.rglob("*") if p.is_file()}
    with zipfile.ZipFile(zip_path) as z:
        names = z.namelist()
        assert sorted(names) == sorted(f"ecompass/{n}" for n in files)
        for n in files:
            assert z.read(f"ecompass/{n}") == files[n]


def test_assembling_again_replaces_the_folder(assembled, tmp_path):
    mod = _load_script()
    lib, _ = mod.assemble(tmp_path)
    (lib / "stray.txt").write_text("left over")
    lib2, _ = mod.assemble(tmp_path)
    assert lib2 == lib and not (lib / "stray.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([lib.name, _.name])


# ---- the example sketch on the host --------------------------------------


@pytest.fixture(scope="module")
def sketch(assembled, tmp_path_factory):
    cc, cxx = shutil.which("cc"), shutil.which("c++")
    if not cc or not cxx:
        pytest.skip("no host C and C++ compiler")
    lib, _ = assembled
    work = tmp_path_factory.mktemp("sketch")
    objs = []
    for c in sorted((lib / "src").glob("*.c")):
        o = work / (c.stem + ".o")
        subprocess.run(
            [cc, "-std=gnu11", "-O1", "-I", str(lib / "src"), "-c", str(c), "-o", str(o)],
            check=True,
            timeout=600,
        )
        objs.append(str(o))
    ino = lib / "examples" / "MotionCalOnline" / "MotionCalOnline.ino"
    exe = work / "sketch"
    subprocess.run(
        [
            cxx,
            "-std=gnu++17",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-I",
            str(lib / "src"),
            "-I",
            str(STUB),
            "-x",
            "c++",
            "-include",
            "Arduino.h",
            str(ino),
            str(STUB / "Arduino.cpp"),
            "-x",
            "none",
            *objs,
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
        timeout=600,
    )
    return exe


def _run(exe: Path, stdin: bytes, run_ms: int) -> list:
    out = subprocess.run(
        [str(exe), str(run_ms)], input=stdin, capture_output=True, check=True, timeout=120
    ).stdout
    assert out.endswith(b"\r\n")
    return out.decode("ascii").split("\r\n")[:-1]


# the stand-in read_sensors(): flat, face up, north in NED, B 50 uT, dip 60 deg
STUB_ACCEL_G = (0.0, 0.0, 1.0)
STUB_MAG_UT = (25.0, 0.0, 43.3)


def test_sketch_prints_raw_lines_at_motioncals_scales(sketch):
    lines = _run(sketch, b"", 1000)
    raw = [ln for ln in lines if ln.startswith("Raw:")]
    assert len(raw) == 50  # 50 Hz for one second
    # MotionCal: 8192 counts/g, 16 counts per deg/s, 10 counts/uT (docs/references.md 8)
    want = (
        [round(a * 8192) for a in STUB_ACCEL_G] + [0, 0, 0] + [round(m * 10) for m in STUB_MAG_UT]
    )
    assert all(ln == "Raw:" + ",".join(str(v) for v in want) for ln in raw)
    assert not [ln for ln in lines if ln.startswith("Cal")]
    assert "# heading 0.0 deg, uncalibrated" in lines


def _flat_ned_heading_deg(v, w):
    bc = np.asarray(w, dtype=np.float64) @ (np.asarray(STUB_MAG_UT) - np.asarray(v))
    return math.degrees(math.atan2(-bc[1], bc[0])) % 360.0


def test_sketch_adopts_and_echoes_a_motioncal_packet(sketch):
    v, b = (12.5, -7.25, 3.0), 48.0
    w = [[1.1, 0.05, 0.0], [0.05, 0.9114, 0.0], [0.0, 0.0, 1.0]]  # det 1.00004
    noise = b"\x00\x75\x13hello"  # a stray signature byte and line noise first
    lines = _run(sketch, noise + motioncal.packet(v, b, w), 100)
    want1, want2 = motioncal.expected_echo(v, b, w)
    echoes = [motioncal.parse_echo(ln) for ln in lines if ln.startswith("Cal")]
    assert [e[0] for e in echoes] == ["Cal1", "Cal2"]
    assert motioncal.echo_mismatch("Cal1", echoes[0][1], want1) is None
    assert motioncal.echo_mismatch("Cal2", echoes[1][1], want2) is None
    heading = [ln for ln in lines if ln.startswith("# heading")]
    assert heading and heading[0].endswith("deg, 10-element calibration")
    got = float(heading[0].split()[2])
    assert abs(got - _flat_ned_heading_deg(v, w)) <= 0.06  # printed to 0.1 deg


def test_sketch_refuses_a_corrupt_packet_and_takes_the_next(sketch):
    v, b, w = (1.0, 2.0, 3.0), 50.0, np.eye(3)
    bad = bytearray(motioncal.packet(v, b, w))
    bad[20] ^= 0x01  # CRC no longer matches
    lines = _run(sketch, bytes(bad), 100)
    assert lines.count("# calibration packet refused: CRC mismatch") == 1
    assert not [ln for ln in lines if ln.startswith("Cal")]
    assert [ln for ln in lines if ln.startswith("# heading")][0].endswith("uncalibrated")
    lines = _run(sketch, bytes(bad) + motioncal.packet(v, b, w), 100)
    assert lines.count("# calibration packet refused: CRC mismatch") == 1
    echoes = [motioncal.parse_echo(ln) for ln in lines if ln.startswith("Cal")]
    assert [e[0] for e in echoes] == ["Cal1", "Cal2"]
    assert (
        motioncal.echo_mismatch("Cal1", echoes[0][1], motioncal.expected_echo(v, b, w)[0]) is None
    )
    assert [ln for ln in lines if ln.startswith("# heading")][0].endswith("4-element calibration")


def test_sketch_refuses_a_calibration_the_engine_could_not_accept(sketch):
    # a valid packet whose W^-1 has det 8: no calibration of the engine's bounds
    lines = _run(sketch, motioncal.packet((0.0, 0.0, 0.0), 50.0, 2.0 * np.eye(3)), 100)
    refused = [ln for ln in lines if ln.startswith("# calibration packet refused: ")]
    assert refused == ["# calibration packet refused: outside the engine's bounds (docs/online.md)"]
    assert not [ln for ln in lines if ln.startswith("Cal")]
