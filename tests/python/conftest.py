import pathlib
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


@pytest.fixture
def vectors_dir():
    return VECTORS
