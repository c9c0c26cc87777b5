"""The ``ecompass`` command line: parse, call the library, format.

No algorithm lives here. Exit status: 0 success, 1 a failed check, 2 bad
usage or input (one line on stderr naming the problem; no output file is
left behind, an existing one is left as it was), 130 interrupted (Ctrl-C),
70 an internal error (one line asking for a report: a bug, never a
traceback). A closed output pipe (``| head``) is quiet and keeps the
command's verdict as its exit status. Every numeric option is
range-checked here, before it reaches the C core.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
from typing import List, Optional, Sequence

from ecompass import __version__, cli_sensors
from ecompass.cli_types import floats as _floats
from ecompass.cli_types import integer as _integer
from ecompass.cli_types import nonneg, positive
from ecompass.cli_types import number as _number
from ecompass.compass import STATUS_NAMES, attitude
from ecompass.csvio import (FLOAT32_FMT, ascii_number, check_unique_names, csv_field,
                            read_columns, read_text, write_csv)
from ecompass.errors import InputError, install_hint
from ecompass.exports import FORMATS, export
# the scales of *_counts columns (the simulator's defaults), defined once in logs
from ecompass.logs import COUNTS_PER_G, COUNTS_PER_UT
from ecompass._arrays import MAX_STATIC_WINDOW
from ecompass.magcal import REFERENCE_FIELD_RANGE_UT, calibrate
from ecompass.progress import Progress
from ecompass.simulation import MAX_N as MAX_SIMULATE_N
from ecompass.simulation import simulate
from ecompass.stdout import quiet_stdout, write_stdout

EXIT_OK, EXIT_FAIL, EXIT_USAGE = 0, 1, 2
EXIT_INTERRUPTED = 130   # 128 + SIGINT, as shells report it
EXIT_INTERNAL = 70       # EX_SOFTWARE (sysexits.h): a bug, reported in one line

# Options whose value is a comma-separated list that may start with '-'.
_LIST_OPTIONS = ("--hard-iron-ut", "--soft-iron", "--accel-hal", "--mag-hal",
                 *cli_sensors.LIST_OPTIONS)
_NUMBER_LIST = re.compile(r"^-?[0-9.xyzXYZ]")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{message} (see '{self.prog} --help')")


def _join_negative_lists(argv: Sequence[str]) -> List[str]:
    """Let '--hard-iron-ut -1,2,3' mean '--hard-iron-ut=-1,2,3' (argparse
    would take '-1,2,3' for an option)."""
    out: List[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg in _LIST_OPTIONS and i + 1 < len(argv) and _NUMBER_LIST.match(argv[i + 1]):
            out.append(f"{arg}={argv[i + 1]}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


_positive, _sigma = positive, nonneg


def _counts_options(cmd, note: str = "", log: bool = False) -> None:
    """--counts-per-g/-ut; for a command reading logs (``log``) the default
    is left to the reader (MotionCal's 8192 counts/g for Raw: lines)."""
    raw = "; 8192 for Raw: lines" if log else ""
    cmd.add_argument("--counts-per-g", type=_positive, default=None if log else COUNTS_PER_G,
                     metavar="C",
                     help=f"accelerometer counts per g (default {COUNTS_PER_G:g}{raw}{note})")
    cmd.add_argument("--counts-per-ut", type=_positive, default=None if log else COUNTS_PER_UT,
                     metavar="C",
                     help=f"magnetometer counts per uT (default {COUNTS_PER_UT:g}{note})")


def _log_options(cmd) -> None:
    """How a command reading sensor data reads any log (docs/logs.md)."""
    cmd.add_argument("--columns", metavar="MAP",
                     help="name the columns: accel_x=AccX,...,mag_z=Mz[,time=T]; by position "
                          "(1, 2, ...) in a file without a header")
    cmd.add_argument("--accel-unit", metavar="U",
                     help="accelerometer unit when the header states none: g, m/s2, mg, counts")
    cmd.add_argument("--mag-unit", metavar="U",
                     help="magnetometer unit when the header states none: uT, nT, mGauss, "
                          "gauss, counts")
    cmd.add_argument("--accel-hal", metavar="MAP",
                     help="map the accelerometer's channels onto product axes first, e.g. "
                          "+y,-x,+z (product axis i = MAP[i])")
    cmd.add_argument("--mag-hal", metavar="MAP", help="the same for the magnetometer")
    cmd.add_argument("--hal", metavar="HAL.json",
                     help="both mappings from the output of 'ecompass hal solve'")


def _io_options(cmd, input_metavar: Optional[str], output_metavar: str = "OUT",
                stream: bool = False) -> None:
    """The positional input ('-' = stdin) and -o/--output of a command;
    ``stream``: also --serial PORT --baud N (docs/live.md), the input then optional."""
    if input_metavar:
        cmd.add_argument("input", metavar=input_metavar, help="input CSV ('-' = stdin)",
                         nargs="?" if stream else None)
    if stream:
        cmd.add_argument("--serial", metavar="PORT",
                         help=f"read a serial port instead; needs pyserial: {install_hint('live')}")
        cmd.add_argument("--baud", type=_integer(1, 10_000_000), default=115200, metavar="N",
                         help="the serial port's baud rate (default 115200)")
    cmd.add_argument("-o", "--output", metavar=output_metavar,
                     help="output file (default: standard output)")


def _command(sub, name: str, help: str, description: str, examples: Sequence[str],
             frame: bool = True) -> argparse.ArgumentParser:
    """A subcommand with examples in its --help and, usually, --frame."""
    cmd = sub.add_parser(name, help=help, description=description,
                         epilog="examples:\n" + "\n".join(f"  {e}" for e in examples),
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    if frame:
        cmd.add_argument("--frame", required=True, type=str.lower,
                         choices=["ned", "android", "win8"], help="coordinate frame")
    return cmd


def _frame_hemisphere(cmd) -> None:
    cmd.add_argument("--frame", type=str.lower, choices=["ned", "android", "win8"],
                     help="the frame the log is meant for (its accelerometer convention)")
    cmd.add_argument("--hemisphere", choices=["north", "south"],
                     help="where the log was recorded (the field points down in the north)")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="ecompass",
        description="Simulate, calibrate and validate tilt-compensated eCompasses "
                    "in the NED, Android and Windows 8 frames.",
        epilog="Exit status: 0 ok, 1 a check failed, 2 bad usage or input.")
    parser.add_argument("--version", action="version", version=f"ecompass {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    sim = _command(
        sub, "simulate", "simulate accelerometer and magnetometer readings",
        "Simulate accelerometer (g) and magnetometer (uT) readings and their "
        "int16 counts for random or given orientations, with hard iron V and "
        "soft iron W (B_p = W R B_r + V, note eq. 25). Writes the project's "
        "CSV schema.",
        ["ecompass simulate --frame ned --n 1000 --seed 7 -o sim.csv",
         "ecompass simulate --frame win8 --n 500 --orientations uniform \\\n"
         "      --hard-iron-ut 30,-12,45 --soft-iron 1.1,0.05,0,0.05,0.9,0,0,0,1 \\\n"
         "      --mag-noise-ut 0.3",
         "ecompass simulate --frame android --angles poses.csv",
         "ecompass simulate --frame ned --motion vehicle --duration-s 60 --odr-hz 50 \\\n"
         "      --preset fxos8700cq --location 52.2,0.12 --mag-transient 30,4,0,15,5 -o drive.csv"])
    src = sim.add_mutually_exclusive_group(required=True)
    src.add_argument("--n", type=_integer(0, MAX_SIMULATE_N), metavar="N",
                     help=f"number of random orientations, at most {MAX_SIMULATE_N}")
    src.add_argument("--angles", metavar="FILE.csv",
                     help="given orientations: CSV with roll_deg,pitch_deg,yaw_deg ('-' = stdin)")
    sim.add_argument("--seed", type=_integer(0, 2**64 - 1), default=0,
                     help="seed of the generator, 0 <= S < 2**64 (default 0)")
    sim.add_argument("--orientations", choices=["euler", "uniform"], default="euler",
                     help="euler: uniform per Euler angle (the note's sampling); "
                          "uniform: Haar-uniform rotations (default euler)")
    sim.add_argument("--field-ut", type=_number(0.0, 1e6, lo_open=True), default=None,
                     metavar="B", help="geomagnetic field strength, uT, in (0, 1e6] (default 50)")
    sim.add_argument("--inclination-deg", type=_number(-90.0, 90.0), default=None, metavar="D",
                     help="inclination, deg in [-90, 90]; negative = south (default 50)")
    sim.add_argument("--hard-iron-ut", default="0,0,0", metavar="X,Y,Z",
                     help="hard iron V, uT (default 0,0,0)")
    sim.add_argument("--soft-iron", default=None, metavar="W00,W01,...,W22",
                     help="soft iron W, 9 numbers row by row (default identity)")
    cli_sensors.add_motion_options(sim, src)
    _counts_options(sim)
    sim.add_argument("--accel-noise-g", type=_sigma, default=0.0, metavar="S",
                     help="accelerometer noise sigma, g (default 0)")
    sim.add_argument("--mag-noise-ut", type=_sigma, default=0.0, metavar="S",
                     help="magnetometer noise sigma, uT (default 0)")
    sim.add_argument("--accel-hal", metavar="MAP",
                     help="simulate a misaligned accelerometer: its columns (accel_*_g and "
                          "counts) are its own channels, product axis i = MAP[i], e.g. "
                          "+y,-x,+z; the angles stay the device's")
    sim.add_argument("--mag-hal", metavar="MAP", help="the same for the magnetometer")
    cli_sensors.add_options(sim)
    cli_sensors.add_disturbance_options(sim)
    _io_options(sim, None, "OUT.csv")
    sim.set_defaults(run=_run_simulate)
    cli_sensors.add_presets_command(sub, _command)

    hd = _command(
        sub, "heading", "tilt-compensated eCompass: orientation and heading per row",
        "Solve the tilt-compensated eCompass for every row of a CSV in the "
        "project's schema: roll, pitch, yaw and heading in the frame's ranges, "
        "inclination and field strength, with a status per row (ok, free_fall, "
        "no_field, field_parallel, nonfinite, saturated: flagged by the log; NaN "
        "outputs when not ok). Reads "
        "accel_*_g and mag_*_ut, or the *_counts columns when the float ones "
        "are absent.",
        ["ecompass simulate --frame ned --n 100 | ecompass heading --frame ned -",
         "ecompass heading --frame win8 --calibration cal.json --declination-deg 15.2 "
         "log.csv -o headings.csv"])
    hd.add_argument("--calibration", metavar="CAL.json",
                    help="hard_iron_ut and inv_soft_iron to apply first")
    hd.add_argument("--declination-deg", type=_number(-180.0, 180.0), metavar="D",
                    help="magnetic declination, deg in [-180, 180], east positive: adds "
                         "true_heading_deg")
    hd.add_argument("--accel-calibration", metavar="ACC.json",
                    help="accelerometer offset and gain to apply first (calibrate --sensor accel)")
    hd.add_argument("--force", action="store_true",
                    help="apply a calibration whose JSON says \"accepted\": false; the rows it "
                         "solves say unaccepted_calibration instead of ok")
    cli_sensors.add_location_options(hd, "the declination (true_heading_deg)")
    _counts_options(hd, "; used only for counts", log=True)
    _log_options(hd)
    hd.add_argument("--follow", action="store_true",
                    help="write each row as its input row arrives, flushed (default for a "
                         "pipe or --serial)")
    _io_options(hd, "IN.csv", "OUT.csv", stream=True)
    hd.set_defaults(run=_run_heading)

    cal = _command(
        sub, "calibrate", "fit a hard/soft-iron calibration (4, 7 or 10 elements)",
        "Fit V and W^-1 (Bc = W^-1 (Bp - V)) to the magnetometer columns of a CSV "
        "(mag_*_ut, or mag_*_counts with --counts-per-ut). Rows with NaN are dropped; "
        "rows flagged in a 'saturated' column are dropped too. Prints the calibration "
        "with its fit error, coverage, predicted heading uncertainty and verdict. Exit "
        "status 0 when accepted, 1 when fitted but not accepted (the reasons are in the "
        "output), 2 for bad input.",
        ["ecompass simulate --frame ned --n 300 --orientations uniform --hard-iron-ut 40,-25,60 "
         "-o sim.csv",
         "ecompass calibrate sim.csv -o cal.json",
         "ecompass calibrate --model 7 --field-ut 50.2 --format c sim.csv > ec_cal.h",
         "ecompass calibrate --format ardupilot log.csv",
         "ecompass calibrate --location 52.2,0.12 --date 2026-06-01 log.csv -o cal.json"],
        frame=False)
    cal.add_argument("--model", default="auto",
                     choices=["auto", "4", "7", "10", "eye", "diag", "sym"],
                     help="4 (MATLAB's eye): V and B; 7 (diag): plus diagonal W^-1; 10 (sym): "
                          "plus symmetric W^-1; auto: the highest that passes acceptance (default). "
                          "A forced 4 or 7 passes the same checks, model_too_simple included")
    cal.add_argument("--field-ut", type=_number(*REFERENCE_FIELD_RANGE_UT), metavar="B",
                     help="reference field strength in [%g, %g] uT: scale W^-1 so that "
                          "|Bc| = B (default: det W^-1 = 1)" % REFERENCE_FIELD_RANGE_UT)
    cli_sensors.add_location_options(cal, "the reference field B (replacing --field-ut); "
                                          "the expected inclination is printed beside the "
                                          "measured dip")
    cal.add_argument("--no-refine", action="store_true",
                     help="skip the geometric (Levenberg-Marquardt) refinement")
    _counts_options(cal, "; used only for counts", log=True)
    _log_options(cal)
    cal.add_argument("--no-aided", action="store_true",
                     help="ignore the accelerometer columns (by default, when accel_* columns "
                          "are present, the fit is aided by the dip angle)")
    cal.add_argument("--fit-rotation", action="store_true",
                     help="aided: also fit the rotation between the accelerometer and "
                          "magnetometer frames (accel_to_mag_rotation)")
    cal.add_argument("--static-window", type=_integer(0, MAX_STATIC_WINDOW), default=None,
                     metavar="K",
                     help="aided: a sample is static only if the accelerometer is steady over "
                          f"2K+1 samples, K <= {MAX_STATIC_WINDOW}; 0: the magnitude test alone "
                          "(default: 3 when the rows are consecutive samples, else 0)")
    cal.add_argument("--frame", type=str.lower, choices=["ned", "android", "win8"], default="ned",
                     help="aided: only the sign of dip_deg (the inclination in ned and win8)")
    cal.add_argument("--format", default="json", choices=list(FORMATS),
                     help="json (default), a C header, or the conventions of x-io Fusion, "
                          "MATLAB magcal or ArduPilot")
    cal.add_argument("--sensor", choices=["mag", "accel"], default="mag",
                     help="accel: fit the accelerometer's offset, scale and cross-axis to the "
                          "static rows of a log (accel_* columns), or offset and scale to the "
                          "six-pose file of 'hal solve' (a pose column; raw values divided by "
                          "--counts-per-g); --model 7 or 10 (auto by default); --format json, "
                          "c, fusion or ardupilot (matlab has no place for it) (default mag)")
    cal.add_argument("--accel-calibration", metavar="ACC.json",
                     help="aided: apply this accelerometer calibration first")
    cal.add_argument("--force", action="store_true",
                     help="write a c/fusion/matlab/ardupilot export of a fit (either sensor) "
                          "that was not accepted (marked NOT ACCEPTED in its first line); apply "
                          "an --accel-calibration whose JSON says it was not accepted")
    cal.add_argument("--live", action="store_true",
                     help="calibrate as the samples arrive (online engine; docs/live.md)")
    cal.add_argument("--until-accepted", action="store_true",
                     help="--live: stop at the first accepted calibration")
    cal.add_argument("--timeout-s", type=_number(0.0, 86400.0, lo_open=True), default=None,
                     metavar="T", help="--live: the first sample must come within T s; with "
                                       "--until-accepted, give up after T s")
    cal.add_argument("--send", choices=["motioncal"],
                     help="--live --serial: send the accepted calibration to the board in "
                          "MotionCal's 68-byte packet and check its Cal1:/Cal2: echo")
    _io_options(cal, "IN.csv", stream=True)
    cal.set_defaults(run=_run_calibrate)

    hal_cmd = sub.add_parser(
        "hal", help="HAL axis mapping: solve it from six poses, or detect a mismatch",
        description="Map raw sensor channels onto the product's NED, Android or Windows 8 "
                    "axes (note section 4). A mapping is three signed channels: entry i "
                    "names the sensor channel that gives product axis i, e.g. +y,-x,+z.")
    hal_sub = hal_cmd.add_subparsers(dest="hal_command", metavar="ACTION", parser_class=_Parser)
    hal_sub.required = True
    solve = _command(
        hal_sub, "solve", "mappings of both sensors from the six-pose procedure",
        "Solve both sensors' mappings from readings in six poses: x_down, x_up, y_down, "
        "y_up, z_down, z_up (one product axis straight down or up; for the magnetometer a "
        "pose and its opposite differ by a 180 deg turn about the horizontal north axis, "
        "note 4.2-4.3). Input columns: pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z in raw "
        "counts or any consistent unit (or the accel_*_g/mag_*_ut or *_counts of 'simulate "
        "--motion six-pose'); rows of one pose are averaged, rows with an empty pose skipped. "
        "Exit 0 when both mappings are proper, 1 when one is a mirror (flagged), 2 when a "
        "pose looks wrong (named) or one axis's poses look swapped (every candidate pair "
        "named: the six poses cannot tell which; --live asks for one more pose).",
        ["ecompass hal solve --frame ned poses.csv",
         "ecompass simulate --frame ned --motion six-pose --accel-hal +y,-x,+z -o six.csv && "
         "ecompass hal solve --frame ned six.csv",
         "ecompass hal solve --frame android --hemisphere south --format c poses.csv > hal.h"])
    solve.add_argument("--hemisphere", choices=["north", "south"], default="north",
                       help="where the poses were taken (the field points up in the south)")
    solve.add_argument("--format", choices=["json", "c"], default="json")
    solve.add_argument("--live", action="store_true",
                       help="guided: record the six poses from a streaming source, one at a "
                            "time (docs/live.md)")
    solve.add_argument("--timeout-s", type=_number(0.0, 86400.0, lo_open=True), default=None,
                       metavar="T", help="--live: each pose must be recorded within T s of "
                                         "its prompt (else exit 2, naming the pose and why)")
    _counts_options(solve, "; --live only", log=True)
    _io_options(solve, "POSES.csv", stream=True)
    solve.set_defaults(run=_run_hal_solve)
    detect = _command(
        hal_sub, "detect", "the magnetometer's mapping relative to the accelerometer",
        "From a free-motion log, find the proper mapping of the magnetometer onto the "
        "accelerometer's axes under which the angle between gravity and the calibrated "
        "field is constant (it is the dip): the check for 'my heading is 180 deg off'. "
        "Columns accel_x,accel_y,accel_z,mag_x,mag_y,mag_z (raw), or the project's "
        "accel_*_g/mag_*_ut or *_counts. Exit 0 when determined (runner-up spread at "
        "least 2x the best), 1 otherwise.",
        ["ecompass hal detect log.csv",
         "ecompass hal detect --frame ned --hemisphere north log.csv   # names a mirror"],
        frame=False)
    detect.add_argument("--format", choices=["json", "c"], default="json")
    _frame_hemisphere(detect)
    _counts_options(detect, "; used only for counts", log=True)
    _log_options(detect)
    _io_options(detect, "LOG.csv")
    detect.set_defaults(run=_run_hal_detect)

    ins = _command(
        sub, "inspect", "a first look at a log: columns, units, coverage, frame, HAL",
        "Read a log as every command reads it (docs/logs.md) and report: rows and dropped "
        "rows, the sample rate, saturation, the columns and units recognised, the static "
        "fraction, the coverage of field directions, the |B| and static dip spreads, "
        "whether the magnetometer looks calibrated already, the accelerometer/magnetometer "
        "axis agreement (hal detect), and with --frame and --hemisphere (or "
        "--inclination-deg) whether the accelerometer's sign convention agrees with that "
        "frame, and the remap if not. Exit 0 when the log is usable as it is, 1 when a "
        "check failed (named), 2 for bad input.",
        ["ecompass inspect --accel-unit g --mag-unit gauss log.csv",
         "ecompass inspect --frame ned --hemisphere north --json log.csv",
         "ecompass inspect --frame ned --location 52.2,0.12 --date 2026-06-01 log.csv"],
        frame=False)
    _frame_hemisphere(ins)
    ins.add_argument("--inclination-deg", type=_number(-90.0, 90.0), metavar="D",
                     help="the local inclination (its sign gives the hemisphere)")
    cli_sensors.add_location_options(ins, "the field and inclination the log should show "
                                          "(the expected_field check; replaces "
                                          "--inclination-deg)")
    ins.add_argument("--json", action="store_true", help="print JSON instead of text")
    _counts_options(ins, "; used only for counts", log=True)
    _log_options(ins)
    _io_options(ins, "LOG", "OUT")
    ins.set_defaults(run=_run_inspect)

    val = _command(
        sub, "validate", "run the validation suite and score an eCompass and a calibration",
        "Run a suite of simulated scenarios (by default the built-in one: every frame, euler "
        "and uniform orientations, the near-gimbal-lock and upside-down bands, north and "
        "south, noise-free and noisy, degenerate rows, and calibrations with no, hard and "
        "hard+soft iron on a full sphere, a 60 deg cap and a flat turn) and score the "
        "project's algorithms, or yours, against ground truth. Exit 0 when every scenario "
        "passes, 1 when any fails (named), 2 for bad usage.",
        ["ecompass validate",
         "ecompass validate --frame win8 --json > result.json",
         "ecompass validate --report report.html",
         "ecompass validate --suite my_suite.toml --max-heading-rms-deg 0.2",
         "ecompass validate --select 'ned-*' --tag realistic --junit results.xml",
         "ecompass validate --ecompass-cmd './my_compass' --calibration-cmd 'python3 fit.py'"],
        frame=False)
    val.add_argument("--frame", type=str.lower, choices=["ned", "android", "win8"],
                     help="only the scenarios of this frame (external commands get it in "
                          "ECOMPASS_FRAME)")
    val.add_argument("--suite", metavar="SUITE.toml", help="scenarios from a TOML file")
    val.add_argument("--only", choices=["ecompass", "calibration"],
                     help="only eCompass or only calibration scenarios")
    val.add_argument("--select", metavar="PATTERN", action="append", default=[],
                     help="only the scenarios whose name matches this glob (*, ?, [seq]; "
                          "case-sensitive); repeat for more")
    val.add_argument("--tag", metavar="TAG", action="append", default=[],
                     help="only the scenarios carrying this tag (its kind, its frame or a "
                          "tag of the suite, e.g. realistic); repeat for more")
    val.add_argument("--ecompass-cmd", metavar="CMD",
                     help="external eCompass: CSV (accel_*_g, mag_*_ut, *_counts) on stdin, "
                          "CSV with heading_deg [roll_deg, pitch_deg, status] on stdout; "
                          "heading_deg is the azimuth of x (ned), of x minus 90 deg (android), "
                          "of y face up and -y face down (win8): docs/validation.md")
    val.add_argument("--calibration-cmd", metavar="CMD",
                     help="external calibration: mag CSV on stdin, JSON with hard_iron_ut, "
                          "inv_soft_iron [accepted] on stdout")
    val.add_argument("--target", choices=["m4f"],
                     help="run the eCompass scenarios on the target: m4f = Cortex-M4F image "
                          "under QEMU mps2-an386 (needs arm-none-eabi-gcc, qemu-system-arm)")
    val.add_argument("--target-cmd", metavar="CMD",
                     help="your runner for the target image, run as CMD IMAGE FRAME IN OUT "
                          "(a board through a debug probe with semihosting, another emulator)")
    val.add_argument("--target-image", metavar="ELF",
                     help="your image (cmake/m4f/validate_main.c protocol) instead of ours")
    val.add_argument("--source", metavar="DIR",
                     help="with --target: build the image and run it with the ecompass source "
                          "tree DIR (default: the installed package's own copy)")
    from ecompass.validate import MAX_TIMEOUT_S, Thresholds
    val.add_argument("--timeout-s", type=_number(0.0, MAX_TIMEOUT_S, lo_open=True), default=30.0,
                     metavar="S", help=f"per run of an external command, at most "
                                       f"{MAX_TIMEOUT_S:g} (default 30)")
    for name, default in vars(Thresholds()).items():
        if isinstance(default, int):  # a count
            kind = _integer(0, 2**63 - 1)
        elif name.endswith("_pct"):
            kind = _number(0.0, 100.0)
        else:  # a bound on an error: inf means none
            kind = _number(0.0, math.inf)
        val.add_argument("--" + name.replace("_", "-"), type=kind, default=default,
                         metavar="X", help=f"threshold (default {default:g})")
    val.add_argument("--json", action="store_true", help="print JSON instead of the table")
    val.add_argument("--report", metavar="REPORT.html",
                     help="write a self-contained HTML report with plots (needs matplotlib)")
    val.add_argument("--junit", metavar="FILE.xml",
                     help="write JUnit XML for CI: one test case per scenario (docs/ci.md)")
    val.set_defaults(run=_run_validate)

    exp = _command(
        sub, "export-vectors", "write a scenario as a C header of test vectors",
        "Write one scenario as a C header of const test vectors: the inputs the algorithm "
        "sees (accel_g, mag_ut, their counts) and the expected outputs (heading, roll, pitch "
        "and the per-sample status), so a firmware unit test on target checks the same "
        "cases.",
        ["ecompass export-vectors --scenario ned-tilt60-noisy --n 64 -o ned_vectors.h"],
        frame=False)
    exp.add_argument("--scenario", required=True, help="scenario name (see --list)")
    exp.add_argument("--suite", metavar="SUITE.toml", help="scenarios from a TOML file")
    from ecompass.vectors import MAX_N as MAX_EXPORT_N
    exp.add_argument("--n", type=_integer(1, MAX_EXPORT_N), default=64,
                     help=f"samples to export, at most {MAX_EXPORT_N} (default 64)")
    _io_options(exp, None, "OUT.h")
    exp.set_defaults(run=_run_export_vectors)
    return parser


def _run_simulate(args: argparse.Namespace) -> int:
    kwargs = dict(
        field_ut=50.0 if args.field_ut is None else args.field_ut,
        inclination_deg=50.0 if args.inclination_deg is None else args.inclination_deg,
        hard_iron_ut=_floats(args.hard_iron_ut, 3, "--hard-iron-ut"),
        soft_iron=None if args.soft_iron is None else _floats(args.soft_iron, 9, "--soft-iron"),
        counts_per_g=args.counts_per_g, counts_per_ut=args.counts_per_ut,
        accel_noise_g=args.accel_noise_g, mag_noise_ut=args.mag_noise_ut,
        accel_hal=args.accel_hal, mag_hal=args.mag_hal)
    kwargs.update(cli_sensors.models(args))
    progress = Progress("simulate")
    try:
        sim = cli_sensors.simulate_motion(args, kwargs)
        if sim is None and args.angles is not None:
            cols = read_columns(args.angles, ["roll_deg", "pitch_deg", "yaw_deg"])
            if len(cols["roll_deg"]) == 0:
                raise InputError(f"{args.angles}: no data rows")
            sim = simulate(args.frame, roll_deg=cols["roll_deg"], pitch_deg=cols["pitch_deg"],
                           yaw_deg=cols["yaw_deg"], seed=args.seed, progress=progress,
                           **kwargs)
        elif sim is None:
            sim = simulate(args.frame, n=args.n, seed=args.seed,
                           orientations=args.orientations, progress=progress, **kwargs)
        progress.close()
        write_progress = Progress("write") if args.output not in (None, "-") else None
        sim.to_csv(args.output, progress=write_progress)
        if write_progress:
            write_progress.close()
    finally:
        progress.close()
    return EXIT_OK


def _read_log(args: argparse.Namespace, need, optional=(), allow_unknown_units=False,
              text: Optional[str] = None):
    """The input log read as docs/logs.md says, its HAL mappings applied;
    what was recognised is one stderr line unless it is the project's schema.
    ``text``: the input already read (standard input can be read only once)."""
    from ecompass import logs

    source = "<stdin>" if args.input == "-" else args.input
    if text is None:
        text = read_text(args.input)
    options = logs.command_options(args)
    log = options.read(source, text, need=need, optional=optional,
                       allow_unknown_units=allow_unknown_units)
    logs.apply_hal(log, options.accel_hal, options.mag_hal)
    if not log.plain_schema and args.command != "inspect":
        _note(args, _one_line(f"ecompass: {log.summary()}"))
    return log


def _note(args: argparse.Namespace, line: str) -> None:
    """A stderr line printed when the command goes on (before its next
    line, or at its end): a run refused later prints its error line alone."""
    args.notes = getattr(args, "notes", []) + [line]


def _flush_notes(args: argparse.Namespace) -> None:
    for line in getattr(args, "notes", ()):
        print(line, file=sys.stderr)
    args.notes = []


def _say(args: argparse.Namespace, line: str) -> None:
    """One stderr line, after the notes before it."""
    _flush_notes(args)
    print(line, file=sys.stderr)


def _streaming(args) -> bool:
    """Read as the input arrives: --follow, --serial, or stdin on a pipe."""
    if args.input is None and args.serial is None:
        raise InputError("give an input file, '-' or --serial PORT")
    if args.input is not None and args.serial is not None:
        raise InputError(f"--serial {args.serial}: give it or an input file, not both")
    if args.serial is not None or args.follow:
        return True
    import stat
    return args.input == "-" and stat.S_ISFIFO(os.fstat(0).st_mode)


#: heading's status for a row solved with a calibration that was not accepted
UNACCEPTED_STATUS = "unaccepted_calibration"


def _heading_status_names(args: argparse.Namespace) -> Optional[List[str]]:
    """Load heading's calibrations into args and check their verdicts: the
    status names to write, or None (one line said why) when a calibration
    that was not accepted is given without --force."""
    from ecompass.accelcal import as_accel_calibration
    from ecompass.calibration import as_calibration
    args.calibration = as_calibration(args.calibration, "--calibration")
    args.accel_calibration = as_accel_calibration(args.accel_calibration,
                                                  "--accel-calibration")
    refused = [(opt, cal) for opt, cal in (("--calibration", args.calibration),
                                           ("--accel-calibration", args.accel_calibration))
               if cal is not None and cal.accepted is False]
    if not refused:
        return list(STATUS_NAMES)
    if not args.force:
        print(f"ecompass: {refused[0][0]}: the calibration was not accepted (its JSON says "
              "why); --force applies it, its rows marked unaccepted_calibration",
              file=sys.stderr)
        return None
    return [UNACCEPTED_STATUS if n == "ok" else n for n in STATUS_NAMES]


def _run_heading(args: argparse.Namespace) -> int:
    import numpy as np

    declination_deg = cli_sensors.declination(args)  # typed, or from --location/--date
    status_names = _heading_status_names(args)
    if status_names is None:
        return EXIT_FAIL
    if _streaming(args):
        if args.output not in (None, "-"):
            raise InputError("-o: a streamed heading goes to standard output (or a pipe)")
        from ecompass.live_heading import stream_heading
        return stream_heading(args, declination_deg, status_names)
    from ecompass import logs

    log = _read_log(args, ("accel", "mag"))
    att = attitude(args.frame, log.accel, logs.unsaturated_mag(log.mag, log.saturated),
                   calibration=args.calibration,
                   declination_deg=declination_deg, accel_calibration=args.accel_calibration)
    names = ["roll_deg", "pitch_deg", "yaw_deg", "heading_deg", "inclination_deg", "field_ut"]
    columns = [getattr(att, n) for n in names]
    formats = [FLOAT32_FMT] * len(names)
    if att.true_heading_deg is not None:
        names.append("true_heading_deg")
        columns.append(att.true_heading_deg)
        formats.append(FLOAT32_FMT)
    names.append("status")
    columns.append(logs.heading_status(np.asarray(status_names, dtype=object)[att.status],
                                       log.saturated))
    formats.append("%s")
    if log.time_text is not None:  # passes through as written
        names.insert(0, csv_field(log.time_name))
        columns.insert(0, np.asarray(log.time_text, dtype=object))
        formats.insert(0, "%s")
    write_csv(args.output, names, columns, formats,
              Progress("write") if args.output not in (None, "-") else None)
    return EXIT_OK


def _run_calibrate(args: argparse.Namespace) -> int:
    reference = cli_sensors.reference_field(args, "--field-ut", "field_ut")
    if reference is not None:
        if args.live:
            raise InputError("--location: not with --live (the online engine takes no "
                             "reference field)")
        args.field_ut = reference.field_ut
    if args.live:
        from ecompass.live_calibrate import calibrate_live
        if args.input is None and args.serial is None:
            raise InputError("--live: give an input file, '-' or --serial PORT")
        return calibrate_live(args)
    if args.serial is not None or args.send or args.until_accepted or args.timeout_s:
        raise InputError("--serial, --send, --until-accepted and --timeout-s need --live")
    if args.input is None:
        raise InputError("give an input file ('-' = stdin)")
    if args.sensor == "accel":
        return _run_calibrate_accel(args)
    if args.accel_calibration is not None:
        from ecompass.accelcal import as_accel_calibration
        args.accel_calibration = as_accel_calibration(args.accel_calibration,
                                                      "--accel-calibration")
        if args.accel_calibration.accepted is False and not args.force:
            print("ecompass: --accel-calibration: the calibration was not accepted (its JSON "
                  "says why); --force applies it", file=sys.stderr)
            return EXIT_FAIL
    log = _read_log(args, ("mag",), () if args.no_aided else ("accel",))
    result = calibrate(log.mag, accel=log.accel,
                       model=args.model,
                       field_ut=args.field_ut, refine=not args.no_refine,
                       saturated=log.saturated, fit_rotation=args.fit_rotation,
                       frame=args.frame, static_window=args.static_window,
                       accel_calibration=args.accel_calibration)
    if reference is not None:
        measured = (f"; measured dip {result.dip_deg:.2f} deg" if result.aided and
                    result.dip_deg is not None and math.isfinite(result.dip_deg) else "")
        _say(args, f"ecompass: {cli_sensors.describe(reference)}{measured}")
    return _emit_calibration(args, result)


#: --model for the accelerometer: the ellipsoid models (six poses give 6).
_ACCEL_MODELS = {"auto": "auto", "7": 7, "diag": 7, "10": 10, "sym": 10}


def _run_calibrate_accel(args) -> int:
    from ecompass.accelcal import calibrate_accel
    from ecompass.exports import check_accel_format

    check_accel_format(args.format)  # before reading anything
    if args.model not in _ACCEL_MODELS:
        raise InputError(f"--model {args.model}: the accelerometer fits models 7 and 10 "
                         "(auto: 10 when accepted, else 7)")
    source = "<stdin>" if args.input == "-" else args.input
    text = read_text(args.input)
    if "pose" in _pose_header(source, text)[1]:  # the six-pose file of 'hal solve'
        if args.model != "auto":
            raise InputError(f"--model {args.model}: six poses give offset and per-axis scale "
                             "(model 6) only")
        poses, styles = _read_poses(source, text, ("accel",))
        if styles["accel"] == "float":  # accel_*_g: already in g
            if args.counts_per_g is not None:
                raise InputError(f"--counts-per-g: {source} holds accel_*_g columns (already g)")
            scale = 1.0
        else:
            scale = args.counts_per_g if args.counts_per_g is not None else COUNTS_PER_G
        result = calibrate_accel(poses=poses, counts_per_g=scale)
    else:
        log = _read_log(args, ("accel",), text=text)
        result = calibrate_accel(log.accel, static_window=args.static_window,
                                 model=_ACCEL_MODELS[args.model])
    verdict = "accepted" if result.accepted else "not accepted: " + ", ".join(result.reasons)
    if not result.usable:
        _say(args, f"ecompass: no accelerometer calibration written: {verdict}")
        return EXIT_FAIL
    if _refuse_unaccepted(args, result.model, verdict, result.accepted):
        return EXIT_FAIL
    _emit(args, export(result, args.format))
    if (args.output is not None and args.output != "-") or not result.accepted:
        _say(args, f"ecompass: accelerometer model {result.model}, {verdict}; fit error "
                   f"{result.fit_error_pct:.2f} %, coverage {result.coverage_pct:.0f} %")
    return EXIT_OK if result.accepted else EXIT_FAIL


def _refuse_unaccepted(args, model, verdict: str, accepted: bool) -> bool:
    """True (and one stderr line) for a firmware export of a refused fit
    without --force: JSON carries its verdict, a header would not be read."""
    if accepted or args.format == "json" or args.force:
        return False
    _say(args, f"ecompass: no {args.format} export written: model {model} {verdict} "
               "(--force writes it marked NOT ACCEPTED)")
    return True


def _emit_calibration(args, result) -> int:
    """Write a calibration, unless it has no numbers (exit 1, nothing
    written) or is a firmware export of a refused fit without --force."""
    verdict = "accepted" if result.accepted else "not accepted: " + ", ".join(result.reasons)
    if not result.usable:
        _say(args, f"ecompass: no calibration written: {verdict}; " + "; ".join(result.advice))
        return EXIT_FAIL
    if _refuse_unaccepted(args, result.model, verdict, result.accepted):
        return EXIT_FAIL
    _emit(args, export(result, args.format))
    if (args.output is not None and args.output != "-") or not result.accepted:
        dropped = (f"; {result.n_dropped} row{'' if result.n_dropped == 1 else 's'} dropped "
                   "(non-finite in float32, or saturated)" if result.n_dropped else "")
        _say(args, f"ecompass: model {result.model}, {verdict}; fit error "
                   f"{result.fit_error_pct:.2f} %, coverage {result.coverage_pct:.0f} %, heading "
                   f"sigma {result.heading_sigma_deg:.2f} deg{dropped}")
        for line in result.advice:
            _say(args, f"ecompass: {line}")
        if result.candidates:
            best = result.candidates[0]
            if best["reasons"]:
                _say(args, f"ecompass: closest to acceptance: model {best['model']} "
                           f"({'; '.join(best['advice'])})")
            else:  # a forced model refused, beside one that passes
                _say(args, f"ecompass: closest to acceptance: model {best['model']}, "
                           f"accepted on these samples (--model {best['model']})")
    return EXIT_OK if result.accepted else EXIT_FAIL


def _emit(args, text: str) -> None:
    if args.output is not None and args.output != "-":
        from ecompass.csvio import write_output
        write_output(args.output, lambda f: f.write(text))
    else:
        write_stdout(text)


def _run_hal_solve(args: argparse.Namespace) -> int:
    if args.live:
        from ecompass.live_hal import solve_live
        if args.input is None and args.serial is None:
            raise InputError("--live: give an input file, '-' or --serial PORT")
        return _emit_hal(args, solve_live(args))
    if args.input is None:
        raise InputError("give an input file ('-' = stdin)")
    source = "<stdin>" if args.input == "-" else args.input
    text = read_text(args.input)
    return _solve_hal(args, _read_poses(source, text, ("accel", "mag"))[0])


#: A six-pose file's columns per sensor, in the order looked for: raw
#: channels (any consistent unit), the project's floats, its counts.
_POSE_COLUMNS = {"accel": ("accel_{}", "accel_{}_g", "accel_{}_counts"),
                 "mag": ("mag_{}", "mag_{}_ut", "mag_{}_counts")}


def _pose_header(source: str, text: str):
    """(line index, names) of a six-pose file's header: its first line that
    is neither blank nor a '#' comment (skipped as in any log)."""
    lines = text.lstrip("\ufeff").split("\n")
    for i, line in enumerate(lines):
        body = line.split("#", 1)[0].strip()
        if body:
            names = [_cell(name) for name in body.split(",")]
            check_unique_names(source, names)
            return i, names
    raise InputError(f"{source}: empty file (expected a CSV header line)")


def _cell(value: str) -> str:
    """A cell without surrounding whitespace and one pair of double quotes."""
    value = value.strip()
    return value[1:-1].strip() if len(value) >= 2 and value[0] == value[-1] == '"' else value


def _read_poses(source: str, text: str, sensors: Sequence[str]):
    """({pose: mean of its rows' channels of ``sensors``}, {sensor: the
    column style used, "raw" | "float" | "counts"}) of a six-pose file: a
    pose column and each sensor's x, y, z as raw channels (accel_x, mag_x),
    the project's floats (accel_x_g, mag_x_ut) or its counts, looked for in
    that order. Blank lines and '#' comments are skipped as in any log; a
    row with an empty pose (moving between poses, as simulate --motion
    six-pose writes) is skipped; an unknown pose or a non-numeric value is
    refused naming its line, a pose without rows naming the pose."""
    import numpy as np

    from ecompass.hal import POSES

    head, header = _pose_header(source, text)
    if "pose" not in header:
        raise InputError(f"{source}: missing column 'pose'")
    columns, styles = [], {}
    for sensor in sensors:
        for style, pattern in zip(("raw", "float", "counts"), _POSE_COLUMNS[sensor]):
            names = [pattern.format(a) for a in "xyz"]
            if all(n in header for n in names):
                columns += names
                styles[sensor] = style
                break
        else:
            raw = [_POSE_COLUMNS[sensor][0].format(a) for a in "xyz"]
            raise InputError(f"{source}: missing column {next(n for n in raw if n not in header)!r}")
    index = {name: i for i, name in enumerate(header)}
    width, want = len(header), [index[c] for c in columns]
    rows: dict = {}
    for i, line in enumerate(text.lstrip("\ufeff").split("\n")[head + 1:], start=head + 2):
        body = line.split("#", 1)[0]
        if not body.strip():
            continue
        fields = body.split(",")
        if len(fields) != width:
            hint = " (a decimal comma?)" if len(fields) > width else ""
            raise InputError(f"{source}: line {i}: {len(fields)} fields, the header has "
                             f"{width}{hint}")
        pose = _cell(fields[index["pose"]])
        if not pose:
            continue
        if pose not in POSES:
            shown = pose if len(pose) <= 40 else pose[:37] + "..."
            raise InputError(f"{source}: line {i}: unknown pose {shown!r} "
                             f"(expected {', '.join(POSES)})")
        try:
            cells = [_cell(fields[k]) for k in want]
            rows.setdefault(pose, []).append([float(c) if ascii_number(c) else float("")
                                              for c in cells])
        except ValueError:
            raise InputError(f"{source}: line {i}: non-numeric value") from None
    absent = [p for p in POSES if p not in rows]
    if absent:
        raise InputError(f"{source}: missing pose {absent[0]!r} (need {', '.join(POSES)})")
    with np.errstate(over="ignore", invalid="ignore"):  # inf: refused by the solvers, naming the pose
        return {p: np.mean(np.array(rows[p]), axis=0) for p in POSES}, styles


def _solve_hal(args, poses) -> int:
    from ecompass import hal

    return _emit_hal(args, hal.solve(args.frame, poses, hemisphere=args.hemisphere))


def _emit_hal(args, result) -> int:
    import json

    from ecompass import hal

    if args.format == "c":
        out = hal.to_c("EC_ACCEL_HAL", result["accel"]) + hal.to_c("EC_MAG_HAL", result["mag"])
    else:
        out = json.dumps(result, indent=2) + "\n"
    _emit(args, out)
    return EXIT_OK if all(result["proper"].values()) else EXIT_FAIL


def _run_hal_detect(args: argparse.Namespace) -> int:
    import json

    from ecompass import hal

    # Units do not matter to the detection (it scales both sensors itself).
    log = _read_log(args, ("accel", "mag"), allow_unknown_units=True)
    accel = log.accel if log.accel is not None else log.raw["accel"]
    mag = log.mag if log.mag is not None else log.raw["mag"]
    if (args.frame is None) != (args.hemisphere is None):
        raise InputError("--frame and --hemisphere go together (they give the sign of the dip)")
    result = hal.detect(accel, mag, frame=args.frame, hemisphere=args.hemisphere)
    if result["mag"] is None and args.format == "c":  # nothing to write: no mapping was found
        _say(args, f"ecompass: hal detect: undetermined: {result['reason']}")
        return EXIT_FAIL
    out = (hal.to_c("EC_MAG_TO_ACCEL_HAL", result["mag"]) if args.format == "c"
           else json.dumps(result, indent=2, allow_nan=False) + "\n")
    _emit(args, out)
    return EXIT_OK if result["determined"] and result.get("proper") is not False else EXIT_FAIL


def _run_inspect(args: argparse.Namespace) -> int:
    from ecompass.inspect import inspect, to_text

    expected = cli_sensors.reference_field(args, "--inclination-deg", "inclination_deg")
    if expected is not None:
        args.inclination_deg = expected.inclination_deg
    if args.hemisphere is not None and args.inclination_deg is not None and \
            (args.inclination_deg < 0) != (args.hemisphere == "south"):
        raise InputError(f"--inclination-deg {args.inclination_deg:g} and --hemisphere "
                         f"{args.hemisphere} disagree")
    hemisphere = args.hemisphere
    if hemisphere is None and args.inclination_deg is not None and args.inclination_deg != 0:
        hemisphere = "south" if args.inclination_deg < 0 else "north"
    log = _read_log(args, ("mag",), ("accel",), allow_unknown_units=True)
    given = [(o, getattr(args, o[2:].replace("-", "_"))) for o in
             ("--columns", "--accel-unit", "--mag-unit", "--counts-per-g", "--counts-per-ut",
              "--location", "--date")]
    report = inspect(log, frame=args.frame, hemisphere=hemisphere, command_input=args.input,
                     read_options="".join(f" {o} {v:g}" if isinstance(v, float) else f" {o} {v}"
                                          for o, v in given if v is not None),
                     expected=expected)
    if args.json:
        import json
        out = json.dumps(report, indent=2, allow_nan=False) + "\n"
    else:  # the report quotes the file and column names
        from ecompass.text import printable_lines
        out = printable_lines(to_text(report))
    _emit(args, out)
    return EXIT_OK if report["usable"] else EXIT_FAIL


def _run_validate(args: argparse.Namespace) -> int:
    from ecompass.scenarios import default_suite, load_suite
    from ecompass.validate import (Thresholds, command_calibration, command_ecompass,
                                   validate)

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
            raise InputError("--target runs the eCompass scenarios: not with --ecompass-cmd "
                             "or --only calibration")
        kinds = ("ecompass",)
        target_algo = target_ecompass(args.target or "m4f", args.target_cmd, args.target_image,
                                      args.timeout_s, source=args.source)
    progress = Progress("validate")
    try:
        rep = validate(
            ecompass=(target_algo if on_target else
                      command_ecompass(args.ecompass_cmd, args.timeout_s) if args.ecompass_cmd else None),
            calibration=(command_calibration(args.calibration_cmd, args.timeout_s)
                         if args.calibration_cmd else None),
            suite=suite, frame=args.frame, thresholds=thresholds, progress=progress, kinds=kinds,
            select=args.select, tags=args.tag,
            suite_name=(os.path.splitext(os.path.basename(args.suite))[0] or "suite")
            if args.suite else "default")
    finally:
        progress.close()
    if args.report is not None:
        from ecompass.csvio import write_output
        try:
            from ecompass.report import html_report
            page = html_report(rep)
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


def _run_export_vectors(args: argparse.Namespace) -> int:
    from ecompass.scenarios import default_suite, load_suite
    from ecompass.vectors import export_header

    suite = load_suite(args.suite) if args.suite else default_suite()
    match = [s for s in suite if s.name == args.scenario]
    if not match:
        raise InputError(f"--scenario: no scenario {args.scenario!r} "
                         f"(have {', '.join(s.name for s in suite if s.kind == 'ecompass')})")
    if match[0].kind != "ecompass":
        raise InputError(f"--scenario: {args.scenario!r} is a calibration scenario; "
                         "export-vectors writes eCompass scenarios")
    _emit(args, export_header(match[0], args.n))
    return EXIT_OK


def _one_line(text: str) -> str:
    """A message as one line, safe on a terminal (a file or scenario name may
    hold a newline or an escape sequence): ecompass.text.printable."""
    from ecompass.text import printable
    return printable(text)


#: The longest error line: a message quoting input (a header of 10^6
#: names) stays readable; its start says what is wrong.
MAX_MESSAGE_CHARS = 2000


def _cap(line: str) -> str:
    if len(line) <= MAX_MESSAGE_CHARS:
        return line
    return f"{line[:MAX_MESSAGE_CHARS]}... ({len(line) - MAX_MESSAGE_CHARS} more characters)"


def _standard_streams() -> tuple:
    """Start with descriptors 0, 1 and 2 open: a daemon or cron job may
    start with one closed, and a file opened later would take its number
    (diagnostics written into the output, or read as the input). A closed
    one becomes /dev/null, and sys.stdout/sys.stderr write to it (Python
    made them None: print(file=None) would write to stdout). Returns
    (stdin closed, stdout closed): main() refuses a command that reads or
    writes a closed one."""
    closed = []
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            closed.append(fd)
            null = os.open(os.devnull, os.O_RDONLY if fd == 0 else os.O_WRONLY)
            if null != fd:  # the lowest free number: fd itself, unless a lower one was taken
                os.dup2(null, fd)
                os.close(null)
    if sys.stdout is None:
        sys.stdout = open(1, "w", closefd=False)
    if sys.stderr is None:
        sys.stderr = open(2, "w", closefd=False)
    return 0 in closed or sys.stdin is None, 1 in closed


def _reads_stdin(args) -> bool:
    return "-" in (getattr(args, "input", None), getattr(args, "angles", None))


def _writes_stdout(args) -> bool:
    """Whether the command's result goes to standard output."""
    return getattr(args, "output", None) in (None, "-")


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``ecompass`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    stdin_closed, stdout_closed = _standard_streams()
    try:
        args = _build_parser().parse_args(_join_negative_lists(argv))
        if stdin_closed and _reads_stdin(args):
            raise InputError("<stdin>: standard input is closed")
        if stdout_closed and _writes_stdout(args):
            raise InputError("standard output is closed (give -o FILE)")
        status = args.run(args)
        _flush_notes(args)
        write_stdout("")  # the last flush: a closed pipe seen now keeps the status
        return status
    except InputError as exc:
        print(_cap(_one_line(f"ecompass: error: {exc}")), file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print("ecompass: error: not enough memory for this request", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # a stream piped into head: the reader has what it wanted
        quiet_stdout()
        return EXIT_OK
    except KeyboardInterrupt:
        print("ecompass: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # the last resort: a bug, never a traceback
        print(_one_line(f"ecompass: internal error: {type(exc).__name__}: {exc} (a bug: "
                        "please report it with the command line that caused it)"),
              file=sys.stderr)
        return EXIT_INTERNAL
