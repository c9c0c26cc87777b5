"""The ``calibrate`` command, its options beside its run, for the
magnetometer (ecompass.magcal) or the accelerometer (ecompass.accelcal),
from a log or live (ecompass.live_calibrate)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

from ecompass import cli_sensors
from ecompass._arrays import MAX_STATIC_WINDOW
from ecompass.cli_common import (
    EXIT_FAIL,
    EXIT_OK,
    command,
    counts_options,
    emit,
    io_options,
    log_options,
    read_log,
    say,
)
from ecompass.cli_types import integer, number, wait_seconds
from ecompass.csvio import read_text
from ecompass.errors import InputError, install_hint
from ecompass.exports import FORMATS, export
from ecompass.logs import COUNTS_PER_G
from ecompass.magcal import REFERENCE_FIELD_RANGE_UT, CalibrationResult, calibrate
from ecompass.poses import pose_header, read_poses

if TYPE_CHECKING:
    from ecompass.accelcal import AccelCalibration
    from ecompass.cli_common import Subcommands
    from ecompass.geomag import GeoField
    from ecompass.logs import Log


def add_calibrate(sub: Subcommands) -> None:
    """The ``calibrate`` command."""
    cal = command(
        sub,
        "calibrate",
        "fit a hard/soft-iron calibration (4, 7 or 10 elements)",
        "Fit V and W^-1 (Bc = W^-1 (Bp - V)) to the magnetometer columns of a CSV "
        "(mag_*_ut, or mag_*_counts with --counts-per-ut). Rows with NaN are dropped; "
        "rows flagged in a 'saturated' column are dropped too. Prints the calibration "
        "with its fit error, coverage, predicted heading uncertainty and verdict. Exit "
        "status 0 when accepted, 1 when fitted but not accepted (the reasons are in the "
        "output), 2 for bad input.",
        [
            "ecompass simulate --frame ned --n 300 --orientations uniform --hard-iron-ut 40,-25,60 "
            "-o sim.csv",
            "ecompass calibrate sim.csv -o cal.json",
            "ecompass calibrate --model 7 --field-ut 50.2 --format c sim.csv > ec_cal.h",
            "ecompass calibrate --format ardupilot log.csv",
            "ecompass calibrate --location 52.2,0.12 --date 2026-06-01 log.csv -o cal.json",
        ],
        frame=False,
    )
    add_fit_options(cal)
    cal.add_argument(
        "--format",
        default="json",
        choices=list(FORMATS),
        help="json (default), a C header, or the conventions of x-io Fusion, "
        "MATLAB magcal or ArduPilot",
    )
    add_sensor_options(
        cal,
        sensor_help="accel: fit the accelerometer's offset, scale and cross-axis to the "
        "static rows of a log (accel_* columns), or offset and scale to the "
        "six-pose file of 'hal solve' (a pose column; raw values divided by "
        "--counts-per-g); --model 7 or 10 (auto by default); --format json, "
        "c, fusion or ardupilot (matlab has no place for it) (default mag)",
        force_help="write a c/fusion/matlab/ardupilot export of a fit (either sensor) "
        "that was not accepted (marked NOT ACCEPTED in its first line); apply "
        "an --accel-calibration whose JSON says it was not accepted",
    )
    cal.add_argument(
        "--live",
        action="store_true",
        help="calibrate as the samples arrive (online engine; docs/live.md)",
    )
    cal.add_argument(
        "--until-accepted",
        action="store_true",
        help="--live: stop at the first accepted calibration",
    )
    cal.add_argument(
        "--timeout-s",
        type=wait_seconds,
        default=None,
        metavar="T",
        help="--live: the first sample must come within T s; with "
        "--until-accepted, give up after T s",
    )
    cal.add_argument(
        "--send",
        choices=["motioncal"],
        help="--live --serial: send the accepted calibration to the board in "
        "MotionCal's 68-byte packet and check its Cal1:/Cal2: echo; sent again "
        "only when a newer one differs by more than 0.25 deg (docs/live.md)",
    )
    cal.add_argument(
        "--send-once",
        action="store_true",
        help="--live --serial: send only the final calibration, on stopping "
        "(Ctrl-C, --until-accepted); implies --send motioncal",
    )
    cal.add_argument(
        "--view",
        action="store_true",
        help="--live: show the session in the browser, served on this machine "
        f"only; the URL goes to stderr (docs/live.md); needs plotly: {install_hint('view')}",
    )
    cal.add_argument(
        "--report",
        metavar="PAGE.html",
        help="also write the fit's 3-D page, as 'ecompass view' draws it (docs/view.md); "
        f"needs plotly: {install_hint('view')}",
    )
    io_options(cal, "IN.csv", stream=True)
    cal.set_defaults(run=_run_calibrate)


def add_fit_options(cal: argparse.ArgumentParser) -> None:
    """How calibrate reads a log and fits it: the options ``view`` takes too,
    defined once (the same names, defaults and help)."""
    cal.add_argument(
        "--model",
        default="auto",
        choices=["auto", "4", "7", "10", "eye", "diag", "sym"],
        help="4 (MATLAB's eye): V and B; 7 (diag): plus diagonal W^-1; 10 (sym): "
        "plus symmetric W^-1; auto: the highest that passes acceptance (default). "
        "A forced 4 or 7 passes the same checks, model_too_simple included",
    )
    cal.add_argument(
        "--field-ut",
        type=number(*REFERENCE_FIELD_RANGE_UT),
        metavar="B",
        help=f"reference field strength in [{REFERENCE_FIELD_RANGE_UT[0]:g}, "
        f"{REFERENCE_FIELD_RANGE_UT[1]:g}] uT: scale W^-1 so that "
        "|Bc| = B (default: det W^-1 = 1)",
    )
    cli_sensors.add_location_options(
        cal,
        "the reference field B (replacing --field-ut); "
        "the expected inclination is printed beside the "
        "measured dip",
    )
    cal.add_argument(
        "--no-refine",
        action="store_true",
        help="skip the geometric (Levenberg-Marquardt) refinement",
    )
    counts_options(cal, "; used only for counts", log=True)
    log_options(cal)
    cal.add_argument(
        "--no-aided",
        action="store_true",
        help="ignore the accelerometer columns (by default, when accel_* columns "
        "are present, the fit is aided by the dip angle)",
    )
    cal.add_argument(
        "--fit-rotation",
        action="store_true",
        help="aided: also fit the rotation between the accelerometer and "
        "magnetometer frames (accel_to_mag_rotation)",
    )
    cal.add_argument(
        "--static-window",
        type=integer(0, MAX_STATIC_WINDOW),
        default=None,
        metavar="K",
        help="aided: a sample is static only if the accelerometer is steady over "
        f"2K+1 samples, K <= {MAX_STATIC_WINDOW}; 0: the magnitude test alone "
        "(default: 3 when the rows are consecutive samples, else 0)",
    )
    cal.add_argument(
        "--frame",
        type=str.lower,
        choices=["ned", "android", "win8"],
        default="ned",
        help="aided: only the sign of dip_deg (the inclination in ned and win8)",
    )


def add_sensor_options(cal: argparse.ArgumentParser, *, sensor_help: str, force_help: str) -> None:
    """--sensor, --accel-calibration and --force, with the command's own
    help for the first and the last."""
    cal.add_argument(
        "--sensor",
        choices=["mag", "accel"],
        default="mag",
        help=sensor_help,
    )
    cal.add_argument(
        "--accel-calibration",
        metavar="ACC.json",
        help="aided: apply this accelerometer calibration first",
    )
    cal.add_argument(
        "--force",
        action="store_true",
        help=force_help,
    )


def _run_calibrate(args: argparse.Namespace) -> int:
    if args.report is not None:
        from ecompass.cli_pages import check_report

        check_report(args)  # before anything is read or written
    reference = cli_sensors.reference_field(args, "--field-ut", "field_ut")
    if reference is not None:
        if args.live:
            raise InputError(
                "--location: not with --live (the online engine takes no reference field)"
            )
        args.field_ut = reference.field_ut
    if args.view and not args.live:
        raise InputError("--view: needs --live (a log's page: ecompass view LOG)")
    if args.live:
        from ecompass.live_calibrate import calibrate_live

        if args.input is None and args.serial is None:
            raise InputError("--live: give an input file, '-' or --serial PORT")
        return calibrate_live(args)
    if (
        args.serial is not None
        or args.send
        or args.send_once
        or args.until_accepted
        or args.timeout_s
    ):
        raise InputError(
            "--serial, --send, --send-once, --until-accepted and --timeout-s need --live"
        )
    if args.input is None:
        raise InputError("give an input file ('-' = stdin)")
    if args.sensor == "accel":
        return _run_calibrate_accel(args)
    if refuse_accel_calibration(args):
        return EXIT_FAIL
    log, result = fit_log(args)
    _report(args, log, result, reference)
    if reference is not None:
        measured = (
            f"; measured dip {result.dip_deg:.2f} deg"
            if result.aided and result.dip_deg is not None and math.isfinite(result.dip_deg)
            else ""
        )
        say(args, f"ecompass: {cli_sensors.describe(reference)}{measured}")
    return _emit_calibration(args, result)


def refuse_accel_calibration(args: argparse.Namespace) -> bool:
    """Read --accel-calibration into args; True (and one stderr line) when
    its JSON says it was not accepted and --force is not given."""
    if args.accel_calibration is not None:
        from ecompass.accelcal import as_accel_calibration

        args.accel_calibration = as_accel_calibration(args.accel_calibration, "--accel-calibration")
        if args.accel_calibration.accepted is False and not args.force:
            print(
                "ecompass: --accel-calibration: the calibration was not accepted (its JSON "
                "says why); --force applies it",
                file=sys.stderr,
            )
            return True
    return False


def fit_log(args: argparse.Namespace) -> tuple[Log, CalibrationResult]:
    """calibrate's magnetometer fit of the input log with the options as
    parsed (``view`` fits as calibrate does): (the log, the result)."""
    log = read_log(args, ("mag",), () if args.no_aided else ("accel",))
    assert log.mag is not None  # needed, units known: the reader refuses a log without it
    result = calibrate(
        log.mag,
        accel=log.accel,
        model=args.model,
        field_ut=args.field_ut,
        refine=not args.no_refine,
        saturated=log.saturated,
        fit_rotation=args.fit_rotation,
        frame=args.frame,
        static_window=args.static_window,
        accel_calibration=args.accel_calibration,
    )
    return log, result


#: --model for the accelerometer: the ellipsoid models (six poses give 6).
_ACCEL_MODELS: dict[str, str | int] = {"auto": "auto", "7": 7, "diag": 7, "10": 10, "sym": 10}


def accel_model(args: argparse.Namespace) -> str | int:
    """--model for --sensor accel: "auto", 7 or 10; InputError for others."""
    if args.model not in _ACCEL_MODELS:
        raise InputError(
            f"--model {args.model}: the accelerometer fits models 7 and 10 "
            "(auto: 10 when accepted, else 7)"
        )
    return _ACCEL_MODELS[args.model]


def _run_calibrate_accel(args: argparse.Namespace) -> int:
    from ecompass.accelcal import calibrate_accel
    from ecompass.exports import check_accel_format

    check_accel_format(args.format)  # before reading anything
    model = accel_model(args)
    source = "<stdin>" if args.input == "-" else args.input
    text = read_text(args.input)
    if "pose" in pose_header(source, text)[1]:  # the six-pose file of 'hal solve'
        if args.model != "auto":
            raise InputError(
                f"--model {args.model}: six poses give offset and per-axis scale (model 6) only"
            )
        if args.report is not None:
            raise InputError("--report: six poses are no cloud of samples to draw")
        poses, styles = read_poses(source, text, ("accel",))
        if styles["accel"] == "float":  # accel_*_g: already in g
            if args.counts_per_g is not None:
                raise InputError(f"--counts-per-g: {source} holds accel_*_g columns (already g)")
            scale = 1.0
        else:
            scale = args.counts_per_g if args.counts_per_g is not None else COUNTS_PER_G
        result = calibrate_accel(poses=poses, counts_per_g=scale)
    else:
        log = read_log(args, ("accel",), text=text)
        assert log.accel is not None  # needed, units known: the reader refuses a log without it
        result = calibrate_accel(log.accel, static_window=args.static_window, model=model)
        _report(args, log, result, None)
    verdict = "accepted" if result.accepted else "not accepted: " + ", ".join(result.reasons)
    if not result.usable:
        say(args, f"ecompass: no accelerometer calibration written: {verdict}")
        return EXIT_FAIL
    if _refuse_unaccepted(args, result.model, verdict, result.accepted):
        return EXIT_FAIL
    emit(args, export(result, args.format))
    if (args.output is not None and args.output != "-") or not result.accepted:
        say(
            args,
            f"ecompass: accelerometer model {result.model}, {verdict}; fit error "
            f"{result.fit_error_pct:.2f} %, coverage {result.coverage_pct:.0f} %",
        )
    return EXIT_OK if result.accepted else EXIT_FAIL


def _report(
    args: argparse.Namespace,
    log: Log,
    result: CalibrationResult | AccelCalibration,
    reference: GeoField | None,
) -> None:
    """--report: the page of this fit, written (atomically) before the
    calibration itself, whatever the verdict."""
    if args.report is not None:
        from ecompass.cli_pages import write_report

        write_report(args, log, result, reference)


def _refuse_unaccepted(args: argparse.Namespace, model: int, verdict: str, accepted: bool) -> bool:
    """True (and one stderr line) for a firmware export of a refused fit
    without --force: JSON carries its verdict, a header would not be read."""
    if accepted or args.format == "json" or args.force:
        return False
    say(
        args,
        f"ecompass: no {args.format} export written: model {model} {verdict} "
        "(--force writes it marked NOT ACCEPTED)",
    )
    return True


def _emit_calibration(args: argparse.Namespace, result: CalibrationResult) -> int:
    """Write a calibration, unless it has no numbers (exit 1, nothing
    written) or is a firmware export of a refused fit without --force."""
    verdict = "accepted" if result.accepted else "not accepted: " + ", ".join(result.reasons)
    if not result.usable:
        say(args, f"ecompass: no calibration written: {verdict}; " + "; ".join(result.advice))
        return EXIT_FAIL
    if _refuse_unaccepted(args, result.model, verdict, result.accepted):
        return EXIT_FAIL
    emit(args, export(result, args.format))
    if (args.output is not None and args.output != "-") or not result.accepted:
        dropped = (
            f"; {result.n_dropped} row{'' if result.n_dropped == 1 else 's'} dropped "
            "(non-finite in float32, or saturated)"
            if result.n_dropped
            else ""
        )
        say(
            args,
            f"ecompass: model {result.model}, {verdict}; fit error "
            f"{result.fit_error_pct:.2f} %, coverage {result.coverage_pct:.0f} %, heading "
            f"sigma {result.heading_sigma_deg:.2f} deg{dropped}",
        )
        for line in result.advice:
            say(args, f"ecompass: {line}")
        if result.candidates:
            best = result.candidates[0]
            if best["reasons"]:
                say(
                    args,
                    f"ecompass: closest to acceptance: model {best['model']} "
                    f"({'; '.join(best['advice'])})",
                )
            else:  # a forced model refused, beside one that passes
                say(
                    args,
                    f"ecompass: closest to acceptance: model {best['model']}, "
                    f"accepted on these samples (--model {best['model']})",
                )
    return EXIT_OK if result.accepted else EXIT_FAIL
