"""argparse value types shared by the CLI's modules (cli.py, cli_sensors.py):
each refuses in one line naming what it expected; NaN is never a value."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

from ecompass.csvio import ascii_number
from ecompass.errors import InputError


def floats(text: str, count: int, option: str) -> list[float]:
    """``count`` comma-separated finite numbers of an option's text."""
    parts = [p for p in text.replace(" ", "").split(",")]
    try:
        values = [float(p) if ascii_number(p) else float("") for p in parts]
    except ValueError:
        raise InputError(
            f"{option}: expected {count} comma-separated numbers, got {text!r}"
        ) from None
    if len(values) != count:
        raise InputError(f"{option}: expected {count} comma-separated numbers, got {len(values)}")
    if not all(map(math.isfinite, values)):
        raise InputError(f"{option}: numbers must be finite, got {text!r}")
    return values


def number_list(count: int) -> Callable[[str], list[float]]:
    """argparse type: ``count`` comma-separated finite numbers."""

    def parse(text: str) -> list[float]:
        try:
            return floats(text, count, "value")
        except InputError:
            raise argparse.ArgumentTypeError(
                f"expected {count} comma-separated finite numbers, got {text!r}"
            ) from None

    parse.__name__ = f"{count} numbers"
    return parse


def integer(lo: int, hi: int) -> Callable[[str], int]:
    """argparse type: an integer in [lo, hi] (the C core takes fixed-width
    integers: out of range would wrap)."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip(), 10) if ascii_number(text) else None
        except ValueError:
            value = None
        if value is None or not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer in [{lo}, {hi}], got {text!r}")
        return value

    parse.__name__ = "integer"
    return parse


def number(lo: float, hi: float, lo_open: bool = False, what: str = "") -> Callable[[str], float]:
    """argparse type: a number in [lo, hi], or (lo, hi] with ``lo_open``;
    NaN never, infinity only where hi is. ``what`` replaces the range in
    the message."""

    def parse(text: str) -> float:
        try:
            value = float(text) if ascii_number(text) else math.nan
        except ValueError:
            value = math.nan
        above = value > lo if lo_open else value >= lo
        if not (above and value <= hi) or (math.isinf(value) and not math.isinf(hi)):
            need = what or f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"expected {need}, got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


#: argparse type: a finite number > 0 (a scale of 0 is no default).
positive = number(0.0, sys.float_info.max, lo_open=True, what="a finite number > 0")
#: argparse type: a finite number >= 0.
nonneg = number(0.0, sys.float_info.max, what="a finite number >= 0")


#: argparse type of the live commands' --timeout-s: a wait of up to a day.
wait_seconds = number(0.0, 86400.0, lo_open=True)
