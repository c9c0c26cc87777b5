import pathlib
import shutil
import signal
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
ROOT = HERE.parent.parent
VECTORS = ROOT / "tests" / "vectors"


def _children_get_default_signals():
    """The tests signal the commands they start as a terminal or a service
    manager would: every such signal must reach the child with its default
    disposition. A runner started with one ignored (a background job of a
    script ignores SIGINT and SIGQUIT) would pass that on through exec, and
    Ctrl-C would then do nothing to the child. A handler that does nothing
    keeps the runner itself ignoring the signal; exec resets it to the
    default in each child."""
    for name in ("SIGINT", "SIGQUIT", "SIGTERM", "SIGHUP", "SIGUSR1", "SIGUSR2", "SIGALRM"):
        sig = getattr(signal, name, None)
        if sig is not None and signal.getsignal(sig) == signal.SIG_IGN:
            signal.signal(sig, lambda signum, frame: None)


_children_get_default_signals()


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "needs_cc(*compilers): the test runs a C compiler (default cc); skipped, naming it, "
        "where one is not on PATH, as in make test's wheel venvs (scripts/wheels.py), so make "
        "test runs these in .venv with -m needs_cc",
    )
    config.addinivalue_line(
        "markers",
        "browser: the test drives headless chromium through playwright (tests/python/"
        "browser.py); skipped, naming what is missing, without playwright or chromium",
    )


def pytest_collection_modifyitems(config, items):
    for item in items:
        mark = item.get_closest_marker("needs_cc")
        if mark is None:
            continue
        missing = [cc for cc in (mark.args or ("cc",)) if shutil.which(cc) is None]
        if missing:
            item.add_marker(
                pytest.mark.skip(reason=f"needs the C compiler {', '.join(missing)}, not on PATH")
            )


@pytest.fixture
def vectors_dir():
    return VECTORS
