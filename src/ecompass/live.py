"""The streaming commands: ``heading`` row by row as the input arrives, and
``calibrate --live``: the online engine (``OnlineCalibrator``, the firmware's
C code) fed sample by sample, with a display on a terminal, one JSON line
per new calibration off one, and the result sent back to the board in
MotionCal's packet (docs/live.md)."""
from __future__ import annotations

import collections
import json
import sys
import time
from typing import Deque, List, Optional

import numpy as np

from ecompass import _core, logs, motioncal
from ecompass.errors import InputError
from ecompass.sources import LineParser, open_source
from ecompass.text import printable

#: The coverage map: the core's 100 regions that coverage_pct counts
#: (ec_magcal_coverage_map): bands of equal height in z (equal area on a
#: sphere, Archimedes) times equal longitude sectors.
MAP_BANDS, MAP_SECTORS = _core.EC_MAGCAL_COVERAGE_BANDS, _core.EC_MAGCAL_COVERAGE_SECTORS
#: Samples kept for the display's figures (dip spread, coverage).
KEEP = 4000
_DIRECTIONS = {(0, 1): "+x", (0, -1): "-x", (1, 1): "+y", (1, -1): "-y", (2, 1): "+z",
               (2, -1): "-z"}


def _parser(args, source_name, need, optional=(), on_line=None) -> LineParser:
    return LineParser(source_name, need=need, optional=optional, on_line=on_line,
                      options=logs.command_options(args))


def stream_heading(args, declination_deg=None, status_names=None) -> int:
    """heading, one output row per input row, flushed as it arrives;
    status_names labels the solver's statuses (default STATUS_NAMES)."""
    from ecompass.accelcal import as_accel_calibration
    from ecompass.calibration import as_calibration

    cal = as_calibration(args.calibration)
    acal = as_accel_calibration(args.accel_calibration) if args.accel_calibration else None
    source = open_source(args.input, getattr(args, "serial", None), getattr(args, "baud", 115200))
    parser = _parser(args, source.name, ("accel", "mag"))
    parser.strict = args.serial is None  # a file or pipe keeps the file contract (docs/cli.md)
    names = ["roll_deg", "pitch_deg", "yaw_deg", "heading_deg", "inclination_deg", "field_ut"]
    out = sys.stdout
    started = False
    try:
        for chunk in source.chunks():
            started = _heading_rows(out, parser.feed(chunk), parser, names, started, cal, acal,
                                    args.frame, declination_deg, status_names)
        started = _heading_rows(out, parser.finish(), parser, names, started, cal, acal,
                                args.frame, declination_deg, status_names)
    except BrokenPipeError:  # the reader has what it wanted; a bad row already read still counts
        parser._raise_deferred()
        raise
    finally:
        source.close()
    parser.check_decided(source.name)
    if not started:  # no row: the header alone, as from the whole file
        out.write(",".join(_heading_header(parser, names, declination_deg)) + "\n")
        out.flush()
    if parser.n_malformed or parser.n_skipped:
        print(printable(f"ecompass: {source.name}: {parser.counts()}"), file=sys.stderr)
    return 0


def _heading_header(parser, names, declination_deg) -> List[str]:
    """heading's output columns: the time as named, the angles, the true
    heading with a declination, the status."""
    from ecompass.csvio import csv_field
    return (([csv_field(parser.time_name)] if parser.time_name else []) + names
            + (["true_heading_deg"] if declination_deg is not None else []) + ["status"])


def _heading_rows(out, samples, parser, names, started, cal, acal, frame,
                  declination_deg, status_names=None) -> bool:
    """The rows of the samples that arrived together, solved in one call."""
    from ecompass.compass import STATUS_NAMES, attitude
    from ecompass.csvio import FLOAT32_FMT

    if not samples:
        return started
    status_names = status_names or STATUS_NAMES
    att = attitude(frame, np.array([s.accel for s in samples]),
                   np.array([s.mag for s in samples]), calibration=cal,
                   declination_deg=declination_deg, accel_calibration=acal)
    cols = names + (["true_heading_deg"] if att.true_heading_deg is not None else [])
    if not started:
        out.write(",".join(_heading_header(parser, names, declination_deg)) + "\n")
    values = [np.asarray(getattr(att, n)).reshape(-1).tolist() for n in cols]
    names_ = np.asarray(status_names, dtype=object)[np.asarray(att.status).reshape(-1)]
    status = logs.heading_status(names_, np.array([s.saturated for s in samples])).tolist()
    lines = []
    for i, s in enumerate(samples):
        row = ([s.time_text] if parser.time_name else []) + [FLOAT32_FMT % v[i] for v in values]
        lines.append(",".join(row + [status[i]]) + "\n")
    out.write("".join(lines))
    out.flush()
    return True


class Session:
    """What the live calibration has seen and decided, for the display and
    the final report."""

    def __init__(self, engine):
        self.engine = engine
        # the last KEEP samples (a deque: dropping the oldest costs nothing)
        self.mag: Deque[np.ndarray] = collections.deque(maxlen=KEEP)
        self.accel: Deque[Optional[np.ndarray]] = collections.deque(maxlen=KEEP)
        self.best = None
        self.n_accepted = 0
        self.started = time.monotonic()
        self.first_sample: Optional[float] = None
        self.sent = None  # the expected (Cal1, Cal2) echo of the last packet sent
        self.echo_ok: Optional[bool] = None
        self.echo_problem: Optional[str] = None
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

    def missing(self) -> List[str]:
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

    def dip_spread_deg(self) -> Optional[float]:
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
            dip = dip_figures(np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs]),
                              calibration=self.best)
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
        cells = filled[band * MAP_SECTORS:(band + 1) * MAP_SECTORS]
        rows.append("".join("#" if c else "." for c in cells))
    t.add_row("coverage", f"{int(filled.sum())}/{filled.size} regions\n" + "\n".join(rows))
    r = session.best
    if r is not None:
        t.add_row("model", f"{r.model} elements, V = "
                  + ", ".join(f"{v:.1f}" for v in r.hard_iron_ut) + f" uT, B = {r.field_ut:.1f} uT")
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
    t.add_row("next", "keep turning: the field has not pointed along " + ", ".join(miss)
              if miss else "coverage complete: hold on while it fits, or Ctrl-C to finish")
    if session.echo_ok is not None:
        t.add_row("board echo", "matches" if session.echo_ok else f"MISMATCH: {session.echo_problem}")
    return Panel(t, title="ecompass calibrate --live")


def calibrate_live(args) -> int:
    """calibrate --live SOURCE: see docs/live.md."""
    from ecompass.stdout import write_stdout
    from ecompass.exports import export
    from ecompass.online import OnlineCalibrator

    if args.send is not None and args.serial is None:
        raise InputError("--send motioncal: needs --serial PORT (a file cannot take a packet)")
    if args.sensor != "mag":  # the online engine is the magnetometer's
        raise InputError(f"--live: --sensor {args.sensor}: the live session calibrates the "
                         "magnetometer; fit the accelerometer from a log (calibrate --sensor "
                         "accel LOG)")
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
    parser = _parser(args, source.name, ("mag",), () if args.no_aided else ("accel",),
                     on_line=session.echo)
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
            if session.first_sample is None and args.timeout_s is not None and \
                    now - session.started > args.timeout_s:
                if not parser.decided and parser.line_no:
                    raise InputError(parser.unknown_format_message())
                raise InputError(f"{source.name}: no sample within --timeout-s {args.timeout_s:g}")
            for s in parser.feed(chunk):
                if session.add(s):
                    if args.send == "motioncal":
                        r = session.best
                        source.write(motioncal.packet(r.hard_iron_ut, r.field_ut, r.inv_soft_iron))
                        session.sent = motioncal.expected_echo(r.hard_iron_ut, r.field_ut,
                                                               r.inv_soft_iron)
                        session.echo_ok, session.echo_seen = None, set()
                    if not tty and not write_stdout(_json_line(session.best) + "\n"):
                        ended = "standard output closed"  # the reader has what it wanted
            if ended == "standard output closed":
                break
            if live_display is not None and now - last_draw > 0.25:
                live_display.update(_render(session, parser, source.name))
                last_draw = now
            if args.until_accepted and session.best is not None and (
                    args.send is None or session.echo_ok is not None):
                ended = "accepted"
                break
            if args.until_accepted and args.timeout_s is not None and \
                    now - session.started > args.timeout_s:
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
    counts = parser.counts()
    best = session.best
    if best is None:
        print(printable(f"ecompass: {source.name}: {ended}; {counts}; no calibration accepted "
                        f"({', '.join(session.engine.state['last_reasons']) or 'too few samples'}); "
                        "nothing written"), file=sys.stderr)
        return 1
    text = export(best, args.format)
    if args.output is not None and args.output != "-":
        from ecompass.csvio import write_output
        write_output(args.output, lambda f: f.write(text))
    elif tty or args.output == "-":
        write_stdout(text)
    sigma = best.heading_sigma_deg
    print(printable(f"ecompass: {source.name}: {ended}; {counts}; model {best.model} accepted, "
                    f"fit error {best.fit_error_pct:.2f} %, heading sigma "
                    f"{'unknown' if sigma is None else f'{sigma:.2f} deg'}"), file=sys.stderr)
    if args.send is not None:
        if session.echo_ok is False:
            print(f"ecompass: the board's echo differs from what was sent: "
                  f"{session.echo_problem}", file=sys.stderr)
            return 1
        print("ecompass: the board echoed the calibration back" if session.echo_ok else
              "ecompass: sent; the board did not echo it (Cal1:/Cal2:)", file=sys.stderr)
    return 0


#: Guided six poses: the window over which the accelerometer must be steady,
#: its allowed spread (share of |a|), and how vertical the pose's axis must
#: read (share of |a| on one channel: cos 25 deg).
STILL_WINDOW, STILL_SPREAD, VERTICAL_SHARE = 20, 0.02, 0.9
_NORTH_AXIS = {"x": "y", "y": "x", "z": "x"}  # as the note's procedure (4.2-4.3)
_NEVER_STILL = f"the board was never still over {STILL_WINDOW} samples"


def _prompt(text: str) -> None:
    print(f"ecompass: {text}", file=sys.stderr, flush=True)


def _pose_prompt(pose: str) -> str:
    axis, way = pose.split("_")
    north = _NORTH_AXIS[axis]
    if way == "down":
        return (f"pose {pose}: point the product's {axis} axis straight down and its {north} "
                "axis north, then hold still")
    return (f"pose {pose}: turn 180 deg about the north axis ({north} stays north, {axis} "
            "points straight up), then hold still")


class _PoseState:
    """What the guided session waits for, for its timeout message."""

    def __init__(self, name: str):
        self.name, self.why_not, self.seen = name, _NEVER_STILL, False
        self.prompted = time.monotonic()

    def next(self, name: str) -> None:
        self.name, self.why_not, self.prompted = name, _NEVER_STILL, time.monotonic()


def _steady_windows(source, parser, args, state: _PoseState):
    """The mean raw reading (accel, mag) of each window over which the
    accelerometer has become steady after moving (STILL_WINDOW samples,
    spread at most STILL_SPREAD of |a|); ``state`` names what is awaited
    when --timeout-s passes."""
    window: List[np.ndarray] = []
    armed = True  # False after a decision, until the board moves again
    for chunk in source.chunks(0.05):
        if args.timeout_s is not None and time.monotonic() - state.prompted > args.timeout_s:
            if not state.seen:
                raise InputError(f"{source.name}: no sample within --timeout-s "
                                 f"{args.timeout_s:g}")
            raise InputError(f"{source.name}: {state.name} not recorded within "
                             f"--timeout-s {args.timeout_s:g} ({state.why_not})")
        for s in parser.feed(chunk):
            row = np.r_[s.accel, s.mag]
            if not np.all(np.isfinite(row)):
                continue
            state.seen = True
            window.append(row)
            if len(window) > STILL_WINDOW:
                del window[0]
            if len(window) < STILL_WINDOW:
                continue
            w = np.array(window)
            g = float(np.linalg.norm(w[:, 0:3].mean(axis=0)))
            if not (g > 0 and float(np.max(w[:, 0:3].std(axis=0))) <= STILL_SPREAD * g):
                armed = True
                continue
            if not armed:
                if state.why_not == _NEVER_STILL:
                    state.why_not = "it has not moved since the last pose"
                continue
            armed = False
            yield w.mean(axis=0)


#: The extra pose that tells one swapped pair from the others: product x
#: and z both tilted down (about 45 deg, y horizontal), so that gravity
#: reads on two axes and each candidate predicts another pair of signs.
#: Each of the two must carry at least this share of |a| (sin 20 deg).
TILT_SHARE = 0.34
_TILT_PROMPT = ("one more pose tells which pair was swapped: tilt the product so that its x and "
                "z axes both point about 45 deg below horizontal (y horizontal), then hold still")


def solve_live(args) -> dict:
    """hal solve --live: the six poses recorded one at a time, each when the
    accelerometer has been steady over STILL_WINDOW samples and reads
    roughly like the requested pose (a pose that reads like one already
    recorded is refused, naming it), then solved. When they look like one
    axis's down and up poses were swapped (hal.SwappedLabels, which the six
    cannot tell), one more pose is asked for, x and z tilted down, and the
    candidate whose accelerometer mapping reads it as asked is the answer."""
    return _GuidedSession(args).run()


class _GuidedSession:
    def __init__(self, args):
        self.args = args
        self.recorded: dict = {}  # pose -> 6 mean raw readings

    def run(self) -> dict:
        from ecompass import hal

        args = self.args
        source = open_source(args.input, args.serial, args.baud)
        parser = LineParser(source.name, need=("accel", "mag"), counts_per_g=args.counts_per_g,
                            counts_per_ut=args.counts_per_ut)
        state = _PoseState(f"pose {hal.POSES[0]}")
        try:
            windows = _steady_windows(source, parser, args, state)
            recorded = self._six(windows, state)
            if recorded is None:
                parser.check_decided(source.name)
                raise self._ended(source.name)
            try:
                return hal.solve(args.frame, recorded, hemisphere=args.hemisphere)
            except hal.SwappedLabels as swap:
                return self._resolve(swap, windows, state, source.name, parser)
        finally:
            source.close()

    def _ended(self, name: str) -> InputError:
        from ecompass.hal import POSES
        missing = ", ".join(p for p in POSES if p not in self.recorded)
        return InputError(f"{name}: input ended after {len(self.recorded)} of {len(POSES)} "
                          f"poses (missing {missing})")

    def _six(self, windows, state: _PoseState) -> Optional[dict]:
        from ecompass.hal import POSES

        signature: dict = {}  # pose -> (channel, sign) of its dominant accelerometer channel
        k = 0
        _prompt(_pose_prompt(POSES[0]))
        for mean in windows:
            a = mean[0:3]
            g = float(np.linalg.norm(a))
            pose = POSES[k]
            ch = int(np.argmax(np.abs(a)))
            sig = (ch, 1 if a[ch] > 0 else -1)
            why = None
            if abs(a[ch]) < VERTICAL_SHARE * g:
                why = "no axis is vertical (within 25 deg)"
            for other, osig in signature.items():
                if osig == sig:
                    why = f"it reads like {other}, already recorded"
            if why is None and pose.endswith("up"):
                down = pose.replace("up", "down")
                if sig != (signature[down][0], -signature[down][1]):
                    why = f"it should read the opposite of {down}"
            elif why is None:
                for other, osig in signature.items():
                    if osig[0] == ch:
                        why = f"its vertical channel is {other}'s"
            if why is not None:
                _prompt(f"pose {pose} refused: {why}; {_pose_prompt(pose)}")
                state.why_not = f"refused: {why}"
                continue
            self.recorded[pose], signature[pose] = mean, sig
            _prompt(f"pose {pose} recorded ({k + 1} of {len(POSES)})")
            k += 1
            if k == len(POSES):
                return self.recorded
            _prompt(_pose_prompt(POSES[k]))
            state.next(f"pose {POSES[k]}")
        return None

    def _resolve(self, swap, windows, state: _PoseState, name: str, parser) -> dict:
        """The candidate of ``swap`` whose accelerometer mapping reads the
        tilted pose with x and z both down; refused (the swap's message)
        when the candidates share one accelerometer mapping."""
        from ecompass import hal

        candidates = swap.candidates
        if "accel" not in swap.sensors:
            raise swap  # only the magnetometer's pair: a tilt cannot tell
        down = hal.down_sign(self.args.frame)
        _prompt(f"the six poses cannot tell which axis's down and up poses were swapped "
                f"(candidates: {', '.join(c['axis'] for c in candidates)}); {_TILT_PROMPT}")
        state.next("the tilted pose")
        for mean in windows:
            a = mean[0:3]
            g = float(np.linalg.norm(a))
            hits = []
            for c in candidates:
                p = hal.apply(c["accel"], a.astype(np.float32)).astype(float)
                if all(down * p[i] >= TILT_SHARE * g for i in (0, 2)):
                    hits.append(c)
            if len(hits) != 1:
                why = "it does not read like x and z both tilted down"
                _prompt(f"tilted pose refused: {why}; {_TILT_PROMPT}")
                state.why_not = f"refused: {why}"
                continue
            c = hits[0]
            _prompt(f"tilted pose recorded: poses {c['axis']}_down and {c['axis']}_up were "
                    "swapped (relabelled)")
            return hal.relabelled(swap.result, c, swap.sensors)
        parser.check_decided(name)
        raise InputError(f"{name}: input ended before the tilted pose; {swap}")
