"""The packages a user installs: the sdist that `python -m build` writes,
its metadata and its licence."""

import re
import shutil
import subprocess
import sys
import sysconfig
import tarfile
from email.parser import Parser
from pathlib import Path

import pytest

try:
    from tomllib import loads as tomllib_loads
except ImportError:  # Python 3.10
    from tomli import loads as tomllib_loads

ROOT = Path(__file__).resolve().parents[2]
VERSION = (ROOT / "VERSION").read_text().strip()
#: Bounds a build that hangs (a stalled index, a stuck compiler), not its
#: usual time: the sdist builds in seconds.
BUILD_TIMEOUT_S = 600


#: What a clean checkout lacks: setuptools lists an existing
#: src/ecompass.egg-info/SOURCES.txt in the sdist whatever MANIFEST.in says,
#: so the sdist is built from a copy without these.
NOT_COPIED = shutil.ignore_patterns(
    ".git",
    ".venv",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    "*.py[cod]",
    ".pytest_cache",
    ".hypothesis",
)


@pytest.fixture(scope="module")
def sdist(tmp_path_factory):
    tree = tmp_path_factory.mktemp("tree") / "ecompass"
    shutil.copytree(ROOT, tree, ignore=NOT_COPIED, symlinks=True)
    out = tmp_path_factory.mktemp("dist")
    done = subprocess.run(
        [sys.executable, "-m", "build", "--sdist", "--outdir", str(out), str(tree)],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    tarballs = list(out.glob("ecompass-*.tar.gz"))
    assert [t.name for t in tarballs] == [f"ecompass-{VERSION}.tar.gz"]
    return tarballs[0]


def _members(tarball):
    """{path inside the package directory: bytes} of the regular files."""
    prefix = f"ecompass-{VERSION}/"
    with tarfile.open(tarball) as tar:
        out = {}
        for m in tar.getmembers():
            assert m.name.startswith(prefix) or m.name == prefix.rstrip("/"), m.name
            if m.isfile():
                out[m.name[len(prefix) :]] = tar.extractfile(m).read()
        return out


def test_the_licence_is_mit_by_the_ecompass_authors():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n")
    assert "Copyright (c) " in text and "the ecompass authors" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS"' in text


def test_the_sdist_carries_the_licence_and_the_project_metadata(sdist):
    files = _members(sdist)
    assert files["LICENSE"] == (ROOT / "LICENSE").read_bytes()
    meta = Parser().parsestr(files["PKG-INFO"].decode())
    assert meta["Name"] == "ecompass" and meta["Version"] == VERSION
    assert meta["License-Expression"] == "MIT"
    assert meta.get_all("License-File") == ["LICENSE"]
    # no project URL until the public repository's address is known: a
    # guessed one would send users to somebody else's page
    assert meta.get_all("Project-URL") is None
    # NumPy, and tomli where the standard library lacks tomllib (3.10).
    core = sorted(d for d in meta.get_all("Requires-Dist") if "extra ==" not in d)
    assert core == ["numpy>=1.22", 'tomli>=2.0; python_version < "3.11"'], core
    assert meta["Requires-Python"] == ">=3.10"
    classifiers = meta.get_all("Classifier")
    assert "Programming Language :: C" in classifiers
    assert "Typing :: Typed" in classifiers
    # The licence is stated once, as the SPDX expression: a licence
    # classifier beside it is refused by current setuptools and PyPI.
    assert not [c for c in classifiers if c.startswith("License ::")]
    supported = sorted(
        (
            c.rsplit(" ", 1)[1]
            for c in classifiers
            if c.startswith("Programming Language :: Python :: 3.") and c.count("::") == 2
        ),
        key=lambda v: tuple(map(int, v.split("."))),
    )
    lowest = meta["Requires-Python"].removeprefix(">=")
    assert supported and supported[0] == lowest, (supported, meta["Requires-Python"])


#: Not in the sdist: the CI entry point and git's own file.
REPO_ONLY = {".ci/run", ".gitignore"}
#: Written by setuptools into every sdist.
GENERATED = {"PKG-INFO", "setup.cfg"}


def _git(*args):
    return subprocess.run(
        ["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True
    ).stdout.splitlines()


def test_the_sdist_holds_every_tracked_file_and_nothing_ignored(sdist):
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the tracked files are unknown")
    files = set(_members(sdist))
    tracked = set(_git("ls-files")) - REPO_ONLY
    assert not tracked - files, f"missing from the sdist: {sorted(tracked - files)[:20]}"
    shipped = files - GENERATED - {f for f in files if f.startswith("src/ecompass.egg-info/")}
    # A file present in the work tree but not tracked ships only if git
    # would offer to add it (a new file not yet committed), never a build
    # product or a cache that .gitignore names.
    untracked = set(_git("ls-files", "--others", "--exclude-standard"))
    extra = shipped - tracked - untracked
    assert not extra, f"in the sdist but ignored by git: {sorted(extra)[:20]}"


@pytest.fixture(scope="module")
def installed(sdist, tmp_path_factory):
    """A fresh venv with the sdist installed by pip (its extension built from
    the sdist's sources alone): its bin directory."""
    venv = tmp_path_factory.mktemp("venv") / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=BUILD_TIMEOUT_S)
    done = subprocess.run(
        [
            str(venv / "bin" / "python"),
            "-m",
            "pip",
            "install",
            "-q",
            "--disable-pip-version-check",
            "--no-input",
            str(sdist),
        ],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
        cwd=venv,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return venv / "bin"


def _clean_env():
    import os

    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}


#: The compiler pip builds the extension with (sysconfig's CC).
SYSCONFIG_CC = (sysconfig.get_config_var("CC") or "cc").split()[0]


@pytest.mark.needs_cc(SYSCONFIG_CC)
def test_the_installed_sdist_imports_and_runs(installed, tmp_path):
    env = _clean_env()
    probe = (
        "import importlib.metadata as m, ecompass, ecompass._core; "
        "print(ecompass.__file__); print(ecompass.__version__); "
        "print(*sorted(str(f) for f in m.distribution('ecompass').files), sep='\\n')"
    )
    out = subprocess.run(
        [str(installed / "python"), "-c", probe],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
        env=env,
        timeout=120,
    ).stdout.splitlines()
    package_file, version, files = out[0], out[1], out[2:]
    # The package imported is the one installed into the venv, not the tree.
    assert Path(package_file).resolve().is_relative_to(installed.parent.resolve())
    assert version == VERSION
    assert f"ecompass-{VERSION}.dist-info/licenses/LICENSE" in files
    # What `validate --target m4f` builds from: the core's sources and headers.
    target = {
        f.removeprefix("ecompass/_target/") for f in files if f.startswith("ecompass/_target/")
    }
    for pattern in ("c/src/*.c", "c/src/*.h", "c/include/ecompass/*.h"):
        tree = {str(p.relative_to(ROOT)) for p in ROOT.glob(pattern)}
        assert tree and tree <= target, sorted(tree - target)

    cli = str(installed / "ecompass")
    assert (
        subprocess.run(
            [cli, "--version"], capture_output=True, text=True, check=True, env=env, timeout=120
        ).stdout.strip()
        == f"ecompass {VERSION}"
    )
    # Noise-free readings of given orientations, then the eCompass on them:
    # it returns the orientations written here (float32 rounding only).
    angles_deg = [(0.0, 0.0, 10.0), (20.0, -30.0, 123.0), (-45.0, 60.0, 250.0), (170.0, 5.0, 340.0)]
    (tmp_path / "angles.csv").write_text(
        "roll_deg,pitch_deg,yaw_deg\n" + "".join(f"{r},{p},{y}\n" for r, p, y in angles_deg)
    )
    subprocess.run(
        [cli, "simulate", "--frame", "ned", "--angles", "angles.csv", "-o", "sim.csv"],
        check=True,
        cwd=tmp_path,
        env=env,
        timeout=120,
    )
    rows = subprocess.run(
        [cli, "heading", "--frame", "ned", "sim.csv"],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
        env=env,
        timeout=120,
    ).stdout.splitlines()
    header = rows[0].split(",")
    assert len(rows) == 1 + len(angles_deg)
    for line, truth in zip(rows[1:], angles_deg, strict=True):
        got = dict(zip(header, line.split(","), strict=True))
        assert got["status"] == "ok"
        for name, want in zip(("roll_deg", "pitch_deg", "yaw_deg"), truth, strict=True):
            err = (float(got[name]) - want + 180.0) % 360.0 - 180.0
            assert abs(err) < 1e-3, (name, want, got[name])


def _readme_install_hints():
    """{extra: the install command README.md's Install section gives for it},
    code marks dropped."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("\n## Install\n") :]
    section = section[: section.index("\n## ", 1)]
    hints = {}
    for item in re.findall(r"^- `(\w+)`: (.*?)(?=^- |\Z)", section, re.M | re.S):
        extra, body = item
        found = re.findall(
            r"`(pip install '[^`]*')` \(from a clone: `(pip install '[^`]*')`\)",
            " ".join(body.split()),
        )
        assert len(found) == 1, (extra, body)
        hints[extra] = f"{found[0][0]} (from a clone: {found[0][1]})"
    return hints


def test_the_readme_names_every_extra_a_user_installs():
    meta = tomllib_loads((ROOT / "pyproject.toml").read_text())
    user_extras = set(meta["project"]["optional-dependencies"]) - {"test", "bench", "dist", "lint"}
    hints = _readme_install_hints()
    assert set(hints) == user_extras == {"live", "geo", "report", "view"}
    for extra, hint in hints.items():
        assert hint == f"pip install 'ecompass[{extra}]' (from a clone: pip install '.[{extra}]')"


def _without(module, tmp_path):
    """An environment in which importing ``module`` fails, as when its extra
    is not installed."""
    import os

    fake = tmp_path / "without"
    (fake / module).mkdir(parents=True)
    (fake / module / "__init__.py").write_text(f"raise ImportError('no {module} here')\n")
    return dict(os.environ, PYTHONPATH=str(fake) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def _one_line_error(done):
    assert done.returncode == 2, (done.returncode, done.stderr)
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ecompass: error: "), done.stderr
    return lines[0]


ECOMPASS = [sys.executable, "-m", "ecompass"]
SUITE = """[[scenario]]
name = "one"
frame = "ned"
n = 50
"""


@pytest.mark.parametrize(
    "extra,module,args",
    [
        ("live", "serial", ["calibrate", "--live", "--serial", "/dev/ttyUSB9"]),
        ("geo", "pygeomag", ["simulate", "--frame", "ned", "--n", "1", "--location", "45,7"]),
        ("report", "matplotlib", ["validate", "--suite", "suite.toml", "--report", "r.html"]),
        ("view", "plotly", ["calibrate", "suite.toml", "--report", "r.html"]),
        ("view", "plotly", ["view", "suite.toml", "-o", "r.html"]),
    ],
)
def test_a_missing_extra_is_one_line_with_the_readme_install_command(extra, module, args, tmp_path):
    (tmp_path / "suite.toml").write_text(SUITE)
    done = subprocess.run(
        ECOMPASS + args,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=_without(module, tmp_path),
        timeout=300,
    )
    line = _one_line_error(done)
    assert line.endswith(_readme_install_hints()[extra]), line
    assert not (tmp_path / "r.html").exists()


@pytest.mark.parametrize(
    "extra,command", [("live", "heading"), ("live", "calibrate"), ("geo", "simulate")]
)
def test_the_help_names_an_extra_with_the_readme_install_command(extra, command):
    done = subprocess.run(
        ECOMPASS + [command, "--help"], capture_output=True, text=True, check=True, timeout=120
    )
    assert _readme_install_hints()[extra] in " ".join(done.stdout.split())


def test_a_module_left_in_an_old_build_directory_is_not_installed(tmp_path):
    # setuptools copies src/ecompass into build_lib and installs what is
    # there: a module removed from the tree since an earlier build must go.
    lib = tmp_path / "lib"
    (lib / "ecompass").mkdir(parents=True)
    (lib / "ecompass" / "removed_module.py").write_text("STALE = True\n")
    (lib / "ecompass" / "_core.abi3.so").write_bytes(b"")  # an extension stays
    # egg_info into tmp_path: the source tree is left as it was
    subprocess.run(
        [
            sys.executable,
            "setup.py",
            "-q",
            "egg_info",
            "--egg-base",
            str(tmp_path),
            "build_py",
            "--build-lib",
            str(lib),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=300,
    )
    built = {p.name for p in (lib / "ecompass").iterdir()}
    assert "removed_module.py" not in built
    assert {"__init__.py", "cli.py", "_core.pyi", "_core.abi3.so"} <= built
