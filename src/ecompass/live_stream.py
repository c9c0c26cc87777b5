"""What the streaming commands (live_heading, live_calibrate, live_hal)
share: the line parser that reads a streamed log with the command's log
options (docs/logs.md), as the whole-file commands read one."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from ecompass import logs
from ecompass.sources import LineParser


def command_parser(
    args: argparse.Namespace,
    source_name: str,
    need: Sequence[str],
    optional: Sequence[str] = (),
    on_line: Callable[[str], bool] | None = None,
) -> LineParser:
    """A LineParser for ``source_name`` taking the command's --columns,
    units, counts and HAL options from ``args``."""
    return LineParser(
        source_name,
        need=need,
        optional=optional,
        on_line=on_line,
        options=logs.command_options(args),
    )
