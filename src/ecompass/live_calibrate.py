"""``calibrate --live``, the online engine (``OnlineCalibrator``, the
firmware's C code) fed sample by sample, with a display on a terminal, one
JSON line per new calibration off one, and the result sent back to the
board in MotionCal's packet (docs/live.md)."""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from typing import TYPE_CHECKING, TextIO, TypedDict

import numpy as np
from numpy.typing import NDArray

from ecompass import _core, live_view, motioncal
from ecompass.errors import InputError
from ecompass.live_stream import command_parser
from ecompass.sources import LineParser, Sample, Source, open_source
from ecompass.text import printable

if TYPE_CHECKING:
    from rich.panel import Panel

    from ecompass.magcal import CalibrationResult
    from ecompass.online import OnlineCalibrator

#: The coverage map: the core's 100 regions that coverage_pct counts
#: (ec_magcal_coverage_map): bands of equal height in z (equal area on a
#: sphere, Archimedes) times equal longitude sectors.
MAP_BANDS, MAP_SECTORS = _core.EC_MAGCAL_COVERAGE_BANDS, _core.EC_MAGCAL_COVERAGE_SECTORS
#: Samples kept for the display's figures (dip spread, coverage).
KEEP = 4000
#: Arrival times kept for the line rate: about 2.5 s at 100 Hz.
RATE_WINDOW = 256
#: A newly accepted calibration is sent again only when it moves the
#: calibrated field's direction of some kept sample by more than this, deg
#: (the core's EC_MAGCAL_RESEND_MIN_CHANGE_DEG, magcal.h says why).
RESEND_DEG = _core.EC_MAGCAL_RESEND_MIN_CHANGE_DEG
#: With --send-once, how long the session waits for the board's echo of
#: the one packet it sends on stopping (a board that echoes answers in
#: milliseconds; one that does not is reported as not echoing).
ECHO_WAIT_S = 3.0
ACCEPTED_MESSAGE = "accepted: you can stop now, or keep turning to refine"
_DIRECTIONS = {
    (0, 1): "+x",
    (0, -1): "-x",
    (1, 1): "+y",
    (1, -1): "-y",
    (2, 1): "+z",
    (2, -1): "-z",
}


class CalibrationValues(TypedDict):
    """A calibration as plain values: V (uT), W^-1 (3 x 3 rows), B (uT)."""

    hard_iron_ut: list[float]
    inv_soft_iron: list[list[float]]
    field_ut: float


class Snapshot(TypedDict):
    """What the live session shows (Session.snapshot), as plain values;
    a figure that is not known yet is None."""

    samples: int
    rate_hz: float | None
    elapsed_s: float
    bad_lines: int
    other_lines: int
    #: regions of the core's 100 that any sample has reached: never falls
    coverage_seen_pct: float
    #: the seen regions, bit r of the row-major band x sector map (band 0 at z = -1)
    coverage_seen: list[bool]
    gaps_pct: float | None
    variance_pct: float | None
    wobble_pct: float | None
    fit_error_pct: float | None
    accepted: bool
    n_accepted: int
    n_sent: int
    message: str
    calibration: CalibrationValues | None
    heading_deg: float | None
    roll_deg: float | None
    pitch_deg: float | None
    #: what the last packet sent carries, as the float32 the board holds
    sent: CalibrationValues | None


def _finite(x: float | None) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def _f32(v: float) -> float:
    """v as the float32 a packet holds."""
    return float(np.float32(v))


def calibration_values(cal: CalibrationResult) -> CalibrationValues:
    return {
        "hard_iron_ut": [float(v) for v in cal.hard_iron_ut],
        "inv_soft_iron": [[float(v) for v in row] for row in cal.inv_soft_iron],
        "field_ut": float(cal.field_ut),
    }


def packet_values(cal: CalibrationResult) -> CalibrationValues:
    """The calibration as MotionCal's packet carries it: float32, W^-1
    symmetric from its six distinct entries (motioncal.packet)."""
    w = np.asarray(cal.inv_soft_iron, dtype=np.float64).reshape(3, 3)
    sym = [[w[0, 0], w[0, 1], w[0, 2]], [w[0, 1], w[1, 1], w[1, 2]], [w[0, 2], w[1, 2], w[2, 2]]]
    return {
        "hard_iron_ut": [_f32(v) for v in cal.hard_iron_ut],
        "inv_soft_iron": [[_f32(v) for v in row] for row in sym],
        "field_ut": _f32(cal.field_ut),
    }


def direction_change_deg(
    a: CalibrationResult, b: CalibrationResult, mag_ut: NDArray[np.float64]
) -> float:
    """The largest angle between the calibrated field directions that ``a``
    and ``b`` give to the same raw reading, over ``mag_ut`` (n, 3), deg
    (ec_magcal_direction_change_deg); inf when no sample has a direction."""
    st, deg = _core.direction_change_deg(
        np.ascontiguousarray(mag_ut, dtype=np.float32),
        {"hard_iron_ut": a.hard_iron_ut, "inv_soft_iron": np.ravel(a.inv_soft_iron)},
        {"hard_iron_ut": b.hard_iron_ut, "inv_soft_iron": np.ravel(b.inv_soft_iron)},
    )
    return deg if st == _core.EC_OK else float("inf")


class Session:
    """What the live calibration has seen and decided, for the display and
    the final report."""

    def __init__(self, engine: OnlineCalibrator, frame: str = "ned"):
        self.engine = engine
        self.frame = frame
        # the last KEEP samples (a deque: dropping the oldest costs nothing)
        self.mag: collections.deque[NDArray[np.float64]] = collections.deque(maxlen=KEEP)
        self.accel: collections.deque[NDArray[np.float64] | None] = collections.deque(maxlen=KEEP)
        self.arrivals: collections.deque[float] = collections.deque(maxlen=RATE_WINDOW)
        self.best: CalibrationResult | None = None
        self.n_accepted = 0
        self.n_fed = 0
        self.started = time.monotonic()
        self.first_sample: float | None = None
        self.parser: LineParser | None = None  # its counts, for the display
        # the regions ever reached, and how many of the samples fed they include
        self.seen = np.zeros(MAP_BANDS * MAP_SECTORS, dtype=bool)
        self._seen_upto = 0
        self._seen_with: CalibrationResult | None = None  # the calibration they were seen with
        self.sent_cal: CalibrationResult | None = None  # the last calibration sent
        self.n_sent = 0
        # the expected (Cal1, Cal2) echo of the last packet sent, and of the one before
        self.sent: tuple[list[float], list[float]] | None = None
        self.sent_before: tuple[list[float], list[float]] | None = None
        self.echo_ok: bool | None = None
        self.echo_problem: str | None = None
        self.echo_seen: set[str] = set()
        self.refitted = False

    def add(self, s: Sample) -> bool:
        if s.mag is None or not np.all(np.isfinite(s.mag)):
            return False
        now = time.monotonic()
        if self.first_sample is None:
            self.first_sample = now
        self.arrivals.append(now)
        self.n_fed += 1
        self.mag.append(s.mag)
        self.accel.append(s.accel)
        # the accelerometer (g) lets the engine's rounds use the aided fit,
        # so a board never turned upside down gets a calibration
        accepted = bool(self.engine.update(s.mag, accel_g=s.accel))
        if accepted:
            self.update_seen()  # the samples so far, about the centre they were seen with
            self.best = self.refit() or self.engine.result
            self.n_accepted += 1
        return accepted

    def refit(self) -> CalibrationResult | None:
        """The one-shot fit (aided when every kept sample has an
        accelerometer) of the kept samples, when it is accepted. The engine
        decides when coverage suffices; its 256-sample buffer and float32
        fits are a firmware's budget, the host keeps up to KEEP samples."""
        from ecompass.magcal import calibrate

        if not self.mag:
            return None
        accel = None
        if all(a is not None for a in self.accel):
            accel = np.array(self.accel)
        r = calibrate(np.array(self.mag), accel=accel)
        if not r.accepted:
            return None
        self.refitted = True
        return r

    def _kept(self) -> NDArray[np.float64]:
        return np.array(self.mag, dtype=np.float64).reshape(-1, 3)

    def directions(self) -> NDArray[np.float64]:
        b = self._kept()
        if not len(b):
            return b
        c = self.best.apply(b) if self.best is not None else b - b.mean(axis=0)
        n = np.linalg.norm(c, axis=1, keepdims=True)
        return c / np.where(n > 0, n, 1.0)

    def _regions(
        self, b: NDArray[np.float64], centre_ut: NDArray[np.float64] | None
    ) -> NDArray[np.bool_]:
        """The core's coverage regions the samples ``b`` reach: about the best
        calibration's V, before one about ``centre_ut`` (None: their mean)."""
        b32 = np.ascontiguousarray(b, dtype=np.float32).reshape(-1, 3)
        cal: dict[str, NDArray[np.float32]] | None = None
        if self.best is not None:
            cal = self.best.as_record()
        elif centre_ut is not None:
            cal = {
                "hard_iron_ut": np.asarray(centre_ut, dtype=np.float32),
                "inv_soft_iron": np.eye(3, dtype=np.float32).reshape(9),
            }
        # the core takes None for "no calibration yet" (ec_magcal_coverage_map's NULL)
        _, words = _core.coverage_map(b32, cal)
        r = np.arange(MAP_BANDS * MAP_SECTORS)
        bits = np.array(words, dtype=np.uint64)[r // 32] >> (r % 32).astype(np.uint64)
        out: NDArray[np.bool_] = (bits & np.uint64(1)) == 1
        return out

    def coverage(self) -> NDArray[np.bool_]:
        """The core's coverage regions the kept samples reach (b - V about
        the best calibration's V, before one about the samples' mean)."""
        return self._regions(self._kept(), None)

    def update_seen(self) -> None:
        """Add the regions the samples fed since the last call reach (about
        the best calibration's V, before one about the kept samples' mean)
        to those ever seen; after a new calibration, those every kept sample
        reaches about its V. A sample dropped from the kept ones before a
        call is not counted: the session calls this on every chunk read
        and on each acceptance."""
        new = min(self.n_fed - self._seen_upto, len(self.mag))
        if self.best is not self._seen_with:
            # a new calibration: the kept samples again, about its V, so that
            # every region the kept samples reach is among those seen
            new, self._seen_with = len(self.mag), self.best
        self._seen_upto = self.n_fed
        if new <= 0:
            return
        kept = self._kept()
        centre = kept.mean(axis=0)
        self.seen |= self._regions(kept[-new:], centre)

    def missing(self) -> list[str]:
        """The axis directions (of the calibrated field, in the sensor's
        frame) no recent sample came near."""
        d = self.directions()
        if not len(d):
            return ["all"]
        out = []
        for (axis, sign), name in _DIRECTIONS.items():
            if not np.any(sign * d[:, axis] > 0.8):
                out.append(name)
        return out

    def dip_spread_deg(self) -> float | None:
        """The static dip spread under the best calibration: the core's
        static test and dip figures (ecompass.dip_figures); None without
        enough static samples for the figure to mean anything."""
        from ecompass.magcal import MIN_STATIC, dip_figures

        if self.best is None:
            return None
        pairs = [(a, m) for a, m in zip(self.accel, self.mag, strict=True) if a is not None]
        if len(pairs) < MIN_STATIC:
            return None
        try:
            dip = dip_figures(
                np.array([p[0] for p in pairs]),
                np.array([p[1] for p in pairs]),
                calibration=self.best,
            )
        except InputError:  # no static sample
            return None
        if dip["n_static"] < MIN_STATIC:
            return None
        return _finite(dip["dip_std_deg"])

    def message(self) -> str:
        """The one line that says what to do now."""
        if self.best is not None:
            return ACCEPTED_MESSAGE
        miss = self.missing()
        if miss:
            return "keep turning: the field has not pointed along " + ", ".join(miss)
        why = ", ".join(self.engine.state["last_reasons"]) or "collecting"
        return f"keep turning: every axis direction reached; not accepted yet ({why})"

    def attitude(self) -> tuple[float | None, float | None, float | None]:
        """(heading, roll, pitch) of the last sample, deg, by the core's
        eCompass in the session's frame: heading under the best calibration
        (None before one), roll and pitch from the accelerometer (None
        without one)."""
        from ecompass.compass import attitude

        if not self.mag or self.accel[-1] is None:
            return None, None, None
        att = attitude(self.frame, self.accel[-1], self.mag[-1], calibration=self.best)
        heading = _finite(float(att.heading_deg)) if self.best is not None else None
        return heading, _finite(float(att.roll_deg)), _finite(float(att.pitch_deg))

    def rate_hz(self) -> float | None:
        """Samples a second over the last RATE_WINDOW arrivals."""
        if len(self.arrivals) < 2 or self.arrivals[-1] <= self.arrivals[0]:
            return None
        return (len(self.arrivals) - 1) / (self.arrivals[-1] - self.arrivals[0])

    def snapshot(self) -> Snapshot:
        """What the session shows now, as plain values (docs/live.md). The
        four figures are the best calibration's, as the core measured them
        on the samples it fitted (gaps = 100 - coverage_pct); before one,
        the gaps of the kept samples about their mean, the others None."""
        self.update_seen()
        r = self.best
        if r is not None:
            gaps = _finite(None if r.coverage_pct is None else 100.0 - r.coverage_pct)
            variance, wobble = _finite(r.field_spread_pct), _finite(r.wobble_pct)
            fit_error = _finite(r.fit_error_pct)
        else:
            gaps = 100.0 - 100.0 * float(self.coverage().mean()) if self.mag else None
            variance = wobble = fit_error = None
        heading, roll, pitch = self.attitude()
        parser = self.parser
        return {
            "samples": self.n_fed,
            "rate_hz": self.rate_hz(),
            "elapsed_s": time.monotonic() - self.started,
            "bad_lines": 0 if parser is None else parser.n_malformed,
            "other_lines": 0 if parser is None else parser.n_skipped,
            "coverage_seen_pct": 100.0 * float(self.seen.mean()),
            "coverage_seen": [bool(x) for x in self.seen],
            "gaps_pct": gaps,
            "variance_pct": variance,
            "wobble_pct": wobble,
            "fit_error_pct": fit_error,
            "accepted": r is not None,
            "n_accepted": self.n_accepted,
            "n_sent": self.n_sent,
            "message": self.message(),
            "calibration": None if r is None else calibration_values(r),
            "heading_deg": heading,
            "roll_deg": roll,
            "pitch_deg": pitch,
            "sent": None if self.sent_cal is None else packet_values(self.sent_cal),
        }

    def needs_sending(self, cal: CalibrationResult) -> bool:
        """True when ``cal`` should go to the board: nothing sent yet, or it
        moves some kept sample's calibrated direction by more than RESEND_DEG
        from the last one sent."""
        if self.sent_cal is None:
            return True
        return direction_change_deg(self.sent_cal, cal, self._kept()) > RESEND_DEG

    def send(self, source: Source, cal: CalibrationResult) -> None:
        """MotionCal's packet of ``cal`` to the board; its echo is checked
        against it from now on."""
        v, b, w = cal.hard_iron_ut, cal.field_ut, cal.inv_soft_iron
        source.write(motioncal.packet(v, b, w))
        self.sent_cal, self.n_sent = cal, self.n_sent + 1
        self.sent_before, self.sent = self.sent, motioncal.expected_echo(v, b, w)
        self.echo_ok, self.echo_problem, self.echo_seen = None, None, set()

    def echo(self, line: str) -> bool:
        hit = motioncal.parse_echo(line)
        if hit is None:
            return line.startswith(("Cal1:", "Cal2:"))  # a cut echo: not a sample either
        if self.sent is None:
            return True
        tag, vals = hit
        k = 0 if tag == "Cal1" else 1
        skip = 6 if tag == "Cal1" else 0  # MotionCal's sketches echo their own accel/gyro
        bad = motioncal.echo_mismatch(tag, vals[skip:], self.sent[k][skip:])
        if (
            bad
            and self.sent_before is not None
            and motioncal.echo_mismatch(tag, vals[skip:], self.sent_before[k][skip:]) is None
        ):
            return True  # the echo of the packet before, still on its way
        self.echo_seen.add(tag)
        if bad:
            self.echo_ok, self.echo_problem = False, bad
        elif self.echo_ok is not False and self.echo_seen == {"Cal1", "Cal2"}:
            self.echo_ok = True
        return True


def _json_line(result: CalibrationResult, sent: bool | None = None) -> str:
    from ecompass.jsontext import json_safe  # NaN/inf -> null at every depth

    d = result.to_dict()
    if sent is not None:
        d["sent"] = sent
    return json.dumps(json_safe(d), separators=(",", ":"), allow_nan=False)


def _fmt(x: float | None, unit: str, digits: int = 2) -> str:
    return "not known yet" if x is None else f"{x:.{digits}f}{unit}"


def coverage_map_text(filled: NDArray[np.bool_], seen: NDArray[np.bool_]) -> list[str]:
    """The coverage map as text: a header of azimuths, then one row per
    band of the field direction's z (the core's bands, equal area), top
    band (the field pointing up, +z) first, one column per 36 deg sector
    of azimuth atan2(y, x), labelled by its centre: ``#`` a region the kept
    samples reach, ``+`` one reached before and no longer among them, ``.``
    one never reached."""
    w = 5
    rows = ["  z of field" + "".join(f"{-162 + 36 * k:>{w}d}" for k in range(MAP_SECTORS))]
    for band in range(MAP_BANDS - 1, -1, -1):
        lo, hi = -1.0 + 2.0 * band / MAP_BANDS, -1.0 + 2.0 * (band + 1) / MAP_BANDS
        cells = "".join(
            f"{'#' if filled[k] else '+' if seen[k] else '.':>{w}}"
            for k in range(band * MAP_SECTORS, (band + 1) * MAP_SECTORS)
        )
        side = "  up" if band == MAP_BANDS - 1 else "  down" if band == 0 else ""
        rows.append(f"{lo:+.1f}..{hi:+.1f}" + cells + side)
    return rows


def _render(session: Session, source_name: str) -> Panel:
    from rich.panel import Panel
    from rich.table import Table
    from rich.text import Text

    snap = session.snapshot()
    st = session.engine.state
    t = Table.grid(padding=(0, 2))
    t.add_column(justify="right", style="bold")
    t.add_column()
    rate = snap["rate_hz"]
    t.add_row(
        "source",
        f"{source_name}: {snap['samples']} samples in {snap['elapsed_s']:.0f} s, "
        f"{'rate not known yet' if rate is None else f'{rate:.0f} lines/s'}, "
        f"{snap['bad_lines']} bad lines, {snap['other_lines']} other lines",
    )
    t.add_row("samples kept", f"{st['n_stored']} of {st['n_updates']} fed (engine)")
    filled = session.coverage()
    t.add_row(
        "coverage",
        f"seen {snap['coverage_seen_pct']:.0f} % of {filled.size} regions "
        f"(never falls); kept samples reach {int(filled.sum())}\n"
        + "\n".join(coverage_map_text(filled, session.seen))
        + "\nrows: z of the field's direction (+z up); columns: its azimuth, deg"
        "\n# reached by the kept samples, + reached earlier, . never reached",
    )
    if session.accel and session.accel[-1] is None:
        t.add_row("attitude", "no accelerometer in the lines: no heading, roll or pitch")
    else:
        heading, roll, pitch = snap["heading_deg"], snap["roll_deg"], snap["pitch_deg"]
        t.add_row(
            "attitude",
            f"heading {'after a calibration' if heading is None else f'{heading:.1f} deg'} "
            f"({session.frame}), roll {_fmt(roll, ' deg', 1)}, pitch {_fmt(pitch, ' deg', 1)}",
        )
    t.add_row(
        "figures",
        f"gaps {_fmt(snap['gaps_pct'], ' %', 1)}, variance {_fmt(snap['variance_pct'], ' %')}, "
        f"wobble {_fmt(snap['wobble_pct'], ' %')}, fit error {_fmt(snap['fit_error_pct'], ' %')}",
    )
    r = session.best
    if r is not None:
        t.add_row(
            "model",
            f"{r.model} elements, V = "
            + ", ".join(f"{v:.1f}" for v in r.hard_iron_ut)
            + f" uT, B = {r.field_ut:.1f} uT",
        )
        sigma = r.heading_sigma_deg
        t.add_row("heading sigma", "unknown" if sigma is None else f"{sigma:.2f} deg")
        dip = session.dip_spread_deg()
        if dip is not None:
            t.add_row("dip spread", f"{dip:.2f} deg")
        else:
            has_accel = any(a is not None for a in session.accel)
            t.add_row("dip spread", "too few static samples" if has_accel else "no accelerometer")
        t.add_row(
            "calibrations",
            f"{snap['n_accepted']} accepted by the engine so far"
            + (f", {snap['n_sent']} sent to the board" if session.sent_cal is not None else ""),
        )
        t.add_row("status", Text(snap["message"], style="bold green"))
    else:
        why = ", ".join(st["last_reasons"]) or "collecting"
        t.add_row("accepted", Text(f"not yet: {why}", style="yellow"))
        t.add_row("status", Text(snap["message"], style="yellow"))
    sent = session.sent_cal
    if sent is not None:
        t.add_row(
            "board holds",
            "V = "
            + ", ".join(f"{v:.1f}" for v in sent.hard_iron_ut)
            + f" uT, B = {sent.field_ut:.1f} uT"
            + (
                ": the latest"
                if sent is r
                else f": later ones moved no direction by more than {RESEND_DEG} deg, not sent"
            ),
        )
    if session.echo_ok is not None:
        t.add_row(
            "board echo", "matches" if session.echo_ok else f"MISMATCH: {session.echo_problem}"
        )
    return Panel(t, title="ecompass calibrate --live")


def _wait_echo(session: Session, source: Source, parser: LineParser) -> None:
    """Read the board until it has echoed the packet just sent, or for at
    most ECHO_WAIT_S; the samples read meanwhile are counted, not fitted
    (the calibration sent is the one written)."""
    end = time.monotonic() + ECHO_WAIT_S
    for chunk in source.chunks(0.05):
        for _ in parser.feed(chunk):  # the echo lines reach session.echo; no more fitting
            pass
        if session.echo_ok is not None or time.monotonic() > end:
            return


def calibrate_live(args: argparse.Namespace) -> int:
    """calibrate --live SOURCE: see docs/live.md."""
    from ecompass.exports import export
    from ecompass.online import OnlineCalibrator
    from ecompass.stdout import write_stdout

    send_once = bool(getattr(args, "send_once", False))
    if send_once and args.send is None:
        args.send = "motioncal"  # --send-once is --send motioncal, sent on stopping
    if args.send is not None and args.serial is None:
        flag = "--send-once" if send_once else "--send motioncal"
        raise InputError(f"{flag}: needs --serial PORT (a file cannot take a packet)")
    if args.sensor != "mag":  # the online engine is the magnetometer's
        raise InputError(
            f"--live: --sensor {args.sensor}: the live session calibrates the "
            "magnetometer; fit the accelerometer from a log (calibrate --sensor "
            "accel LOG)"
        )
    if args.output not in (None, "-"):
        from ecompass.csvio import check_output

        check_output(args.output)  # now, not after a whole session
    tty = sys.stdout.isatty()
    live_display = None
    if tty:
        from ecompass.sources import require

        require("rich")
    source = open_source(args.input, args.serial, args.baud)
    session = Session(OnlineCalibrator(capacity=256), frame=args.frame)
    parser = command_parser(
        args, source.name, ("mag",), () if args.no_aided else ("accel",), on_line=session.echo
    )
    session.parser = parser
    sending = args.send == "motioncal"
    view = live_view.open_view(source.name) if args.view else None
    ended = "end of input"
    try:
        if tty:
            from rich.console import Console
            from rich.live import Live

            live_display = Live(console=Console(), refresh_per_second=4, transient=False)
            live_display.start()
        last_draw = 0.0
        for chunk in source.chunks(0.05):
            now = time.monotonic()
            if (
                session.first_sample is None
                and args.timeout_s is not None
                and now - session.started > args.timeout_s
            ):
                if not parser.decided and parser.line_no:
                    raise InputError(parser.unknown_format_message())
                raise InputError(f"{source.name}: no sample within --timeout-s {args.timeout_s:g}")
            for s in parser.feed(chunk):
                if not session.add(s):
                    continue
                best = session.best
                assert best is not None  # an acceptance sets it
                sent = None
                if sending and not send_once:
                    sent = session.needs_sending(best)
                    if sent:
                        session.send(source, best)
                elif sending:
                    sent = False
                if not tty and not write_stdout(_json_line(best, sent) + "\n"):
                    ended = "standard output closed"  # the reader has what it wanted
            session.update_seen()
            if ended == "standard output closed":
                break
            if view is not None:
                live_view.publish_calibrate(view, session)
            if live_display is not None and now - last_draw > 0.25:
                live_display.update(_render(session, source.name))
                last_draw = now
            if (
                args.until_accepted
                and session.best is not None
                and (not sending or send_once or session.echo_ok is not None)
            ):
                ended = "accepted"
                break
            if (
                args.until_accepted
                and args.timeout_s is not None
                and now - session.started > args.timeout_s
            ):
                ended = f"--timeout-s {args.timeout_s:g} passed"
                break
        else:
            if source.closed_by_peer:
                ended = "the board went away (the port closed)"
            for s in parser.finish():
                session.add(s)
    except KeyboardInterrupt:
        ended = "interrupted"
    finally:
        if live_display is not None:
            live_display.update(_render(session, source.name))
            live_display.stop()
        if not (send_once and session.best is not None):
            source.close()
    parser.check_decided(source.name)
    unsent = None
    if session.best is not None and (not sending or send_once):
        # every sample kept, not only those up to the last acceptance
        session.best = session.refit() or session.best
    if sending and not send_once and session.sent_cal is not None:
        # the board holds the last calibration sent: the file is that one
        session.best = session.sent_cal
    if send_once and session.best is not None:
        try:
            if source.closed_by_peer:
                unsent = "the board went away before it could be sent"
            else:
                try:
                    session.send(source, session.best)
                    _wait_echo(session, source, parser)
                except KeyboardInterrupt:
                    pass  # a second Ctrl-C: stop waiting for the echo
                except InputError as exc:
                    unsent = str(exc)
        finally:
            source.close()
        if not tty and unsent is None:
            write_stdout(_json_line(session.best, True) + "\n")
    if view is not None:
        live_view.finish_calibrate(view, session, ended)
    counts = parser.counts()
    best = session.best
    if best is None:
        print(
            printable(
                f"ecompass: {source.name}: {ended}; {counts}; no calibration accepted "
                f"({', '.join(session.engine.state['last_reasons']) or 'too few samples'}); "
                "nothing written"
            ),
            file=sys.stderr,
        )
        return 1
    text = export(best, args.format)
    if args.output is not None and args.output != "-":
        from ecompass.csvio import write_output

        def write(f: TextIO) -> None:
            f.write(text)

        write_output(args.output, write)
    elif tty or args.output == "-":
        write_stdout(text)
    sigma = best.heading_sigma_deg
    print(
        printable(
            f"ecompass: {source.name}: {ended}; {counts}; model {best.model} accepted, "
            f"fit error {best.fit_error_pct:.2f} %, heading sigma "
            f"{'unknown' if sigma is None else f'{sigma:.2f} deg'}"
        ),
        file=sys.stderr,
    )
    if sending:
        if unsent is not None:
            print(printable(f"ecompass: not sent to the board: {unsent}"), file=sys.stderr)
            return 1
        if session.echo_ok is False:
            print(
                f"ecompass: the board's echo differs from what was sent: {session.echo_problem}",
                file=sys.stderr,
            )
            return 1
        print(
            f"ecompass: {session.n_sent} packet{'s' if session.n_sent != 1 else ''} sent; "
            + (
                "the board echoed the calibration back"
                if session.echo_ok
                else "the board did not echo it (Cal1:/Cal2:)"
            ),
            file=sys.stderr,
        )
    return 0
