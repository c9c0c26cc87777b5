"""The package the tests run is an installed one: imported from the
interpreter's site-packages, never the tree's src/, with exactly one
extension, of the ABI setup.py builds for this interpreter. In make test's
wheel venvs (scripts/wheels.py sets ECOMPASS_WHEEL_VENV=1) no C compiler is
reachable: not on PATH, not as sysconfig's CC."""

import os
import re
import shutil
import sys
import sysconfig
from pathlib import Path

import pytest

import ecompass
from ecompass import _core

ROOT = Path(__file__).resolve().parents[2]
WHEEL_VENV = os.environ.get("ECOMPASS_WHEEL_VENV") == "1"

#: File names that are C compilers (cc, gcc-12, x86_64-linux-gnu-gcc,
#: arm-none-eabi-gcc, clang-16, ...).
COMPILER = re.compile(
    r"(cc|c89|c99|gcc|clang|tcc|icx|c\+\+|g\+\+|clang\+\+|[\w.+-]*-(gcc|cc|clang))(-?[\d.]+)?"
)


def test_ecompass_is_imported_from_site_packages_not_the_source_tree():
    package = Path(ecompass.__file__).resolve().parent
    src = (ROOT / "src").resolve()
    assert src not in package.parents, f"ecompass imported from the tree: {package}"
    site = {Path(sysconfig.get_paths()[k]).resolve() for k in ("purelib", "platlib")}
    assert package.parent in site, f"{package} is not in {sorted(map(str, site))}"
    assert Path(_core.__file__).resolve().parent == package


def test_the_package_holds_one_extension_of_this_interpreters_abi():
    package = Path(ecompass.__file__).resolve().parent
    found = sorted(p.name for p in package.glob("_core.*") if p.suffix in (".so", ".pyd"))
    assert found == [Path(_core.__file__).name]
    limited = sys.version_info >= (3, 11) and not sysconfig.get_config_var("Py_GIL_DISABLED")
    if sys.platform == "win32":
        # the stable-ABI extension is _core.pyd; a version-specific one _core.cp31X-win_amd64.pyd
        assert (found[0] == "_core.pyd") == limited
    else:
        assert found[0].endswith(".abi3.so") == limited, found[0]


@pytest.mark.skipif(not WHEEL_VENV, reason="make test's wheel venvs only (ECOMPASS_WHEEL_VENV=1)")
def test_no_c_compiler_is_reachable_in_the_wheel_venv():
    on_path = sorted(
        f"{d}/{name}"
        for d in os.environ.get("PATH", "").split(os.pathsep)
        if d
        for name in (os.listdir(d) if os.path.isdir(d) else ())
        if COMPILER.fullmatch(name)
    )
    assert on_path == []
    cc = (sysconfig.get_config_var("CC") or "").split()
    assert not cc or shutil.which(cc[0]) is None, f"sysconfig's CC {cc[0]} is reachable"
    for var in ("CC", "CXX", "LDSHARED"):
        assert var not in os.environ, f"{var} is set"


@pytest.mark.skipif(
    not (WHEEL_VENV and sys.platform.startswith("linux")),
    reason="make test's wheel venvs on Linux only (ECOMPASS_WHEEL_VENV=1)",
)
def test_the_installed_wheel_is_a_repaired_manylinux_wheel_of_this_abi():
    from importlib.metadata import distribution

    wheel = distribution("ecompass").read_text("WHEEL") or ""
    tags = [line.split(":", 1)[1].strip() for line in wheel.splitlines() if line.startswith("Tag:")]
    assert tags, f"no Tag lines in WHEEL:\n{wheel}"
    limited = sys.version_info >= (3, 11) and not sysconfig.get_config_var("Py_GIL_DISABLED")
    abi = "cp311-abi3" if limited else f"cp3{sys.version_info.minor}-cp3{sys.version_info.minor}"
    for tag in tags:
        interpreter, abi_tag, platform = tag.split("-")
        assert f"{interpreter}-{abi_tag}" == abi, tag
        # auditwheel's repair: a manylinux platform, never the bare linux_x86_64
        assert re.fullmatch(r"(manylinux_\d+_\d+|manylinux2014|manylinux\d*)_x86_64", platform), tag
