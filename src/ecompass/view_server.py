"""The live view's local web server, which serves the view page and pushes
each new view state to it by server-sent events while the board streams
(``calibrate --live --view`` and ``hal solve --live --view``; see the live docs).

The standard library's ``http.server.ThreadingHTTPServer`` runs in its own
threads beside the session's synchronous read loop, which only calls
``publish(state)``; no event loop and no dependency are needed for one
local page and one event stream.

Any web page the user has open can send requests to localhost, and any
name can be made to resolve to 127.0.0.1 (DNS rebinding), so every request
must carry the random token of the URL, a ``Host`` naming this server's
loopback address and port, and, when present, an ``Origin`` that is this
server's own; otherwise 403. The sockets are bound to 127.0.0.1 and ::1
only. Nothing served changes the session's or the board's state.
"""

from __future__ import annotations

import http.server
import json
import secrets
import socket
import socketserver
import sys
import threading
import time
import urllib.parse
from collections.abc import Callable
from typing import Any

#: The stream's tick, s: each tick sends the newest state published since
#: the last one sent (intermediate ones are dropped, the newest wins), so
#: a fast publisher is pushed at 1 / PUSH_INTERVAL_S = 10 Hz, twice the
#: 5 Hz the view needs.
PUSH_INTERVAL_S = 0.1
#: A comment line every KEEPALIVE_S without a new state, so that a stream
#: whose page has gone is noticed (the write fails) and its thread ends.
KEEPALIVE_S = 5.0
#: How long close() waits for the open streams to send the last state, s.
FLUSH_S = 15.0
#: Refused requests remembered (ViewServer.refused), the first ones.
MAX_REFUSED = 1000
#: The token's entropy, bytes (secrets.token_urlsafe: 43 characters).
TOKEN_BYTES = 32

Render = Callable[..., str]


def _render_default(state: dict[str, Any], *, live: dict[str, Any] | None = None) -> str:
    from ecompass.view_page import render_page

    return render_page(state, live=live)


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True  # a stream still open does not hold the session's exit
    view: ViewServer

    def server_bind(self) -> None:
        # HTTPServer's own asks the resolver for a name (getfqdn), which can
        # hang on a machine without DNS; the handler needs no name
        socketserver.TCPServer.server_bind(self)
        host, port = self.server_address[:2]
        self.server_name, self.server_port = str(host), int(port)


class _Server6(_Server):
    address_family = socket.AF_INET6

    def server_bind(self) -> None:
        # ::1 only: never the IPv4 side of a dual-stack socket
        self.socket.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        super().server_bind()


class _Handler(http.server.BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"
    server_version = "ecompass-view"
    sys_version = ""

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (the base's name)
        return  # stderr is the session's: no access log there

    def _refuse(self, code: int, why: str) -> None:
        body = (why + "\n").encode()
        self.send_response(code)
        self.send_header("Content-Type", "text/plain; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        if self.command != "HEAD":
            self.wfile.write(body)

    def _forbid(self, path: str, why: str) -> None:
        self.server.view.note_refused(self.command, path, why)
        self._refuse(403, f"forbidden: {why}")

    def _allowed(self) -> tuple[str, dict[str, list[str]]] | None:
        """The request's path and query when it passes the server's checks;
        None after a 403 naming the failed one."""
        view = self.server.view
        url = urllib.parse.urlsplit(self.path)
        host = self.headers.get("Host")
        if host is None or host.lower() not in view.hosts:
            self._forbid(url.path, "Host is not this server's loopback address")
            return None
        origin = self.headers.get("Origin")
        if origin is not None and origin.lower() != "http://" + host.lower():
            self._forbid(url.path, "Origin is not this server's")
            return None
        # a browser names where a request comes from (Fetch Metadata): only
        # this server's own page, or the user opening the URL, may use it;
        # this covers what carries no Origin (a no-cors GET, an <img>)
        site = self.headers.get("Sec-Fetch-Site")
        if site is not None and site.lower() not in ("same-origin", "none"):
            self._forbid(url.path, f"Sec-Fetch-Site is {site}")
            return None
        query = urllib.parse.parse_qs(url.query)
        tokens = query.get("token", [])
        if len(tokens) != 1 or not secrets.compare_digest(
            tokens[0].encode("utf-8", "replace"), view.token.encode()
        ):
            self._forbid(url.path, "no valid token")
            return None
        return url.path, query

    def _headers(self, content_type: str, length: int | None) -> None:
        self.send_response(200)
        self.send_header("Content-Type", content_type)
        if length is not None:
            self.send_header("Content-Length", str(length))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("X-Frame-Options", "DENY")  # no other page frames it
        self.send_header("Referrer-Policy", "no-referrer")  # the token stays here
        self.end_headers()

    def do_GET(self) -> None:
        allowed = self._allowed()
        if allowed is None:
            return
        path, _ = allowed
        if path == "/":
            body = self.server.view.page().encode()
            self._headers("text/html; charset=utf-8", len(body))
            self.wfile.write(body)
        elif path == "/events":
            self._stream()
        else:
            self._refuse(404, "not found")

    def do_HEAD(self) -> None:
        if self._allowed() is not None:
            self._refuse(405, "method not allowed")

    def _other(self) -> None:
        # no endpoint changes anything: every other method is refused,
        # the checks first so that a foreign page learns nothing
        if self._allowed() is not None:
            self._refuse(405, "method not allowed")

    do_POST = do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _other

    def _stream(self) -> None:
        view = self.server.view
        self.close_connection = True
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream; charset=utf-8")
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Connection", "close")
        self.end_headers()
        sent = -1
        quiet_since = time.monotonic()
        deadline = time.monotonic()
        stream = view.stream_opened()
        try:
            while not view.closed:
                deadline += PUSH_INTERVAL_S
                now = time.monotonic()
                if deadline < now - PUSH_INTERVAL_S:
                    # over a tick late (a loaded machine): start again from now;
                    # less is caught up, so the rate holds through a short delay
                    deadline = now
                seq, data = view.wait_newer(sent, deadline - now)
                now = time.monotonic()
                if seq != sent and data is not None:
                    # a comment with the server's clock (EventSource ignores it)
                    self.wfile.write(f": server_s={now:.6f}\nid: {seq}\ndata: {data}\n\n".encode())
                    self.wfile.flush()
                    sent, quiet_since = seq, now
                    view.stream_sent(stream, seq)
                elif now - quiet_since > KEEPALIVE_S:
                    self.wfile.write(b": keep-alive\n\n")
                    self.wfile.flush()
                    quiet_since = now
                if deadline > now:
                    view.wait_closed(deadline - now)
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError):
            return  # the page went away
        finally:
            view.stream_closed(stream)


class ViewServer:
    """The live view, served on 127.0.0.1 and ::1 (both on one port; ::1
    left out when the machine has no IPv6 loopback). ``publish(state)``
    hands it each new view state; ``url`` is the page's address with its
    token. Use as a context manager, or call ``close()``."""

    def __init__(
        self,
        state: dict[str, Any],
        *,
        render: Render | None = None,
        port: int = 0,
    ) -> None:
        self.token = secrets.token_urlsafe(TOKEN_BYTES)
        self._render = render or _render_default
        self._cond = threading.Condition()
        self._seq = 0
        self._state = state
        self._data: str | None = json.dumps(state, separators=(",", ":"), allow_nan=False)
        self._pushes = 0
        #: requests refused with 403: (method, path without the query, why)
        self.refused: list[tuple[str, str, str]] = []
        self._streams: dict[int, int] = {}  # open streams: the last state each sent
        self._next_stream = 0
        self.closed = False
        self._servers: list[_Server] = []
        self._threads: list[threading.Thread] = []
        first = _Server(("127.0.0.1", port), _Handler, bind_and_activate=True)
        first.view = self
        self._servers.append(first)
        self.port = int(first.server_address[1])
        try:
            six = _Server6(("::1", self.port), _Handler, bind_and_activate=True)
        except OSError:
            pass  # no IPv6 loopback here (or the port is taken there): IPv4 alone
        else:
            six.view = self
            self._servers.append(six)
        self.hosts = frozenset(f"{h}:{self.port}" for h in ("127.0.0.1", "[::1]", "localhost"))
        for s in self._servers:
            t = threading.Thread(
                target=s.serve_forever, args=(0.05,), name="ecompass-view", daemon=True
            )
            t.start()
            self._threads.append(t)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/?token={self.token}"

    @property
    def addresses(self) -> list[str]:
        """The addresses listened on."""
        return [str(s.server_address[0]) for s in self._servers]

    def live(self) -> dict[str, Any]:
        """render_page's ``live`` argument: the page's event stream."""
        return {"events": f"/events?token={self.token}", "send": None}

    def page(self) -> str:
        with self._cond:
            state = self._state
        return self._render(state, live=self.live())

    def publish(self, state: dict[str, Any]) -> None:
        """The newest view state: the stream's next tick sends it. The
        JSON is made here, in the caller's thread, so that a state that
        cannot be sent (NaN, a non-JSON value) fails where it was made."""
        data = json.dumps(state, separators=(",", ":"), allow_nan=False)
        with self._cond:
            self._state, self._data = state, data
            self._seq += 1
            self._cond.notify_all()

    @property
    def pushes(self) -> int:
        """States sent so far, over every stream."""
        with self._cond:
            return self._pushes

    def note_refused(self, method: str, path: str, why: str) -> None:
        with self._cond:
            if len(self.refused) < MAX_REFUSED:
                self.refused.append((method, path, why))

    def stream_opened(self) -> int:
        with self._cond:
            self._next_stream += 1
            self._streams[self._next_stream] = -1
            return self._next_stream

    def stream_sent(self, stream: int, seq: int) -> None:
        with self._cond:
            self._pushes += 1
            self._streams[stream] = seq
            self._cond.notify_all()

    def stream_closed(self, stream: int) -> None:
        with self._cond:
            self._streams.pop(stream, None)
            self._cond.notify_all()

    def wait_newer(self, seq: int, timeout_s: float) -> tuple[int, str | None]:
        """(sequence number, JSON) of the newest state, once it is newer
        than ``seq`` or after ``timeout_s``."""
        with self._cond:
            self._cond.wait_for(lambda: self._seq != seq or self.closed, max(0.0, timeout_s))
            return self._seq, self._data

    def wait_closed(self, timeout_s: float) -> None:
        with self._cond:
            self._cond.wait_for(lambda: self.closed, timeout_s)

    def announce(self, file: Any = None) -> None:
        """The URL on stderr (stdout stays the session's JSON lines)."""
        print(
            f"ecompass: view: {self.url} (this machine only; the token is the key)",
            file=file or sys.stderr,
            flush=True,
        )

    def close(self, flush_s: float = FLUSH_S) -> None:
        """Stop serving, once each open stream has sent the last state
        published (the session's end), or after ``flush_s``."""
        with self._cond:
            self._cond.wait_for(
                lambda: all(v == self._seq for v in self._streams.values()), flush_s
            )
            self.closed = True
            self._cond.notify_all()
        for s in self._servers:
            s.shutdown()
            s.server_close()
        for t in self._threads:
            t.join()

    def __enter__(self) -> ViewServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
