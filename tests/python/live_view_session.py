"""A live session for the view's tests: ``calibrate --live --serial
--view`` on a pseudo-terminal whose other side is the simulated board
(live_board.py, a calibration dance); the URL is read from stderr."""

import os
import queue
import subprocess
import sys
import threading
import time
import tty
from pathlib import Path

HERE = Path(__file__).resolve().parent
ECOMPASS = [sys.executable, "-m", "ecompass"]
#: Bound on any one wait (load 6); the waits are for conditions.
WAIT_S = 120.0


class ViewSession:
    """``calibrate --live --view`` on a pty whose other side is the board;
    the board starts when ``go()`` is called."""

    def __init__(self, tmp_path, n, rate, extra=()):
        master, slave = os.openpty()
        tty.setraw(slave)
        name = os.ttyname(slave)
        self.out = tmp_path / "cal.json"
        self.proc = subprocess.Popen(
            ECOMPASS
            + ["calibrate", "--live", "--serial", name, "--view", "-o", str(self.out), *extra],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.board = subprocess.Popen(
            [
                sys.executable,
                str(HERE / "live_board.py"),
                str(master),
                str(n),
                "--rate",
                str(rate),
                "--motion",
                "dance",
                "--wait-go",
                "--linger",
                "1",
            ],
            pass_fds=[master],
            stdin=subprocess.PIPE,
            text=True,
        )
        os.close(master)
        self.stderr: list[str] = []
        self._lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read_stderr, daemon=True).start()
        self.url = self._wait_url()  # printed once the port is open
        os.close(slave)

    def _read_stderr(self):
        for line in self.proc.stderr:
            self.stderr.append(line)
            self._lines.put(line)
        self._lines.put(None)

    def _wait_url(self):
        end = time.monotonic() + WAIT_S
        while time.monotonic() < end:
            try:
                line = self._lines.get(timeout=1.0)
            except queue.Empty:
                continue
            assert line is not None, "".join(self.stderr)
            if line.startswith("ecompass: view: "):
                return line.split()[2]
        raise AssertionError("no URL on stderr: " + "".join(self.stderr))

    def go(self):
        self.board.stdin.write("go\n")
        self.board.stdin.close()

    def finish(self):
        out, _ = self.proc.communicate(timeout=WAIT_S)
        self.board.wait(timeout=WAIT_S)
        return self.proc.returncode, out

    def kill(self):
        for p in (self.proc, self.board):
            if p.poll() is None:
                p.kill()
                p.wait()
