"""``heading`` on a stream, one output row per input row, written and
flushed as the input arrives (docs/live.md)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TextIO

import numpy as np

from ecompass import logs
from ecompass.accelcal import AccelCalibration
from ecompass.calibration import Calibration
from ecompass.live_stream import command_parser
from ecompass.sources import LineParser, Sample, open_source
from ecompass.text import printable


def stream_heading(
    args: argparse.Namespace,
    declination_deg: float | None = None,
    status_names: Sequence[str] | None = None,
) -> int:
    """heading, one output row per input row, flushed as it arrives;
    status_names labels the solver's statuses (default STATUS_NAMES)."""
    from ecompass.accelcal import as_accel_calibration
    from ecompass.calibration import as_calibration

    cal = as_calibration(args.calibration)
    acal = as_accel_calibration(args.accel_calibration) if args.accel_calibration else None
    source = open_source(args.input, getattr(args, "serial", None), getattr(args, "baud", 115200))
    parser = command_parser(args, source.name, ("accel", "mag"))
    parser.strict = args.serial is None  # a file or pipe keeps the file contract (docs/cli.md)
    names = ["roll_deg", "pitch_deg", "yaw_deg", "heading_deg", "inclination_deg", "field_ut"]
    out = sys.stdout
    started = False
    try:
        for chunk in source.chunks():
            started = _heading_rows(
                out,
                parser.feed(chunk),
                parser,
                names,
                started,
                cal,
                acal,
                args.frame,
                declination_deg,
                status_names,
            )
        started = _heading_rows(
            out,
            parser.finish(),
            parser,
            names,
            started,
            cal,
            acal,
            args.frame,
            declination_deg,
            status_names,
        )
    except BrokenPipeError:  # the reader has what it wanted; a bad row already read still counts
        parser._raise_deferred()
        raise
    finally:
        source.close()
    parser.check_decided(source.name)
    if not started:  # no row: the header alone, as from the whole file
        out.write(",".join(_heading_header(parser, names, declination_deg)) + "\n")
        out.flush()
    if parser.n_malformed or parser.n_skipped:
        print(printable(f"ecompass: {source.name}: {parser.counts()}"), file=sys.stderr)
    return 0


def _heading_header(
    parser: LineParser, names: list[str], declination_deg: float | None
) -> list[str]:
    """heading's output columns: the time as named, the angles, the true
    heading with a declination, the status."""
    from ecompass.csvio import csv_field

    return (
        ([csv_field(parser.time_name)] if parser.time_name else [])
        + names
        + (["true_heading_deg"] if declination_deg is not None else [])
        + ["status"]
    )


def _heading_rows(
    out: TextIO,
    samples: list[Sample],
    parser: LineParser,
    names: list[str],
    started: bool,
    cal: Calibration | None,
    acal: AccelCalibration | None,
    frame: str,
    declination_deg: float | None,
    status_names: Sequence[str] | None = None,
) -> bool:
    """The rows of the samples that arrived together, solved in one call."""
    from ecompass.compass import STATUS_NAMES, attitude
    from ecompass.csvio import FLOAT32_FMT

    if not samples:
        return started
    status_names = status_names or STATUS_NAMES
    att = attitude(
        frame,
        np.array([s.accel for s in samples]),
        np.array([s.mag for s in samples]),
        calibration=cal,
        declination_deg=declination_deg,
        accel_calibration=acal,
    )
    cols = names + (["true_heading_deg"] if att.true_heading_deg is not None else [])
    if not started:
        out.write(",".join(_heading_header(parser, names, declination_deg)) + "\n")
    values = [np.asarray(getattr(att, n)).reshape(-1).tolist() for n in cols]
    names_ = np.asarray(status_names, dtype=object)[np.asarray(att.status).reshape(-1)]
    status = logs.heading_status(names_, np.array([s.saturated for s in samples])).tolist()
    lines = []
    for i, s in enumerate(samples):
        # a log with a time column gives every row its time text
        time_cell = [s.time_text] if parser.time_name and s.time_text is not None else []
        row = time_cell + [FLOAT32_FMT % v[i] for v in values]
        lines.append(",".join(row + [status[i]]) + "\n")
    out.write("".join(lines))
    out.flush()
    return True
