"""The 3-D calibration pages the commands write (ecompass.view_state,
ecompass.view_page): the state of a log under a command's options and its
calibration (view's page), calibrate --report's page of its fit, and
validate --report's page of each calibration scenario."""

from __future__ import annotations

import argparse
import os
from typing import Any, TextIO

from ecompass.errors import InputError


def _expected(reference: Any) -> dict[str, Any] | None:
    if reference is None:
        return None
    from ecompass.geomag import MODEL

    return {
        "field_ut": reference.field_ut,
        "inclination_deg": reference.inclination_deg,
        "model": f"{MODEL} ({reference.decimal_year:.3f})",
    }


def state_of_fit(
    args: argparse.Namespace,
    log: Any,
    calibration: Any,
    reference: Any,
    given: str | None = None,
) -> dict[str, Any]:
    """The view state of a log read under args (view's or calibrate's
    options) and its calibration: the fit of these samples, or the file
    ``given``."""
    from ecompass.view_state import build_view_state

    common: dict[str, Any] = dict(
        source="<stdin>" if args.input == "-" else args.input,
        expected=_expected(reference),
        static_window=args.static_window,
        time_s=log.time_s,
        calibration=calibration,
        fitted=given is None,
    )
    if given is not None:
        from ecompass.calibration import read_json_object

        values = read_json_object(given)
        common["calibration_source"] = given
        common["file_values"] = {
            k: values[k]
            for k in ("model", "field_ut", "fitted_field_ut", "accepted", "reasons")
            if k in values
        }
    if args.sensor == "accel":
        if given is None:
            common["calibration_source"] = "fitted here (calibrate --sensor accel)"
        state = build_view_state(log.accel, sensor="accel", **common)
    else:
        if given is None:
            common["calibration_source"] = "fitted here (calibrate's fit)"
        state = build_view_state(
            log.mag, accel=_accel_of(args, log), saturated=log.saturated, **common
        )
    if not state["counts"]["kept"]:
        raise InputError(f"{state['source']}: no usable samples (non-finite, saturated or moving)")
    return state


def _accel_of(args: argparse.Namespace, log: Any) -> Any:
    """The accelerometer rows the aided fit sees: --accel-calibration applied."""
    if log.accel is None or args.no_aided:
        return None
    if args.accel_calibration is not None:
        return args.accel_calibration.apply(log.accel)
    return log.accel


def check_report(args: argparse.Namespace) -> None:
    """calibrate --report, refused before anything is read: without plotly,
    beside --live (the live page is --view's), to standard output, or
    to the same file as -o."""
    from ecompass.view_page import plotly_js

    if args.live:
        raise InputError("--report: not with --live (the live session's page is --view)")
    if args.report in ("", "-"):
        raise InputError("--report: give a file name (the page is not written to stdout)")
    if args.output is not None and os.path.abspath(args.output) == os.path.abspath(args.report):
        raise InputError("--report: the same file as -o")
    plotly_js()
    from ecompass.csvio import check_output

    check_output(args.report)  # a missing folder or an unwritable file: now, not after the fit


def write_report(args: argparse.Namespace, log: Any, result: Any, reference: Any) -> None:
    """calibrate --report: the page of this fit, written atomically to
    args.report (after the calibration itself)."""
    from ecompass.csvio import write_output
    from ecompass.view_page import render_page

    page = render_page(state_of_fit(args, log, result, reference))

    def write(out: TextIO) -> None:
        out.write(page)

    write_output(args.report, write)


def scenario_pages(rep: Any, report: str) -> dict[str, str]:
    """validate --report: the 3-D page of each calibration scenario, written
    beside the report as REPORT-STEM.view-NN-NAME.html; {scenario name: the
    page's file name, relative to the report}. None are written when the
    report is no regular file (standard output, a device)."""
    import re

    from ecompass.csvio import write_output
    from ecompass.magcal import CalibrationResult
    from ecompass.view_page import render_page
    from ecompass.view_state import build_view_state

    if report == "-" or (os.path.exists(report) and not os.path.isfile(report)):
        return {}
    folder, base = os.path.split(report)
    stem = os.path.splitext(base)[0] or "report"
    pages: dict[str, str] = {}
    results = [r for r in rep.results if r.kind == "calibration" and r.view is not None]
    for k, r in enumerate(results, 1):
        out = r.view["calibration"]
        fitted = isinstance(out, CalibrationResult)
        cal = out if fitted else _algorithm_calibration(out)
        state = build_view_state(
            r.view["mag_ut"],
            calibration=cal,
            fitted=fitted,
            accel=r.view["accel_g"],
            source=f"validate scenario {r.name}",
            calibration_source=rep.algorithms.get("calibration"),
            file_values=None if fitted or cal is None else _values_of(out),
        )
        name = f"{stem}.view-{k:02d}-{re.sub(r'[^A-Za-z0-9._-]+', '-', r.name)[:60]}.html"
        page = render_page(state)

        def write(f: TextIO, text: str = page) -> None:
            f.write(text)

        write_output(os.path.join(folder, name), write)
        pages[r.name] = name
    return pages


def _algorithm_calibration(out: Any) -> Any:
    """Another algorithm's result as a Calibration, or None when it gave no
    usable numbers (the page then shows the samples alone)."""
    from ecompass.calibration import as_calibration

    try:
        return as_calibration(
            {
                "hard_iron_ut": _get(out, "hard_iron_ut"),
                "inv_soft_iron": _get(out, "inv_soft_iron"),
            }
        )
    except InputError:
        return None


def _get(out: Any, key: str) -> Any:
    return out.get(key) if isinstance(out, dict) else getattr(out, key, None)


def _values_of(out: Any) -> dict[str, Any]:
    return {
        k: _get(out, k)
        for k in ("model", "field_ut", "fitted_field_ut", "accepted")
        if _get(out, k) is not None
    }
