"""``hal solve --live``, the guided six-pose procedure. Each pose is
recorded when the accelerometer has been steady and reads like the pose
asked for; one more, tilted pose tells apart the candidates the six leave
open (docs/live.md)."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ecompass import live_view
from ecompass.errors import InputError
from ecompass.sources import LineParser, Source, open_source

if TYPE_CHECKING:
    from ecompass.hal import SwappedLabels

#: A window's mean raw reading: accel (3, g) then mag (3, uT).
Reading = NDArray[np.float64]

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
        return (
            f"pose {pose}: point the product's {axis} axis straight down and its {north} "
            "axis north, then hold still"
        )
    return (
        f"pose {pose}: turn 180 deg about the north axis ({north} stays north, {axis} "
        "points straight up), then hold still"
    )


class _PoseState:
    """What the guided session waits for, for its timeout message."""

    def __init__(self, name: str) -> None:
        self.name, self.why_not, self.seen = name, _NEVER_STILL, False
        self.prompted = time.monotonic()
        self.view: live_view.LiveView | None = None  # --view: the browser's page

    def next(self, name: str) -> None:
        self.name, self.why_not, self.prompted = name, _NEVER_STILL, time.monotonic()


def _steady_windows(
    source: Source, parser: LineParser, args: argparse.Namespace, state: _PoseState
) -> Iterator[Reading]:
    """The mean raw reading (accel, mag) of each window over which the
    accelerometer has become steady after moving (STILL_WINDOW samples,
    spread at most STILL_SPREAD of |a|); ``state`` names what is awaited
    when --timeout-s passes."""
    window: list[Reading] = []
    armed = True  # False after a decision, until the board moves again
    for chunk in source.chunks(0.05):
        if args.timeout_s is not None and time.monotonic() - state.prompted > args.timeout_s:
            if not state.seen:
                raise InputError(f"{source.name}: no sample within --timeout-s {args.timeout_s:g}")
            raise InputError(
                f"{source.name}: {state.name} not recorded within "
                f"--timeout-s {args.timeout_s:g} ({state.why_not})"
            )
        for s in parser.feed(chunk):
            row = np.r_[s.accel, s.mag]
            if not np.all(np.isfinite(row)):
                continue
            state.seen = True
            if state.view is not None:
                state.view.add(row)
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
        if state.view is not None:
            live_view.publish_hal(state.view, state.name, state.why_not)


#: The extra pose that tells one swapped pair from the others: product x
#: and z both tilted down (about 45 deg, y horizontal), so that gravity
#: reads on two axes and each candidate predicts another pair of signs.
#: Each of the two must carry at least this share of |a| (sin 20 deg).
TILT_SHARE = 0.34
_TILT_PROMPT = (
    "one more pose tells which pair was swapped: tilt the product so that its x and "
    "z axes both point about 45 deg below horizontal (y horizontal), then hold still"
)


def solve_live(args: argparse.Namespace) -> dict[str, Any]:
    """hal solve --live: the six poses recorded one at a time, each when the
    accelerometer has been steady over STILL_WINDOW samples and reads
    roughly like the requested pose (a pose that reads like one already
    recorded is refused, naming it), then solved. When they look like one
    axis's down and up poses were swapped (hal.SwappedLabels, which the six
    cannot tell), one more pose is asked for, x and z tilted down, and the
    candidate whose accelerometer mapping reads it as asked is the answer."""
    return _GuidedSession(args).run()


class _GuidedSession:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.recorded: dict[str, Reading] = {}  # pose -> 6 mean raw readings

    def run(self) -> dict[str, Any]:
        from ecompass import hal

        args = self.args
        source = open_source(args.input, args.serial, args.baud)
        parser = LineParser(
            source.name,
            need=("accel", "mag"),
            counts_per_g=args.counts_per_g,
            counts_per_ut=args.counts_per_ut,
        )
        state = _PoseState(f"pose {hal.POSES[0]}")
        state.view = live_view.open_view(source.name) if args.view else None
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
            if state.view is not None:
                live_view.finish_hal(state.view, len(self.recorded), sys.exc_info()[1])
            source.close()

    def _ended(self, name: str) -> InputError:
        from ecompass.hal import POSES

        missing = ", ".join(p for p in POSES if p not in self.recorded)
        return InputError(
            f"{name}: input ended after {len(self.recorded)} of {len(POSES)} "
            f"poses (missing {missing})"
        )

    def _six(self, windows: Iterator[Reading], state: _PoseState) -> dict[str, Reading] | None:
        from ecompass.hal import POSES

        signature: dict[
            str, tuple[int, int]
        ] = {}  # pose -> (channel, sign) of its dominant accelerometer channel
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

    def _resolve(
        self,
        swap: SwappedLabels,
        windows: Iterator[Reading],
        state: _PoseState,
        name: str,
        parser: LineParser,
    ) -> dict[str, Any]:
        """The candidate of ``swap`` whose accelerometer mapping reads the
        tilted pose with x and z both down; refused (the swap's message)
        when the candidates share one accelerometer mapping."""
        from ecompass import hal

        candidates = swap.candidates
        if "accel" not in swap.sensors:
            raise swap  # only the magnetometer's pair: a tilt cannot tell
        down = hal.down_sign(self.args.frame)
        _prompt(
            f"the six poses cannot tell which axis's down and up poses were swapped "
            f"(candidates: {', '.join(c['axis'] for c in candidates)}); {_TILT_PROMPT}"
        )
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
            _prompt(
                f"tilted pose recorded: poses {c['axis']}_down and {c['axis']}_up were "
                "swapped (relabelled)"
            )
            return hal.relabelled(swap.result, c, swap.sensors)
        parser.check_decided(name)
        raise InputError(f"{name}: input ended before the tilted pose; {swap}")
