"""``calibrate --live``, the online engine (``OnlineCalibrator``, the
firmware's C code) fed sample by sample, with a display on a terminal, one
JSON line per new calibration off one, and the result sent back to the
board in MotionCal's packet (docs/live.md)."""

from __future__ import annotations

import collections
import json
import sys
import time

import numpy as np

from ecompass import _core, live_view, motioncal
from ecompass.errors import InputError
from ecompass.live_stream import command_parser
from ecompass.sources import LineParser, open_source
from ecompass.text import printable

#: The coverage map: the core's 100 regions that coverage_pct counts
#: (ec_magcal_coverage_map): bands of equal height in z (equal area on a
#: sphere, Archimedes) times equal longitude sectors.
MAP_BANDS, MAP_SECTORS = _core.EC_MAGCAL_COVERAGE_BANDS, _core.EC_MAGCAL_COVERAGE_SECTORS
#: Samples kept for the display's figures (dip spread, coverage).
KEEP = 4000
_DIRECTIONS = {
    (0, 1): "+x",
    (0, -1): "-x",
    (1, 1): "+y",
    (1, -1): "-y",
    (2, 1): "+z",
    (2, -1): "-z",
}


class Session:
    """What the live calibration has seen and decided, for the display and
    the final report."""

    def __init__(self, engine):
        self.engine = engine
        # the last KEEP samples (a deque: dropping the oldest costs nothing)
        self.mag: collections.deque[np.ndarray] = collections.deque(maxlen=KEEP)
        self.accel: collections.deque[np.ndarray | None] = collections.deque(maxlen=KEEP)
        self.best = None
        self.n_accepted = 0
        self.started = time.monotonic()
        self.first_sample: float | None = None
        self.sent = None  # the expected (Cal1, Cal2) echo of the last packet sent
        self.echo_ok: bool | None = None
        self.echo_problem: str | None = None
        self.echo_seen = set()
        self.refitted = False

    def add(self, s) -> bool:
        if s.mag is None or not np.all(np.isfinite(s.mag)):
            return False
        if self.first_sample is None:
            self.first_sample = time.monotonic()
        self.mag.append(s.mag)
        self.accel.append(s.accel)
        # the accelerometer (g) lets the engine's rounds use the aided fit,
        # so a board never turned upside down gets a calibration
        accepted = self.engine.update(s.mag, accel_g=s.accel)
        if accepted:
            self.best = self.refit() or self.engine.result
            self.n_accepted += 1
        return accepted

    def refit(self):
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

    def directions(self) -> np.ndarray:
        b = np.array(self.mag)
        if not len(b):
            return b.reshape(0, 3)
        c = self.best.apply(b) if self.best is not None else b - b.mean(axis=0)
        n = np.linalg.norm(c, axis=1, keepdims=True)
        return c / np.where(n > 0, n, 1.0)

    def coverage(self) -> np.ndarray:
        """The core's coverage regions the kept samples reach (b - V about
        the best calibration's V, before one about the samples' mean)."""
        b = np.ascontiguousarray(np.array(self.mag, dtype=np.float32).reshape(-1, 3))
        cal = None if self.best is None else self.best.as_record()
        _, words = _core.coverage_map(b, cal)
        r = np.arange(MAP_BANDS * MAP_SECTORS)
        return (np.array(words, dtype=np.uint64)[r // 32] >> (r % 32).astype(np.uint64)) & 1 == 1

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
        pairs = [(a, m) for a, m in zip(self.accel, self.mag) if a is not None]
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
        return dip["dip_std_deg"] if dip["n_static"] >= MIN_STATIC else None

    def echo(self, line: str) -> bool:
        hit = motioncal.parse_echo(line)
        if hit is None:
            return line.startswith(("Cal1:", "Cal2:"))  # a cut echo: not a sample either
        if self.sent is None:
            return True
        tag, vals = hit
        want = self.sent[0] if tag == "Cal1" else self.sent[1]
        if tag == "Cal1":
            vals, want = vals[6:], want[6:]  # MotionCal's sketches echo their own accel/gyro
        bad = motioncal.echo_mismatch(tag, vals, want)
        self.echo_seen.add(tag)
        if bad:
            self.echo_ok, self.echo_problem = False, bad
        elif self.echo_ok is not False and self.echo_seen == {"Cal1", "Cal2"}:
            self.echo_ok = True
        return True


def _json_line(result) -> str:
    from ecompass.jsontext import json_safe  # NaN/inf -> null at every depth

    return json.dumps(json_safe(result.to_dict()), separators=(",", ":"), allow_nan=False)


def _render(session: Session, parser: LineParser, source_name: str):
    from rich.panel import Panel
    from rich.table import Table
    from rich.text import Text

    st = session.engine.state
    t = Table.grid(padding=(0, 2))
    t.add_column(justify="right", style="bold")
    t.add_column()
    t.add_row("source", f"{source_name}: {parser.counts()}")
    t.add_row("samples kept", f"{st['n_stored']} of {st['n_updates']} fed")
    filled = session.coverage()
    rows = []
    for band in range(MAP_BANDS - 1, -1, -1):
        cells = filled[band * MAP_SECTORS : (band + 1) * MAP_SECTORS]
        rows.append("".join("#" if c else "." for c in cells))
    t.add_row("coverage", f"{int(filled.sum())}/{filled.size} regions\n" + "\n".join(rows))
    r = session.best
    if r is not None:
        t.add_row(
            "model",
            f"{r.model} elements, V = "
            + ", ".join(f"{v:.1f}" for v in r.hard_iron_ut)
            + f" uT, B = {r.field_ut:.1f} uT",
        )
        t.add_row("fit error", f"{r.fit_error_pct:.2f} %")
        sigma = r.heading_sigma_deg
        t.add_row("heading sigma", "unknown" if sigma is None else f"{sigma:.2f} deg")
        dip = session.dip_spread_deg()
        t.add_row("dip spread", "no accelerometer" if dip is None else f"{dip:.2f} deg")
        t.add_row("accepted", Text(f"yes ({session.n_accepted} so far)", style="green"))
    else:
        why = ", ".join(st["last_reasons"]) or "collecting"
        t.add_row("accepted", Text(f"not yet: {why}", style="yellow"))
    miss = session.missing()
    t.add_row(
        "next",
        "keep turning: the field has not pointed along " + ", ".join(miss)
        if miss
        else "coverage complete: hold on while it fits, or Ctrl-C to finish",
    )
    if session.echo_ok is not None:
        t.add_row(
            "board echo", "matches" if session.echo_ok else f"MISMATCH: {session.echo_problem}"
        )
    return Panel(t, title="ecompass calibrate --live")


def calibrate_live(args) -> int:
    """calibrate --live SOURCE: see docs/live.md."""
    from ecompass.exports import export
    from ecompass.online import OnlineCalibrator
    from ecompass.stdout import write_stdout

    if args.send is not None and args.serial is None:
        raise InputError("--send motioncal: needs --serial PORT (a file cannot take a packet)")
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
    session = Session(OnlineCalibrator(capacity=256))
    parser = command_parser(
        args, source.name, ("mag",), () if args.no_aided else ("accel",), on_line=session.echo
    )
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
                if session.add(s):
                    if args.send == "motioncal":
                        r = session.best
                        source.write(motioncal.packet(r.hard_iron_ut, r.field_ut, r.inv_soft_iron))
                        session.sent = motioncal.expected_echo(
                            r.hard_iron_ut, r.field_ut, r.inv_soft_iron
                        )
                        session.echo_ok, session.echo_seen = None, set()
                    if not tty and not write_stdout(_json_line(session.best) + "\n"):
                        ended = "standard output closed"  # the reader has what it wanted
            if ended == "standard output closed":
                break
            if view is not None:
                live_view.publish_calibrate(view, session)
            if live_display is not None and now - last_draw > 0.25:
                live_display.update(_render(session, parser, source.name))
                last_draw = now
            if (
                args.until_accepted
                and session.best is not None
                and (args.send is None or session.echo_ok is not None)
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
            live_display.update(_render(session, parser, source.name))
            live_display.stop()
        source.close()
    parser.check_decided(source.name)
    if session.best is not None and args.send is None:
        # every sample kept, not only those up to the last acceptance; with
        # --send the board holds the one sent, and the file must match it
        session.best = session.refit() or session.best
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

        write_output(args.output, lambda f: f.write(text))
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
    if args.send is not None:
        if session.echo_ok is False:
            print(
                f"ecompass: the board's echo differs from what was sent: {session.echo_problem}",
                file=sys.stderr,
            )
            return 1
        print(
            "ecompass: the board echoed the calibration back"
            if session.echo_ok
            else "ecompass: sent; the board did not echo it (Cal1:/Cal2:)",
            file=sys.stderr,
        )
    return 0
