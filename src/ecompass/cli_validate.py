"""The ``validate`` and ``export-vectors`` commands (both read the scenario
suite), their options beside their runs."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from ecompass.cli_common import EXIT_FAIL, EXIT_OK, command, emit, io_options, note
from ecompass.cli_types import integer, number
from ecompass.errors import InputError, install_hint
from ecompass.progress import Progress
from ecompass.stdout import write_stdout

if TYPE_CHECKING:
    from ecompass.cli_common import Subcommands
    from ecompass.validate import ValidationReport


def add_validate(sub: Subcommands) -> None:
    """The ``validate`` command."""
    val = command(
        sub,
        "validate",
        "run the validation suite and score an eCompass and a calibration",
        "Run a suite of simulated scenarios (by default the built-in one: every frame, euler "
        "and uniform orientations, the near-gimbal-lock and upside-down bands, north and "
        "south, noise-free and noisy, degenerate rows, and calibrations with no, hard and "
        "hard+soft iron on a full sphere, a 60 deg cap and a flat turn) and score the "
        "project's algorithms, or yours, against ground truth. Exit 0 when every scenario "
        "passes, 1 when any fails (named), 2 for bad usage.",
        [
            "ecompass validate",
            "ecompass validate --frame win8 --json > result.json",
            "ecompass validate --report report.html",
            "ecompass validate --suite my_suite.toml --max-heading-rms-deg 0.2",
            "ecompass validate --select 'ned-*' --tag realistic --junit results.xml",
            "ecompass validate --ecompass-cmd './my_compass' --calibration-cmd 'python3 fit.py'",
        ],
        frame=False,
    )
    val.add_argument(
        "--frame",
        type=str.lower,
        choices=["ned", "android", "win8"],
        help="only the scenarios of this frame (external commands get it in ECOMPASS_FRAME)",
    )
    val.add_argument("--suite", metavar="SUITE.toml", help="scenarios from a TOML file")
    val.add_argument(
        "--only",
        choices=["ecompass", "calibration"],
        help="only eCompass or only calibration scenarios",
    )
    val.add_argument(
        "--select",
        metavar="PATTERN",
        action="append",
        default=[],
        help="only the scenarios whose name matches this glob (*, ?, [seq]; "
        "case-sensitive); repeat for more",
    )
    val.add_argument(
        "--tag",
        metavar="TAG",
        action="append",
        default=[],
        help="only the scenarios carrying this tag (its kind, its frame or a "
        "tag of the suite, e.g. realistic); repeat for more",
    )
    val.add_argument(
        "--ecompass-cmd",
        metavar="CMD",
        help="external eCompass: CSV (accel_*_g, mag_*_ut, *_counts) on stdin, "
        "CSV with heading_deg [roll_deg, pitch_deg, status] on stdout; "
        "heading_deg is the azimuth of x (ned), of x minus 90 deg (android), "
        "of y face up and -y face down (win8): docs/validation.md",
    )
    val.add_argument(
        "--calibration-cmd",
        metavar="CMD",
        help="external calibration: mag CSV on stdin, JSON with hard_iron_ut, "
        "inv_soft_iron [accepted] on stdout",
    )
    val.add_argument(
        "--target",
        choices=["m4f"],
        help="run the eCompass scenarios on the target: m4f = Cortex-M4F image "
        "under QEMU mps2-an386 (needs arm-none-eabi-gcc, qemu-system-arm)",
    )
    val.add_argument(
        "--target-cmd",
        metavar="CMD",
        help="your runner for the target image, run as CMD IMAGE FRAME IN OUT "
        "(a board through a debug probe with semihosting, another emulator)",
    )
    val.add_argument(
        "--target-image",
        metavar="ELF",
        help="your image (cmake/m4f/validate_main.c protocol) instead of ours",
    )
    val.add_argument(
        "--source",
        metavar="DIR",
        help="with --target: build the image and run it with the ecompass source "
        "tree DIR (default: the installed package's own copy)",
    )
    from ecompass.scenarios import Thresholds
    from ecompass.validate import MAX_TIMEOUT_S

    val.add_argument(
        "--timeout-s",
        type=number(0.0, MAX_TIMEOUT_S, lo_open=True),
        default=30.0,
        metavar="S",
        help=f"per run of an external command, at most {MAX_TIMEOUT_S:g} (default 30)",
    )
    for name, default in vars(Thresholds()).items():
        kind: Callable[[str], float]
        if isinstance(default, int):  # a count
            kind = integer(0, 2**63 - 1)
        elif name.endswith("_pct"):
            kind = number(0.0, 100.0)
        else:  # a bound on an error: inf means none
            kind = number(0.0, math.inf)
        val.add_argument(
            "--" + name.replace("_", "-"),
            type=kind,
            default=default,
            metavar="X",
            help=f"threshold (default {default:g})",
        )
    val.add_argument("--json", action="store_true", help="print JSON instead of the table")
    val.add_argument(
        "--report",
        metavar="REPORT.html",
        help="write a self-contained HTML report with plots (needs matplotlib)",
    )
    val.add_argument(
        "--junit",
        metavar="FILE.xml",
        help="write JUnit XML for CI: one test case per scenario (docs/ci.md)",
    )
    val.set_defaults(run=_run_validate)


def _run_validate(args: argparse.Namespace) -> int:
    from ecompass.scenarios import Thresholds, default_suite, load_suite
    from ecompass.validate import command_calibration, command_ecompass, validate

    for option, path in (("--report", args.report), ("--junit", args.junit)):
        if path == "":  # refused before the run, as every empty -o
            raise InputError(f"{option}: empty file name")
        if path is not None:
            from ecompass.csvio import check_output

            check_output(path)  # now, not after the whole suite
    from ecompass.geomag import warnings_to

    with warnings_to(sys.stderr):  # a suite's location dated outside WMM2025's years
        suite = load_suite(args.suite) if args.suite else default_suite()
    thresholds = Thresholds(**{k: getattr(args, k) for k in vars(Thresholds())})
    kinds = (args.only,) if args.only else ("ecompass", "calibration")
    on_target = args.target or args.target_cmd or args.target_image
    if args.source is not None and not on_target:
        raise InputError("--source names the tree of --target's image: give --target m4f")
    if on_target:
        from ecompass.target import target_ecompass

        if args.ecompass_cmd or args.only == "calibration":
            raise InputError(
                "--target runs the eCompass scenarios: not with --ecompass-cmd "
                "or --only calibration"
            )
        kinds = ("ecompass",)
        target_algo = target_ecompass(
            args.target or "m4f",
            args.target_cmd,
            args.target_image,
            args.timeout_s,
            source=args.source,
        )
    progress = Progress("validate")
    try:
        rep = validate(
            ecompass=(
                target_algo
                if on_target
                else command_ecompass(args.ecompass_cmd, args.timeout_s)
                if args.ecompass_cmd
                else None
            ),
            calibration=(
                command_calibration(args.calibration_cmd, args.timeout_s)
                if args.calibration_cmd
                else None
            ),
            suite=suite,
            frame=args.frame,
            thresholds=thresholds,
            progress=progress,
            kinds=kinds,
            select=args.select,
            tags=args.tag,
            suite_name=(os.path.splitext(os.path.basename(args.suite))[0] or "suite")
            if args.suite
            else "default",
        )
    finally:
        progress.close()
    if args.report is not None:
        from ecompass.csvio import write_output

        try:
            from ecompass.report import html_report

            page = html_report(rep, views=_scenario_pages(args, rep))
        except ImportError:
            raise InputError(f"--report needs matplotlib: {install_hint('report')}") from None
        write_output(args.report, lambda f: f.write(page))
    if args.junit is not None:
        from ecompass.csvio import write_output
        from ecompass.junit import junit_xml

        xml = junit_xml(rep)
        write_output(args.junit, lambda f: f.write(xml))
    if args.json:
        write_stdout(rep.to_json())
    else:
        from ecompass.report import text_table

        write_stdout(text_table(rep))
    return EXIT_OK if rep.passed else EXIT_FAIL


def add_export_vectors(sub: Subcommands) -> None:
    """The ``export-vectors`` command."""
    exp = command(
        sub,
        "export-vectors",
        "write a scenario as a C header of test vectors",
        "Write one scenario as a C header of const test vectors: the inputs the algorithm "
        "sees (accel_g, mag_ut, their counts) and the expected outputs (heading, roll, pitch "
        "and the per-sample status), so a firmware unit test on target checks the same "
        "cases.",
        ["ecompass export-vectors --scenario ned-tilt60-noisy --n 64 -o ned_vectors.h"],
        frame=False,
    )
    exp.add_argument("--scenario", required=True, help="scenario name (see --list)")
    exp.add_argument("--suite", metavar="SUITE.toml", help="scenarios from a TOML file")
    from ecompass.vectors import MAX_N as MAX_EXPORT_N

    exp.add_argument(
        "--n",
        type=integer(1, MAX_EXPORT_N),
        default=64,
        help=f"samples to export, at most {MAX_EXPORT_N} (default 64)",
    )
    io_options(exp, None, "OUT.h")
    exp.set_defaults(run=_run_export_vectors)


def _run_export_vectors(args: argparse.Namespace) -> int:
    from ecompass.scenarios import default_suite, load_suite
    from ecompass.vectors import export_header

    suite = load_suite(args.suite) if args.suite else default_suite()
    match = [s for s in suite if s.name == args.scenario]
    if not match:
        raise InputError(
            f"--scenario: no scenario {args.scenario!r} "
            f"(have {', '.join(s.name for s in suite if s.kind == 'ecompass')})"
        )
    if match[0].kind != "ecompass":
        raise InputError(
            f"--scenario: {args.scenario!r} is a calibration scenario; "
            "export-vectors writes eCompass scenarios"
        )
    emit(args, export_header(match[0], args.n))
    return EXIT_OK


def _scenario_pages(args: argparse.Namespace, rep: ValidationReport) -> dict[str, str] | None:
    """--report: each calibration scenario's 3-D page beside the report
    (cli_pages.scenario_pages); None, with a note, without plotly."""
    from ecompass.cli_pages import scenario_pages
    from ecompass.view_page import plotly_js

    try:
        plotly_js()
    except InputError as exc:  # the view extra is missing: the report goes on without
        note(args, f"ecompass: --report: no 3-D pages of the calibration scenarios ({exc})")
        return None
    return scenario_pages(rep, args.report)
