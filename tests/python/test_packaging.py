"""The packages a user installs: the sdist that `python -m build` writes,
its metadata and its licence."""
import subprocess
import sys
import tarfile
from email.parser import Parser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
VERSION = (ROOT / "VERSION").read_text().strip()
#: Bounds a build that hangs (a stalled index, a stuck compiler), not its
#: usual time: the sdist builds in seconds.
BUILD_TIMEOUT_S = 600


@pytest.fixture(scope="module")
def sdist(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    done = subprocess.run([sys.executable, "-m", "build", "--sdist", "--outdir", str(out), str(ROOT)],
                          capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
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
                out[m.name[len(prefix):]] = tar.extractfile(m).read()
        return out


def test_the_licence_is_mit_by_the_ecompass_authors():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n")
    assert "Copyright (c) " in text and "the ecompass authors" in text
    assert "THE SOFTWARE IS PROVIDED \"AS IS\"" in text


def test_the_sdist_carries_the_licence_and_the_project_metadata(sdist):
    files = _members(sdist)
    assert files["LICENSE"] == (ROOT / "LICENSE").read_bytes()
    meta = Parser().parsestr(files["PKG-INFO"].decode())
    assert meta["Name"] == "ecompass" and meta["Version"] == VERSION
    assert meta["License-Expression"] == "MIT"
    assert meta.get_all("License-File") == ["LICENSE"]
    urls = dict(u.split(", ", 1) for u in meta.get_all("Project-URL"))
    assert {"Homepage", "Documentation", "Source", "Issues"} <= set(urls)
    assert all(u.startswith("https://") for u in urls.values())
    classifiers = meta.get_all("Classifier")
    assert "Programming Language :: C" in classifiers
    assert "Typing :: Typed" in classifiers
    # The licence is stated once, as the SPDX expression: a licence
    # classifier beside it is refused by current setuptools and PyPI.
    assert not [c for c in classifiers if c.startswith("License ::")]
    supported = sorted((c.rsplit(" ", 1)[1] for c in classifiers
                       if c.startswith("Programming Language :: Python :: 3.")
                       and c.count("::") == 2), key=lambda v: tuple(map(int, v.split("."))))
    lowest = meta["Requires-Python"].removeprefix(">=")
    assert supported and supported[0] == lowest, (supported, meta["Requires-Python"])
