"""The ``view`` command: the calibration page of a log (ecompass.view_state,
ecompass.view_page), fitted as ``calibrate`` fits it or under a given
calibration (the pages themselves: cli_pages)."""

from __future__ import annotations

import argparse
from typing import Any

from ecompass import cli_calibrate, cli_pages, cli_sensors
from ecompass.cli_common import EXIT_FAIL, EXIT_OK, command, emit, io_options, read_log
from ecompass.errors import InputError

#: The fit options a given --calibration makes meaningless, with their
#: defaults: refused when changed rather than silently ignored.
_FIT_ONLY = {"model": "auto", "field_ut": None, "no_refine": False, "fit_rotation": False}


def add_view(sub: Any) -> None:
    """The ``view`` command."""
    view = command(
        sub,
        "view",
        "the calibration in 3-D: one self-contained HTML page of a log",
        "Draw a log's magnetometer (or, with --sensor accel, accelerometer) samples "
        "in 3-D in one HTML file that opens from disk with no network (docs/view.md): "
        "the raw points and, toggled, the corrected ones on the unit sphere, the "
        "fitted ellipsoid, the 100 coverage regions filled or empty, the outliers "
        "(saturated, dropped, moving), and beside it gaps, variance, wobble and fit "
        "error, the model, V, W^-1, |B|, the dip and the verdict with its reasons. "
        "Without --calibration the log is fitted as 'calibrate' fits it (the same "
        "options and defaults); with it, that calibration is shown on this log. "
        f"Needs plotly: {_hint()}. Exit status 0 when the page is written, 2 for "
        "bad input.",
        [
            "ecompass view log.csv -o page.html",
            "ecompass view --calibration cal.json log.csv -o page.html",
            "ecompass view --location 52.2,0.12 --date 2026-06-01 log.csv -o page.html",
            "ecompass view --sensor accel imu.csv -o accel.html",
        ],
        frame=False,
    )
    view.add_argument(
        "--calibration",
        metavar="CAL.json",
        help="show this calibration (the JSON of 'calibrate') on the log instead of fitting; "
        "the figures and the magnetometer-only verdict are the core's on this log",
    )
    # calibrate's own definitions of how to read and fit a log, so that view
    # cannot drift from calibrate
    cli_calibrate.add_fit_options(view)
    cli_calibrate.add_sensor_options(
        view,
        sensor_help="accel: draw the accelerometer's gravity directions and its "
        "ellipsoid fit (accel_* columns), as 'calibrate --sensor accel' fits "
        "them (default mag)",
        force_help="apply an --accel-calibration whose JSON says it was not accepted",
    )
    io_options(view, "LOG", "PAGE.html")
    view.set_defaults(run=run_view)


def _hint() -> str:
    from ecompass.errors import install_hint

    return install_hint("view")


def run_view(args: argparse.Namespace) -> int:
    from ecompass.view_page import plotly_js

    plotly_js()  # a missing extra is refused before anything is read
    if args.input is None:
        raise InputError("give a log file ('-' = stdin)")
    if args.calibration is not None:
        changed = [k for k, v in _FIT_ONLY.items() if getattr(args, k) != v]
        if changed:
            names = ", ".join("--" + k.replace("_", "-") for k in changed)
            raise InputError(f"{names}: options of the fit, not with --calibration")
    reference = cli_sensors.reference_field(args, "--field-ut", "field_ut")
    if reference is not None and args.calibration is None:
        args.field_ut = reference.field_ut
    if cli_calibrate.refuse_accel_calibration(args):
        return EXIT_FAIL
    page = view_page_of_args(args, reference)
    emit(args, page)
    return EXIT_OK


def view_page_of_args(args: argparse.Namespace, reference: Any) -> str:
    """view's page of the input log: fitted as calibrate fits it, or under
    --calibration."""
    from ecompass.view_page import render_page

    given = args.calibration
    if args.sensor == "accel":
        from ecompass.accelcal import as_accel_calibration, calibrate_accel

        model = cli_calibrate.accel_model(args)
        log = read_log(args, ("accel",))
        if given is not None:
            cal: Any = as_accel_calibration(given, given)
            return render_page(cli_pages.state_of_fit(args, log, cal, reference, given))
        fit = calibrate_accel(log.accel, static_window=args.static_window, model=model)
        return render_page(cli_pages.state_of_fit(args, log, fit, reference))
    if given is not None:
        from ecompass.calibration import load_calibration

        cal = load_calibration(given)
        log = read_log(args, ("mag",), () if args.no_aided else ("accel",))
        return render_page(cli_pages.state_of_fit(args, log, cal, reference, given))
    log, result = cli_calibrate.fit_log(args)
    return render_page(cli_pages.state_of_fit(args, log, result, reference))
