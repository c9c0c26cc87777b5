"""One version: VERSION is what the installed package, the CLI and CMake's
project (read by CMakeLists.txt) report."""

import re
import subprocess
import sys
from pathlib import Path

import ecompass

ROOT = Path(__file__).resolve().parents[2]


def test_one_version_everywhere(tmp_path):
    version = (ROOT / "VERSION").read_text().strip()
    assert re.fullmatch(r"\d+\.\d+\.\d+", version)
    assert ecompass.__version__ == version
    out = subprocess.run(
        [sys.executable, "-m", "ecompass", "--version"], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == f"ecompass {version}"
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    assert meta["tool"]["setuptools"]["dynamic"]["version"] == {"file": "VERSION"}
    cml = (ROOT / "CMakeLists.txt").read_text()
    assert "project(ecompass VERSION ${ECOMPASS_VERSION}" in cml
    assert "file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION ECOMPASS_VERSION" in cml
