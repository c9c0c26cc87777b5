"""The calibration page: one self-contained HTML file drawing a view state
(ecompass.view_state) in 3-D with plotly.js, inlined from the ``plotly``
package (the ``view`` extra), so that it opens from disk with no network.

The page's script exposes ``window.ecompassView.update(state)``, which
redraws from a new state; with ``live`` it also opens an EventSource on
``live["events"]`` and draws each message (a state). Stable element ids
for tests and scripts: #figures (data-gaps, data-variance, data-wobble,
data-fit-error: the numbers as JSON has them, "" when not known),
#points-count, #samples, #status, #plot (the plotly graph). docs/view.md
describes the page.
"""

from __future__ import annotations

import html
import importlib
import json
from collections.abc import Mapping
from importlib import resources
from typing import Any

from ecompass.errors import InputError, install_hint
from ecompass.jsontext import json_safe


def plotly_js() -> str:
    """plotly.js as shipped inside the plotly package; InputError naming
    the extra when plotly is not installed."""
    try:
        offline = importlib.import_module("plotly.offline")
    except ImportError:
        raise InputError(f"the page needs plotly: {install_hint('view')}") from None
    return str(offline.get_plotlyjs())


def _template() -> str:
    """The page's HTML, CSS and script (view_page.html, package data: a
    file of its own, so that the script reads as JavaScript)."""
    return (resources.files("ecompass") / "view_page.html").read_text(encoding="utf-8")


def _script_json(value: object) -> str:
    """JSON safe inside a <script> element: '<', '>' and '&' escaped, so
    no text of the state can close the element or start a comment; a
    non-finite float is null (JSON has no NaN)."""
    text = json.dumps(json_safe(value), allow_nan=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def render_page(state: Mapping[str, Any], *, live: Mapping[str, Any] | None = None) -> str:
    """The page of ``state`` as one HTML string. ``live``: {"events": URL of
    the server-sent events (each message a state), "send": URL of the
    POST that sends the calibration to the board, or None}."""
    js = plotly_js()
    title = "ecompass view"
    if state.get("source"):
        title += ": " + str(state["source"])
    live_cfg = None if live is None else {"events": live.get("events"), "send": live.get("send")}
    return (
        _template()
        .replace("@TITLE@", html.escape(title))
        .replace("@PLOTLY@", js.replace("</script", "<\\/script"))
        .replace("@STATE@", _script_json(dict(state)))
        .replace("@LIVE@", _script_json(live_cfg))
    )
