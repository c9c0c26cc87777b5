"""The ``simulate`` options of the sensor error models (ecompass.sensors);
kept out of cli.py so that the command's parser stays readable."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ecompass import motion, presets
from ecompass.cli_types import nonneg, number_list, positive
from ecompass.errors import InputError, install_hint
from ecompass.geomag import MODEL, GeoField, cli_field
from ecompass.sensors import SensorModel

if TYPE_CHECKING:
    from ecompass.cli_common import Subcommands
    from ecompass.simulation import Simulation

# (option prefix, unit suffix of the option names, unit shown in help,
#  density unit and its factor to output units)
_SENSORS = (("accel", "g", "g", "ug/sqrt(Hz)", 1e-6), ("mag", "ut", "uT", "uT/sqrt(Hz)", 1.0))

#: Options that take comma lists (a leading '-' is a negative number).
LIST_OPTIONS = tuple(
    f"--{s}-{o}" for s, u, *_ in _SENSORS for o in (f"bias-{u}", "scale-error", "misalignment")
) + ("--location", "--linear-accel", "--mag-transient", "--hard-iron-step")

# --option: (motion.Disturbance kind, numbers it takes, metavar, help)
_DISTURBANCES = {
    "--linear-accel": (
        "linear",
        5,
        "START_S,DURATION_S,X,Y,Z",
        "a linear acceleration: X,Y,Z g (reference frame, added to the "
        "accelerometer reading) from START_S for DURATION_S; a vehicle's "
        "acceleration or braking, several short ones a hand shake",
    ),
    "--mag-transient": (
        "transient",
        5,
        "START_S,DURATION_S,X,Y,Z",
        "an external field X,Y,Z uT (reference frame; a passing car, a steel "
        "desk), raised-cosine over DURATION_S from START_S",
    ),
    "--hard-iron-step": (
        "hard-iron-step",
        4,
        "START_S,X,Y,Z",
        "a step in hard iron X,Y,Z uT (device frame; a motor switching on) from START_S to the end",
    ),
}


_nonneg, _positive, _list = nonneg, positive, number_list


def add_options(parser: argparse.ArgumentParser) -> None:
    """The sensor error options of ``simulate`` (docs/simulation.md, sensor errors)."""
    grp = parser.add_argument_group(
        "sensor errors (all zero by default; applied in the order of docs/simulation.md)"
    )
    add_location_options(
        parser, "B and the inclination (replacing --field-ut and --inclination-deg)"
    )
    grp.add_argument(
        "--preset",
        metavar="NAME[:RANGE]",
        help="a part's datasheet figures for its sensors ('ecompass presets' "
        "lists them); the counts use its sensitivity",
    )
    grp.add_argument("--accel-preset", metavar="NAME[:RANGE]", help="the same, accelerometer only")
    grp.add_argument("--mag-preset", metavar="NAME[:RANGE]", help="the same, magnetometer only")
    grp.add_argument(
        "--odr-hz",
        type=_positive,
        default=100.0,
        metavar="F",
        help="output data rate for the noise densities and bias walks (default 100)",
    )
    for s, u, shown, dens, _ in _SENSORS:
        grp.add_argument(
            f"--{s}-bias-{u}", type=_list(3), metavar="X,Y,Z", help=f"{s} bias, {shown}"
        )
        grp.add_argument(
            f"--{s}-scale-error",
            type=_list(3),
            metavar="X,Y,Z",
            help=f"{s} scale-factor error per axis, fraction (gain 1 + s, s > -1)",
        )
        grp.add_argument(
            f"--{s}-misalignment",
            type=_list(9),
            metavar="M00,...,M22",
            help=f"{s} misalignment / cross-axis matrix M, row by row",
        )
        grp.add_argument(
            f"--{s}-noise-density",
            type=_nonneg,
            metavar="D",
            help=f"{s} white noise density, {dens} (RMS = D sqrt(ODR/2))",
        )
        grp.add_argument(
            f"--{s}-bias-walk",
            type=_nonneg,
            default=0.0,
            metavar="Q",
            help=f"{s} bias random walk, {shown}/sqrt(s)",
        )
        grp.add_argument(
            f"--{s}-lsb-{u}",
            type=_nonneg,
            default=0.0,
            metavar="L",
            help=f"{s} resolution (quantisation step), {shown}; 0 = none",
        )
        grp.add_argument(
            f"--{s}-range-{u}",
            type=_nonneg,
            default=0.0,
            metavar="R",
            help=f"{s} full-scale range +-R, {shown}, saturated and flagged; 0 = none",
        )


def models(args: argparse.Namespace) -> dict[str, Any]:
    """accel_sensor and mag_sensor (and, with a preset, the counts scales) for
    simulate() from the parsed options; explicit options win over a preset."""
    # simulate()'s keyword arguments, whose types differ by name
    out: dict[str, Any] = {
        **presets.simulate_kwargs(args.preset, args.accel_preset, args.mag_preset, args.odr_hz)
    }
    field = cli_field(args.location, args.date, sys.stderr)
    if field is not None:
        for option, given in (
            ("--field-ut", args.field_ut),
            ("--inclination-deg", args.inclination_deg),
        ):
            if given is not None:  # one source for each figure, as calibrate and inspect
                raise InputError(f"give {option} or --location, not both")
        out.update(field_ut=field.field_ut, inclination_deg=field.inclination_deg)
    for s, u, _, _, factor in _SENSORS:

        def get(name: str, s: str = s) -> Any:  # an option's value, of its own type
            return getattr(args, f"{s}_{name}".replace("-", "_"))

        base = out.get(f"{s}_sensor") or SensorModel()
        density = get("noise_density")
        mis = get("misalignment")
        model = SensorModel(
            bias=get(f"bias_{u}") or (0.0, 0.0, 0.0),
            scale_error=get("scale_error") or (0.0, 0.0, 0.0),
            misalignment=None if mis is None else [mis[0:3], mis[3:6], mis[6:9]],
            noise_density=base.noise_density if density is None else density * factor,
            bias_walk=get("bias_walk"),
            lsb=get(f"lsb_{u}") or base.lsb,
            range=get(f"range_{u}") or base.range,
            odr_hz=args.odr_hz,
        )

        def label(what: str, s: str = s, u: str = u) -> str:
            return f"--{s}-" + {
                "bias": f"bias-{u}",
                "noise": "noise-density",
                "lsb": f"lsb-{u}",
                "range": f"range-{u}",
            }.get(what, what.replace("_", "-"))

        model.params(f"--{s}", label)
        out[f"{s}_sensor"] = model
    return out


def add_presets_command(sub: Subcommands, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``ecompass presets``: the datasheet table (ecompass.presets)."""
    cmd = command(
        sub,
        "presets",
        "list the datasheet presets of --preset",
        "Parts, ranges, sensitivities and noise densities read from their "
        "datasheets (cited per part; docs/presets.md).",
        [
            "ecompass presets",
            "ecompass simulate --frame ned --n 100 --preset fxos8700cq:4g --odr-hz 100",
        ],
        frame=False,
    )
    cmd.set_defaults(run=lambda args: print(presets.table()) or 0)


def add_location_options(parser: argparse.ArgumentParser, gives: str) -> None:
    """--location and --date: the WMM2025 field (ecompass.geomag)."""
    parser.add_argument(
        "--location",
        metavar="LAT,LON[,ALT_KM]",
        help=f"a place (geodetic deg, km above the ellipsoid): WMM2025 gives {gives}"
        f"; needs pygeomag: {install_hint('geo')}",
    )
    parser.add_argument(
        "--date",
        metavar="YYYY-MM-DD",
        help="the date of the field at --location (default today); outside "
        "2025-2030 it is extrapolated, with a warning",
    )


def reference_field(args: argparse.Namespace, option: str, dest: str) -> GeoField | None:
    """calibrate's and inspect's field of --location/--date, refused beside
    the option it replaces (``option``, parsed into ``dest``)."""
    field = cli_field(args.location, args.date, sys.stderr)
    if field is not None and getattr(args, dest) is not None:
        raise InputError(f"give {option} or --location, not both")
    return field


def describe(field: GeoField) -> str:
    """One line of the model's figures, for stderr."""
    return (
        f"{MODEL} ({field.decimal_year:.3f}): B {field.field_ut:.2f} uT, inclination "
        f"{field.inclination_deg:.2f} deg, declination {field.declination_deg:.2f} deg"
    )


def declination(args: argparse.Namespace) -> float | None:
    """heading's declination: --declination-deg, or WMM2025's at --location."""
    field = cli_field(args.location, args.date, sys.stderr)
    if field is None:
        given: float | None = args.declination_deg  # --declination-deg's type
        return given
    if args.declination_deg is not None:
        raise InputError("give --declination-deg or --location, not both")
    return field.declination_deg


def add_motion_options(
    parser: argparse.ArgumentParser, group: argparse._MutuallyExclusiveGroup
) -> None:
    """--motion KIND (with --n and --angles, one of them) and --duration-s."""
    group.add_argument(
        "--motion",
        choices=motion.KINDS,
        type=str.lower,
        help="a seeded trajectory at --odr-hz (docs/simulation.md, motion); "
        "the CSV gains a t_s column",
    )
    parser.add_argument(
        "--duration-s",
        type=_positive,
        default=60.0,
        metavar="T",
        help="length of the --motion trajectory, s (default 60)",
    )
    parser.add_argument(
        "--hold-s",
        type=_positive,
        default=3.0,
        metavar="T",
        help="six-pose: seconds per pose (default 3)",
    )


def add_disturbance_options(parser: argparse.ArgumentParser) -> None:
    """--linear-accel, --mag-transient, --hard-iron-step (with --motion)."""
    grp = parser.add_argument_group(
        "disturbances (with --motion; each may be repeated; flagged per sample in a "
        "'disturbed' column: 1 linear acceleration, 2 magnetic transient, 4 hard-iron step)"
    )
    for option, (_, count, metavar, text) in _DISTURBANCES.items():
        grp.add_argument(option, type=_list(count), action="append", metavar=metavar, help=text)


def disturbances(args: argparse.Namespace) -> list[motion.Disturbance]:
    """The motion.Disturbance list of the options, each checked and named."""
    out: list[motion.Disturbance] = []
    for option, (kind, count, _, _) in _DISTURBANCES.items():
        for values in getattr(args, option[2:].replace("-", "_")) or ():
            start, rest = values[0], values[1:]
            duration = rest.pop(0) if count == 5 else 1.0
            d = motion.Disturbance(kind, start, tuple(rest), duration_s=duration)
            try:
                d.check()
            except InputError as exc:
                raise InputError(
                    f"{option} {','.join(f'{v:g}' for v in values)}: {str(exc).split(': ', 1)[-1]}"
                ) from None
            out.append(d)
    if out and args.motion is None:
        raise InputError("disturbances need --motion (a time base)")
    return out


def simulate_motion(args: argparse.Namespace, kwargs: dict[str, Any]) -> Simulation | None:
    """The Simulation of --motion, or None without it."""
    found = disturbances(args)
    if args.motion is None:
        return None
    tr = motion.trajectory(
        args.motion,
        duration_s=args.duration_s,
        odr_hz=args.odr_hz,
        seed=args.seed,
        frame=args.frame,
        hold_s=args.hold_s,
    )
    sim: Simulation = motion.simulate(tr, found, seed=args.seed, **kwargs)
    return sim
