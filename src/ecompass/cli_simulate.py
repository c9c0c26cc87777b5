"""The ``simulate`` command, its options beside its run."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ecompass import _core, cli_sensors
from ecompass.cli_common import EXIT_OK, command, counts_options, io_options
from ecompass.cli_types import floats, integer, nonneg, number
from ecompass.csvio import read_columns
from ecompass.errors import InputError
from ecompass.progress import Progress
from ecompass.simulation import MAX_N as MAX_SIMULATE_N
from ecompass.simulation import simulate

if TYPE_CHECKING:
    from ecompass.cli_common import Subcommands

#: EC_SIM_CONFIG_DEFAULT: the note's field and inclination when none is given.
_SIM = _core.SIM_CONFIG_DEFAULT


def add_simulate(sub: Subcommands) -> None:
    """The ``simulate`` command."""
    sim = command(
        sub,
        "simulate",
        "simulate accelerometer and magnetometer readings",
        "Simulate accelerometer (g) and magnetometer (uT) readings and their "
        "int16 counts for random or given orientations, with hard iron V and "
        "soft iron W (B_p = W R B_r + V, note eq. 25). Writes the project's "
        "CSV schema.",
        [
            "ecompass simulate --frame ned --n 1000 --seed 7 -o sim.csv",
            "ecompass simulate --frame win8 --n 500 --orientations uniform \\\n"
            "      --hard-iron-ut 30,-12,45 --soft-iron 1.1,0.05,0,0.05,0.9,0,0,0,1 \\\n"
            "      --mag-noise-ut 0.3",
            "ecompass simulate --frame android --angles poses.csv",
            "ecompass simulate --frame ned --motion vehicle --duration-s 60 --odr-hz 50 \\\n"
            "      --preset fxos8700cq --location 52.2,0.12 --mag-transient 30,4,0,15,5 "
            "-o drive.csv",
        ],
    )
    src = sim.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--n",
        type=integer(0, MAX_SIMULATE_N),
        metavar="N",
        help=f"number of random orientations, at most {MAX_SIMULATE_N}",
    )
    src.add_argument(
        "--angles",
        metavar="FILE.csv",
        help="given orientations: CSV with roll_deg,pitch_deg,yaw_deg ('-' = stdin)",
    )
    sim.add_argument(
        "--seed",
        type=integer(0, 2**64 - 1),
        default=0,
        help="seed of the generator, 0 <= S < 2**64 (default 0)",
    )
    sim.add_argument(
        "--orientations",
        choices=["euler", "uniform"],
        default="euler",
        help="euler: uniform per Euler angle (the note's sampling); "
        "uniform: Haar-uniform rotations (default euler)",
    )
    sim.add_argument(
        "--field-ut",
        type=number(0.0, 1e6, lo_open=True),
        default=None,
        metavar="B",
        help="geomagnetic field strength, uT, in (0, 1e6] (default 50)",
    )
    sim.add_argument(
        "--inclination-deg",
        type=number(-90.0, 90.0),
        default=None,
        metavar="D",
        help="inclination, deg in [-90, 90]; negative = south (default 50)",
    )
    sim.add_argument(
        "--hard-iron-ut", default="0,0,0", metavar="X,Y,Z", help="hard iron V, uT (default 0,0,0)"
    )
    sim.add_argument(
        "--soft-iron",
        default=None,
        metavar="W00,W01,...,W22",
        help="soft iron W, 9 numbers row by row (default identity)",
    )
    cli_sensors.add_motion_options(sim, src)
    counts_options(sim)
    sim.add_argument(
        "--accel-noise-g",
        type=nonneg,
        default=0.0,
        metavar="S",
        help="accelerometer noise sigma, g (default 0)",
    )
    sim.add_argument(
        "--mag-noise-ut",
        type=nonneg,
        default=0.0,
        metavar="S",
        help="magnetometer noise sigma, uT (default 0)",
    )
    sim.add_argument(
        "--accel-hal",
        metavar="MAP",
        help="simulate a misaligned accelerometer: its columns (accel_*_g and "
        "counts) are its own channels, product axis i = MAP[i], e.g. "
        "+y,-x,+z; the angles stay the device's",
    )
    sim.add_argument("--mag-hal", metavar="MAP", help="the same for the magnetometer")
    cli_sensors.add_options(sim)
    cli_sensors.add_disturbance_options(sim)
    io_options(sim, None, "OUT.csv")
    sim.set_defaults(run=_run_simulate)


def _run_simulate(args: argparse.Namespace) -> int:
    kwargs = dict(
        field_ut=_SIM["field_ut"] if args.field_ut is None else args.field_ut,
        inclination_deg=_SIM["inclination_deg"]
        if args.inclination_deg is None
        else args.inclination_deg,
        hard_iron_ut=floats(args.hard_iron_ut, 3, "--hard-iron-ut"),
        soft_iron=None if args.soft_iron is None else floats(args.soft_iron, 9, "--soft-iron"),
        counts_per_g=args.counts_per_g,
        counts_per_ut=args.counts_per_ut,
        accel_noise_g=args.accel_noise_g,
        mag_noise_ut=args.mag_noise_ut,
        accel_hal=args.accel_hal,
        mag_hal=args.mag_hal,
    )
    kwargs.update(cli_sensors.models(args))
    progress = Progress("simulate")
    try:
        sim = cli_sensors.simulate_motion(args, kwargs)
        if sim is None and args.angles is not None:
            cols = read_columns(args.angles, ["roll_deg", "pitch_deg", "yaw_deg"])
            if len(cols["roll_deg"]) == 0:
                raise InputError(f"{args.angles}: no data rows")
            sim = simulate(
                args.frame,
                roll_deg=cols["roll_deg"],
                pitch_deg=cols["pitch_deg"],
                yaw_deg=cols["yaw_deg"],
                seed=args.seed,
                progress=progress,
                **kwargs,
            )
        elif sim is None:
            sim = simulate(
                args.frame,
                n=args.n,
                seed=args.seed,
                orientations=args.orientations,
                progress=progress,
                **kwargs,
            )
        progress.close()
        write_progress = Progress("write") if args.output not in (None, "-") else None
        sim.to_csv(args.output, progress=write_progress)
        if write_progress:
            write_progress.close()
    finally:
        progress.close()
    return EXIT_OK
