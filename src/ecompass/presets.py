"""Datasheet presets for common accelerometers and magnetometers.

Every figure here was read from the datasheet named with it (title, revision,
table or section) or, where only a driver gives it, from the driver source
named with it (repository, path, commit); docs/presets.md repeats the table,
says which figure comes from where, and a test checks that the two agree.
Figures no source read gives are None and left out of the simulation (the
note's defaults stay).

A preset sets, per sensor and range: the counts per unit (the part's
sensitivity), the full-scale range (saturated and flagged), the LSB
(= 1 / sensitivity, so the float readings are quantised like the counts)
and the white-noise density at ``--odr-hz``. Offset and scale *tolerances*
are listed but not applied: a tolerance is the spread of a population, not
the error of one part (pass them as ``--*-bias-*`` / ``--*-scale-error``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TypedDict

from ecompass.errors import InputError
from ecompass.sensors import SensorModel


@dataclass(frozen=True)
class Range:
    """One full-scale setting, in g (accelerometer) or uT (magnetometer)."""

    full_scale: float | None  # +- full scale
    counts_per_unit: float | None  # sensitivity, counts/g or counts/uT
    noise_density: float | None  # g/sqrt(Hz) or uT/sqrt(Hz)
    offset_tol: tuple[float, float, float] | None = None  # zero-level tolerance per axis
    scale_tol: float | None = None  # sensitivity tolerance, fraction
    cross_axis: float | None = None  # cross-axis sensitivity, fraction


@dataclass(frozen=True)
class Part:
    name: str
    maker: str
    source: str  # datasheet title, revision, table
    accel: dict[str, Range] = field(default_factory=dict)  # first = default range
    mag: dict[str, Range] = field(default_factory=dict)


_G = 100.0  # uT per gauss
_MG, _MGAUSS = 1e-3, 0.1  # g per mg, uT per mgauss


def _per_lsb(
    table: Iterable[tuple[float, float]], suffix: str, fs_unit: float, lsb_unit: float
) -> dict[str, Range]:
    """Ranges from (full scale, size of an LSB) pairs as a datasheet or driver
    prints them, e.g. (2, 0.061) in g and mg/LSB."""
    return {f"{fs:g}{suffix}": Range(fs * fs_unit, 1 / (lsb * lsb_unit), None) for fs, lsb in table}


PRESETS: dict[str, Part] = {
    p.name: p
    for p in (
        Part(
            "fxos8700cq",
            "NXP",
            "FXOS8700CQ 6-axis sensor with integrated linear accelerometer and magnetometer, "
            "data sheet Rev. 8, 25 April 2017: section 2 (ranges, ADC resolution, noise "
            "densities at 200 Hz / 100 Hz bandwidth); sensitivity 0.244 mg/LSB and 0.1 uT/LSB "
            "not in the text read: the note's 4096 counts/g and 10 counts/uT (docs/presets.md)",
            accel={
                "2g": Range(2.0, 4096.0, 126e-6),
                "4g": Range(4.0, 2048.0, 126e-6),
                "8g": Range(8.0, 1024.0, 126e-6),
            },
            mag={"1200ut": Range(1200.0, 10.0, 0.1)},
        ),
        Part(
            "mpu6050",
            "InvenSense",
            "MPU-6000/MPU-6050 Product Specification PS-MPU-6000A-00, Revision 3.4, 08/19/2013: "
            "section 6.2 Accelerometer Specifications (noise density given for AFS_SEL=0 only)",
            accel={
                "2g": Range(2.0, 16384.0, 400e-6, (0.050, 0.050, 0.080), 0.03, 0.02),
                "4g": Range(4.0, 8192.0, None, (0.050, 0.050, 0.080), 0.03, 0.02),
                "8g": Range(8.0, 4096.0, None, (0.050, 0.050, 0.080), 0.03, 0.02),
                "16g": Range(16.0, 2048.0, None, (0.050, 0.050, 0.080), 0.03, 0.02),
            },
        ),
        Part(
            "hmc5883l",
            "Honeywell",
            "3-Axis Digital Compass IC HMC5883L data sheet (revision not printed in the copy "
            "read): Configuration Register B gain table (recommended field range, LSb/gauss)",
            mag={
                f"{r:g}ga": Range(r * _G, gain / _G, None)
                for r, gain in (
                    (0.88, 1370),
                    (1.3, 1090),
                    (1.9, 820),
                    (2.5, 660),
                    (4.0, 440),
                    (4.7, 390),
                    (5.6, 330),
                    (8.1, 230),
                )
            },
        ),
        Part(
            "lis3mdl",
            "ST",
            "LIS3MDL datasheet DocID024204 Rev 4, May 2015: Table 3 Magnetic characteristics "
            "(sensitivity per full scale, LSB/gauss; +-8/12/16 gauss cross-checked against ST's "
            "driver constants, docs/presets.md)",
            mag={
                "4ga": Range(4 * _G, 6842 / _G, None),
                "8ga": Range(8 * _G, 3421 / _G, None),
                "12ga": Range(12 * _G, 2281 / _G, None),
                "16ga": Range(16 * _G, 1711 / _G, None),
            },
        ),
        Part(
            "ak8963",
            "AKM",
            "AK8963 3-axis Electronic Compass MS1356-E-02, 2013/10: section 1 Features and "
            "Table 8.3 Measurement data format (+-4912 uT)",
            mag={"16bit": Range(4912.0, 1 / 0.15, None), "14bit": Range(4912.0, 1 / 0.6, None)},
        ),
        Part(
            "ak09916",
            "AKM",
            "AK09916 3-axis Electronic Compass 015007392-E-02, 2015/12: section 2 Features "
            "(0.15 uT/LSB typ., 16-bit); range not read",
            mag={"16bit": Range(None, 1 / 0.15, None)},
        ),
        Part(
            "bmm150",
            "Bosch",
            "BMM150 Geomagnetic Sensor data sheet BST-BMM150-DS001-01, revision 1.0, April 2013: "
            "Key features (range +-1300 uT x, y and +-2500 uT z; resolution ~0.3 uT); one range "
            "per sensor in the model, so none is applied",
            mag={"default": Range(None, 1 / 0.3, None)},
        ),
        # ST's sensitivities below are the constants of ST's own drivers: the
        # datasheet text read gave only the ranges (SparkFun's LSM9DS1 library
        # calls the same constants Table 3's typical values). LSM303AGR's
        # accelerometer in high-resolution (12-bit) mode: counts are the 12-bit
        # value (the register's left-justified word / 16).
        Part(
            "lsm303agr",
            "ST",
            "LSM303AGR datasheet DocID027765 Rev 9, September 2016: Features (+-2/4/8/16 g, "
            "+-50 gauss); sensitivities (high-resolution mode 0.98/1.95/3.9/11.72 mg/LSB, "
            "1.5 mgauss/LSB) from ST's driver STMicroelectronics/STMems_Standard_C_drivers "
            "lsm303agr_STdC/driver/lsm303agr_reg.c, commit 2b991ee, not the datasheet's table",
            accel=_per_lsb(((2, 0.98), (4, 1.95), (8, 3.9), (16, 11.72)), "g", 1.0, _MG),
            mag=_per_lsb(((50, 1.5),), "ga", _G, _MGAUSS),
        ),
        Part(
            "lsm9ds1",
            "ST",
            "LSM9DS1 datasheet DocID025715 Rev 3, March 2015: Features (+-2/4/8/16 g, "
            "+-4/8/12/16 gauss); sensitivities (0.061/0.122/0.244/0.732 mg/LSB, "
            "0.14/0.29/0.43/0.58 mgauss/LSB) from ST's driver STMicroelectronics/"
            "STMems_Standard_C_drivers lsm9ds1_STdC/driver/lsm9ds1_reg.c, commit 2b991ee, "
            "the same as sparkfun/SparkFun_LSM9DS1_Arduino_Library src/SparkFunLSM9DS1.cpp, "
            "commit 1250153, which gives them as Table 3's typical values (Table 3 not read)",
            accel=_per_lsb(((2, 0.061), (4, 0.122), (8, 0.244), (16, 0.732)), "g", 1.0, _MG),
            mag=_per_lsb(((4, 0.14), (8, 0.29), (12, 0.43), (16, 0.58)), "ga", _G, _MGAUSS),
        ),
        Part(
            "qmc5883l",
            "QST",
            "QMC5883L Datasheet 1.0 (QST, revision 1.0): features (+-8 gauss field range, "
            "16-bit, 2 milli-gauss field resolution); the +-2 gauss range and the "
            "sensitivities (12000 and 3000 LSB/gauss) from the Linux driver torvalds/linux "
            "drivers/iio/magnetometer/qmc5883l.c, commit 67f8bc8 (scales 83333 and 333333 "
            "ngauss/LSB), as libdriver/qmc5883l src/driver_qmc5883l.c, commit 42e304d",
            mag={"2ga": Range(2 * _G, 12000 / _G, None), "8ga": Range(8 * _G, 3000 / _G, None)},
        ),
        # No MMC5983MA datasheet text could be read: its 18-bit sensitivity is
        # the Linux driver's scale, its +-8 gauss range the vendor's page. The
        # int16 counts columns clip (and flag) its 163.84 counts/uT at +-200 uT.
        Part(
            "mmc5983ma",
            "MEMSIC",
            "MMC5983MA: no datasheet text read; 18-bit sensitivity 16384 counts/gauss from the "
            "Linux driver torvalds/linux drivers/iio/magnetometer/mmc5983.c, commit b212829 "
            "(scale 61035 ngauss/LSB); +-8 gauss full scale from SparkFun's "
            "sparkfun/SparkFun_MMC5983MA_Magnetometer_Arduino_Library README.md, commit 21a369a",
            mag={"18bit": Range(8 * _G, 16384 / _G, None)},
        ),
    )
}

#: Parts of the issue's list with no figure read from a source (left out, not invented).
NOT_FOUND: tuple[str, ...] = ()


def _lookup(spec: str, kind: str | None, option: str) -> tuple[Part, dict[str, Range]]:
    name, _, rng = spec.strip().lower().partition(":")
    part = PRESETS.get(name)
    if part is None:
        raise InputError(f"{option}: unknown preset {name!r} (known: {', '.join(PRESETS)})")
    tables = {"accel": part.accel, "mag": part.mag}
    kinds = [kind] if kind else [k for k in ("accel", "mag") if tables[k]]
    if kind and not tables[kind]:
        raise InputError(
            f"{option}: {part.name} has no {'accelerometer' if kind == 'accel' else 'magnetometer'}"
        )
    chosen: dict[str, str] = {}  # sensor kind: range name
    if rng:
        owners = [k for k in kinds if rng in tables[k]]
        if not owners:
            known = sorted({r for k in kinds for r in tables[k]})
            raise InputError(
                f"{option}: {part.name} has no range {rng!r} (known: {', '.join(known)})"
            )
        chosen[owners[0]] = rng
    for k in kinds:
        chosen.setdefault(k, next(iter(tables[k])))
    return part, {k: tables[k][r] for k, r in chosen.items()}


class SensorModels(TypedDict, total=False):
    """The sensor models of simulation.simulate() that presets set."""

    accel_sensor: SensorModel
    mag_sensor: SensorModel


class SimulateKwargs(SensorModels, total=False):
    """The keyword arguments of simulation.simulate() that presets set."""

    counts_per_g: float
    counts_per_ut: float


def simulate_kwargs(
    preset: str | None = None,
    accel_preset: str | None = None,
    mag_preset: str | None = None,
    odr_hz: float = 100.0,
    names: tuple[str, str, str] = ("--preset", "--accel-preset", "--mag-preset"),
) -> SimulateKwargs:
    """counts_per_g / counts_per_ut and accel_sensor / mag_sensor for simulate();
    errors name the three presets as ``names`` (the CLI's options by default)."""
    ranges: dict[str, Range] = {}
    for spec, kind, option in zip(
        (preset, accel_preset, mag_preset), (None, "accel", "mag"), names, strict=True
    ):
        if spec is not None:
            ranges.update(_lookup(spec, kind, option)[1])
    out: SimulateKwargs = {}
    for kind, r in ranges.items():
        model = SensorModel(
            noise_density=r.noise_density,
            odr_hz=odr_hz,
            lsb=0.0 if r.counts_per_unit is None else 1.0 / r.counts_per_unit,
            range=r.full_scale or 0.0,
        )
        if kind == "accel":
            if r.counts_per_unit is not None:
                out["counts_per_g"] = r.counts_per_unit
            out["accel_sensor"] = model
        else:
            if r.counts_per_unit is not None:
                out["counts_per_ut"] = r.counts_per_unit
            out["mag_sensor"] = model
    return out


def table() -> str:
    """The presets as text, one line per part and range (``ecompass presets``)."""
    lines = ["part        sensor  range    full scale   counts/unit   noise density"]
    for p in PRESETS.values():
        for kind, unit, dens in (("accel", "g", "ug/sqrt(Hz)"), ("mag", "uT", "uT/sqrt(Hz)")):
            for rname, r in getattr(p, kind).items():
                fs = "-" if r.full_scale is None else f"+-{r.full_scale:g} {unit}"
                cpu = "-" if r.counts_per_unit is None else f"{r.counts_per_unit:.6g}/{unit}"
                nd = (
                    "-"
                    if r.noise_density is None
                    else (f"{r.noise_density * (1e6 if kind == 'accel' else 1):g} {dens}")
                )
                lines.append(f"{p.name:<11} {kind:<7} {rname:<8} {fs:<12} {cpu:<13} {nd}")
        lines.append(f"  source: {p.source}")
    if NOT_FOUND:
        lines.append("not found in a datasheet (left out): " + ", ".join(NOT_FOUND))
    return "\n".join(lines)
