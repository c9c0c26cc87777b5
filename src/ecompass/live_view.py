"""``--view`` of the live commands (``calibrate --live``, ``hal solve
--live``): the session's view state (ecompass.view_state) published to the
local web server (ecompass.view_server) every VIEW_INTERVAL_S, so that the
page in the browser follows the board (docs/live.md)."""

from __future__ import annotations

import collections
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from ecompass.errors import InputError, install_hint

if TYPE_CHECKING:
    from ecompass.view_server import ViewServer

#: live_calibrate.Session (that module calls this one: named, not imported)
Session = Any

#: How often the session makes a new view state, s (10 Hz; the server
#: pushes each one, and the page needs 5 Hz to follow a turning board).
VIEW_INTERVAL_S = 0.1
#: The snapshot's values the page's live panel shows (docs/view.md).
LIVE_KEYS = (
    "samples",
    "rate_hz",
    "elapsed_s",
    "heading_deg",
    "roll_deg",
    "pitch_deg",
    "accepted",
    "message",
    "coverage_seen_pct",
    "bad_lines",
    "n_sent",
)
#: hal solve --live: readings drawn (the last ones; 80 s at 50 Hz).
KEEP_ROWS = 4000


def _require_view() -> None:
    """plotly (the page's plotting) or one line naming the extra."""
    import importlib.util

    if importlib.util.find_spec("plotly") is None:
        raise InputError(f"--view needs plotly: {install_hint('view')}")


class LiveView:
    """The view of one live session: the server, and when the next state
    is due."""

    def __init__(self, server: ViewServer, source_name: str) -> None:
        self.server = server
        self.source_name = source_name
        self.started_s = self.next_s = time.monotonic()
        #: hal solve --live: the last KEEP_ROWS readings (accel g, mag)
        self.rows: collections.deque[Any] = collections.deque(maxlen=KEEP_ROWS)

        self.n_rows = 0

    def add(self, row: Any) -> None:
        self.rows.append(row)
        self.n_rows += 1

    def due(self) -> bool:
        now = time.monotonic()
        if now < self.next_s:
            return False
        # the next one a whole interval on, however late this one is
        self.next_s = max(self.next_s + VIEW_INTERVAL_S, now)
        return True

    def close(self) -> None:
        self.server.close()


def open_view(source_name: str) -> LiveView:
    """The server with an empty state, its URL on stderr."""
    from ecompass.view_server import ViewServer
    from ecompass.view_state import build_view_state

    _require_view()
    empty = build_view_state(
        np.zeros((0, 3)),
        source=source_name,
        live={
            "samples": 0,
            "accepted": False,
            "message": "waiting for the first sample",
            "ended": False,
        },
    )
    view = LiveView(ViewServer(empty), source_name)
    view.server.announce()
    return view


def _live_section(snapshot: Any, message: str | None = None) -> dict[str, Any]:
    live = {k: snapshot.get(k) for k in LIVE_KEYS}
    live["ended"] = message is not None  # the last state: the page stops listening
    if message is not None:
        live["message"] = message
    return live


def calibrate_state(
    session: Session, source_name: str, message: str | None = None
) -> dict[str, Any]:
    """The view state of a calibrate --live session: the samples it keeps
    under its best calibration, with the snapshot's live values."""
    from ecompass.view_state import build_view_state

    mag = np.array(session.mag, dtype=np.float64).reshape(-1, 3)
    accel = None
    if len(session.accel) and all(a is not None for a in session.accel):
        accel = np.array(session.accel, dtype=np.float64).reshape(-1, 3)
    return build_view_state(
        mag,
        calibration=session.best,
        accel=accel,
        source=source_name,
        live=_live_section(session.snapshot(), message),
    )


def publish_calibrate(view: LiveView, session: Session) -> None:
    """A new state when one is due (each turn of the session's loop)."""
    if view.due():
        view.server.publish(calibrate_state(session, view.source_name))


def finish_calibrate(view: LiveView, session: Session, ended: str) -> None:
    """The session's last state (the calibration the file gets), then the
    server closes once the page has it."""
    try:
        view.server.publish(
            calibrate_state(session, view.source_name, message=_ended_message(session, ended))
        )
    finally:
        view.close()


def _ended_message(session: Session, ended: str) -> str:
    if session.best is None:
        return f"session ended ({ended}): no calibration accepted"
    return f"session ended ({ended}): accepted"


def hal_state(view: LiveView, message: str, solved: bool | None = None) -> dict[str, Any]:
    """The view state of a hal solve --live session: the accelerometer's
    readings so far (the poses show as clusters) and what is awaited."""
    from ecompass.view_state import build_view_state

    accel = np.array([r[0:3] for r in view.rows], dtype=np.float64).reshape(-1, 3)
    live = {
        "samples": view.n_rows,
        "rate_hz": None,
        "elapsed_s": time.monotonic() - view.started_s,
        "heading_deg": None,
        "roll_deg": None,
        "pitch_deg": None,
        "accepted": solved,
        "message": message,
        "ended": solved is not None,
    }
    return build_view_state(accel, sensor="accel", source=view.source_name, live=live)


def publish_hal(view: LiveView, awaited: str, why_not: str) -> None:
    """A new state when one is due: what the session waits for, and why the
    last window was not taken when it was refused."""
    if view.due():
        why = f" ({why_not})" if why_not.startswith("refused") else ""
        view.server.publish(hal_state(view, f"waiting for {awaited}{why}"))


def finish_hal(view: LiveView, n_recorded: int, error: BaseException | None) -> None:
    try:
        if error is None:
            message = "session ended: solved (the mapping is on stdout or in -o)"
        else:
            message = f"session ended after {n_recorded} poses: {error}"
        view.server.publish(hal_state(view, message, solved=error is None))
    finally:
        view.close()
