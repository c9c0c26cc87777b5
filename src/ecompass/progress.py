"""A progress bar on standard error for runs longer than a second.

Silent when stderr is not a terminal, so logs and CI output stay clean.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Callable as ``progress(done, total)``; draws after the first second."""

    def __init__(
        self,
        label: str,
        stream: TextIO | None = None,
        delay_s: float = 1.0,
        enabled: bool | None = None,
    ):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.start_s = time.monotonic()
        self.delay_s = delay_s
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or time.monotonic() - self.start_s < self.delay_s:
            return
        frac = done / total if total else 1.0
        width = 30
        bar = "#" * int(round(frac * width))
        self.stream.write(f"\r{self.label} [{bar:<{width}}] {done}/{total}")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False
