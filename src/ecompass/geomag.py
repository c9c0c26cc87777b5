"""The geomagnetic field by place and date: the World Magnetic Model 2025
through pygeomag.

pygeomag (MIT, pure Python, no dependencies) carries NOAA's WMM2025
coefficient file; it is an optional extra (``pip install 'ecompass[geo]'``)
because the note's own mode types B and delta by hand and the core needs
nothing but NumPy. Without it, ``geomag`` raises InputError with that one
line. The model is valid from 2025.0 to 2030.0 and from -1 to 850 km above
the WGS 84 ellipsoid; dates outside still compute (the secular variation
extrapolated) but warn with :class:`ModelValidityWarning`.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import math
import numbers
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, TextIO

from ecompass.errors import InputError, install_hint

if TYPE_CHECKING:
    from pygeomag.geomag import GeoMag

MODEL = "WMM2025"
VALID_FROM, VALID_UNTIL = 2025.0, 2030.0
MIN_ALT_KM, MAX_ALT_KM = -1.0, 850.0

DateLike = None | str | float | _dt.date


class ModelValidityWarning(UserWarning):
    """The date lies outside the model's 5-year validity."""


@dataclass(frozen=True)
class GeoField:
    """The main field at a place and date (WMM2025)."""

    field_ut: float  # total intensity F
    inclination_deg: float  # I, positive down (northern hemisphere)
    declination_deg: float  # D, east positive
    ned_ut: tuple[float, float, float]  # (X north, Y east, Z down)
    horizontal_ut: float  # H
    decimal_year: float
    valid: bool  # date inside the model's validity


_MODEL_CACHE: list[GeoMag] = []  # one loaded coefficient set per process (loading parses the file)


def _model() -> GeoMag:
    if not _MODEL_CACHE:
        try:
            from pygeomag import GeoMag
        except ImportError:
            raise InputError(
                f"the geomagnetic model needs pygeomag: {install_hint('geo')}"
            ) from None
        _MODEL_CACHE.append(GeoMag(coefficients_file="wmm/WMM_2025.COF"))
    return _MODEL_CACHE[0]


#: Years accepted, 1900 to 2100 whole (decimal years below MAX_YEAR + 1): the
#: model extrapolates its secular variation outside its 5 years (with a
#: warning); beyond these it would be centuries.
MIN_YEAR, MAX_YEAR = 1900, 2100
_ISO_DATE = re.compile(r"[0-9]{4}-[0-9]{2}-[0-9]{2}")


def decimal_year(date: object) -> float:
    """YYYY-MM-DD, a datetime.date or a decimal year, in the years MIN_YEAR
    to MAX_YEAR; None is today (UTC)."""
    where = f"date: expected YYYY-MM-DD or a decimal year, in the years {MIN_YEAR}-{MAX_YEAR}"
    if date is None:
        date = _dt.datetime.now(_dt.timezone.utc).date()
    if isinstance(date, str):
        # Only YYYY-MM-DD: Python 3.11's fromisoformat also reads 20260101
        # and 2026-W01-1, 3.10's does not.
        text = date.strip()
        try:
            if not _ISO_DATE.fullmatch(text):
                raise ValueError(text)
            date = _dt.date.fromisoformat(text)
        except ValueError:
            raise InputError(f"date: expected YYYY-MM-DD, got {date!r}") from None
    if isinstance(date, _dt.datetime):
        date = date.date()
    if isinstance(date, _dt.date):
        if not MIN_YEAR <= date.year <= MAX_YEAR:  # and year + 1 stays a date
            raise InputError(f"{where}, got {date.isoformat()}")
        start = _dt.date(date.year, 1, 1)
        days = (_dt.date(date.year + 1, 1, 1) - start).days
        year = date.year + (date - start).days / days
    elif isinstance(date, bool) or not isinstance(date, numbers.Real):
        raise InputError(f"{where}, got {date!r:.40}")
    else:
        try:
            year = float(date)
        except OverflowError:  # an int beyond float
            raise InputError(f"{where}, got an integer beyond a float") from None
    if not (math.isfinite(year) and MIN_YEAR <= year < MAX_YEAR + 1):
        raise InputError(
            f"{where}, got {date.isoformat() if isinstance(date, _dt.date) else repr(date):.40}"
        )
    return year


def coordinate(value: object, lo: float, hi: float, name: str, unit: str) -> float:
    from ecompass._arrays import real_scalar

    x = real_scalar(value, name)  # strings, complex, bools and 10**400 refused by name
    if not (math.isfinite(x) and lo <= x <= hi):
        raise InputError(f"{name}: must lie in [{lo:g}, {hi:g}] {unit}, got {value!r}")
    return x


def geomag(
    lat_deg: float, lon_deg: float, *, alt_km: float = 0.0, date: DateLike = None
) -> GeoField:
    """WMM2025 field at geodetic latitude/longitude (deg), height above the
    WGS 84 ellipsoid (km) and date (YYYY-MM-DD, datetime.date, decimal year;
    None = today). Warns (ModelValidityWarning) outside 2025.0-2030.0.

    >>> f = geomag(43, 93, alt_km=65, date=2025.0)   # a NOAA test point
    >>> round(f.declination_deg, 2), round(f.inclination_deg, 2)
    (0.5, 64.1)
    """
    lat = coordinate(lat_deg, -90.0, 90.0, "latitude", "deg")
    lon = coordinate(lon_deg, -180.0, 360.0, "longitude", "deg")
    alt = coordinate(alt_km, MIN_ALT_KM, MAX_ALT_KM, "altitude", "km")
    year = decimal_year(date)
    valid = VALID_FROM <= year <= VALID_UNTIL
    if not valid:
        warnings.warn(
            f"{year:.3f} is outside {MODEL}'s validity ({VALID_FROM:g}-{VALID_UNTIL:g}): "
            "the field is extrapolated",
            ModelValidityWarning,
            stacklevel=2,
        )
    r = _model().calculate(
        lat, lon if lon <= 180.0 else lon - 360.0, alt, year, allow_date_outside_lifespan=True
    )
    return GeoField(
        field_ut=r.f / 1000.0,
        inclination_deg=r.i,
        declination_deg=r.d,
        ned_ut=(r.x / 1000.0, r.y / 1000.0, r.z / 1000.0),
        horizontal_ut=r.h / 1000.0,
        decimal_year=year,
        valid=valid,
    )


def parse_location(text: str) -> tuple[float, float, float]:
    """LAT,LON[,ALT_KM] of the CLI's --location."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3):
        raise InputError(f"--location: expected LAT,LON[,ALT_KM], got {text!r}")

    def text_coord(part: str, lo: float, hi: float, name: str, unit: str) -> float:
        try:
            value = float(part)
        except ValueError:
            raise InputError(f"{name}: expected a number, got {part!r:.40}") from None
        return coordinate(value, lo, hi, name, unit)

    lat = text_coord(parts[0], -90.0, 90.0, "--location latitude", "deg")
    lon = text_coord(parts[1], -180.0, 360.0, "--location longitude", "deg")
    alt = (
        text_coord(parts[2], MIN_ALT_KM, MAX_ALT_KM, "--location altitude", "km")
        if len(parts) == 3
        else 0.0
    )
    return lat, lon, alt


def cli_field(location: str | None, date: str | None, stderr: TextIO) -> GeoField | None:
    """The field of --location/--date, a validity warning as one stderr line."""
    if location is None:
        if date is not None:
            raise InputError("--date needs --location")
        return None
    lat, lon, alt = parse_location(location)
    if date is not None:
        try:
            decimal_year(date)
        except InputError as exc:
            raise InputError(f"--{exc}") from None
    with warnings_to(stderr):
        return geomag(lat, lon, alt_km=alt, date=date)


@contextlib.contextmanager
def warnings_to(stderr: TextIO) -> Iterator[None]:
    """ModelValidityWarnings inside, each as one 'ecompass: warning:' line."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelValidityWarning)
        try:
            yield
        finally:
            for w in caught:
                if issubclass(w.category, ModelValidityWarning):
                    print(f"ecompass: warning: {w.message}", file=stderr)
                else:  # anything else goes on as it would have
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
