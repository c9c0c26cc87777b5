"""The live view's server (ecompass.view_server) at the HTTP level: who it
answers (the token, Host and Origin checks; loopback only) and how fast its
event stream pushes states."""

import errno
import http.client
import ipaddress
import json
import shutil
import socket
import subprocess
import threading
import time
import urllib.parse

import pytest

from ecompass import view_server
from ecompass.view_server import ViewServer

#: A generous bound for anything that waits on the server (load 6).
WAIT_S = 60.0


def _page(state, *, live=None):
    """A stand-in for view_page.render_page: the server's part is what it is
    given and where the page's stream is."""
    return (
        f"<!doctype html><title>v</title><p id=state>{json.dumps(state)}</p>"
        f"<p id=live>{json.dumps(live)}</p>"
    )


@pytest.fixture
def server():
    with ViewServer({"n": 0}, render=_page) as s:
        yield s


def _request(server, path, *, host=None, origin=None, method="GET", address="127.0.0.1", site=None):
    conn = http.client.HTTPConnection(address, server.port, timeout=WAIT_S)
    headers = {"Host": host if host is not None else f"127.0.0.1:{server.port}"}
    if origin is not None:
        headers["Origin"] = origin
    if site is not None:
        headers["Sec-Fetch-Site"] = site
    try:
        conn.request(method, path, headers=headers)
        r = conn.getresponse()
        return r.status, r.read().decode()
    finally:
        conn.close()


def _path(server, token=None, where="/"):
    return f"{where}?token={server.token if token is None else token}"


def test_the_page_is_served_with_the_token_and_names_its_event_stream(server):
    status, body = _request(server, _path(server))
    assert status == 200
    live = json.loads(body.split("<p id=live>")[1].split("</p>")[0])
    assert live["events"] == f"/events?token={server.token}"
    assert json.loads(body.split("<p id=state>")[1].split("</p>")[0]) == {"n": 0}
    parsed = urllib.parse.urlsplit(server.url)
    assert parsed.hostname == "127.0.0.1" and parsed.port == server.port
    assert urllib.parse.parse_qs(parsed.query)["token"] == [server.token]


def test_the_token_is_random_and_long():
    with ViewServer({}, render=_page) as a, ViewServer({}, render=_page) as b:
        assert a.token != b.token
        assert len(a.token) >= 40  # 32 random bytes, URL-safe base64


@pytest.mark.parametrize("where", ["/", "/events", "/nothing"])
def test_a_request_without_the_token_is_forbidden(server, where):
    status, body = _request(server, where)
    assert status == 403 and "token" in body


@pytest.mark.parametrize("where", ["/", "/events"])
def test_a_request_with_a_wrong_token_is_forbidden(server, where):
    wrong = server.token[:-1] + ("A" if server.token[-1] != "A" else "B")
    for token in (wrong, "", server.token + "x", server.token[:10]):
        status, _ = _request(server, _path(server, token, where))
        assert status == 403, token
    status, _ = _request(server, f"{where}?token={server.token}&token={wrong}")
    assert status == 403


@pytest.mark.parametrize(
    "origin",
    [
        "http://evil.example",
        "http://127.0.0.1",  # no port: another origin
        "http://127.0.0.1:1",
        "https://127.0.0.1:{port}",
        "null",  # a sandboxed frame or a file: page
        "http://localhost:{port}",  # loopback, but not the origin this request's Host names
    ],
)
def test_a_request_with_a_foreign_origin_is_forbidden(server, origin):
    status, body = _request(server, _path(server), origin=origin.format(port=server.port))
    assert status == 403 and "Origin" in body


@pytest.mark.parametrize("site", ["cross-site", "same-site"])
def test_a_request_a_browser_marks_as_from_another_site_is_forbidden(server, site):
    # same-site: another port of 127.0.0.1 is the same site to a browser
    status, body = _request(server, _path(server), site=site)
    assert status == 403 and "Sec-Fetch-Site" in body
    assert server.refused[-1] == ("GET", "/", f"Sec-Fetch-Site is {site}")


@pytest.mark.parametrize("site", ["same-origin", "none"])
def test_the_servers_own_page_and_the_user_opening_the_url_are_allowed(server, site):
    assert _request(server, _path(server), site=site)[0] == 200


def test_the_servers_own_origin_is_allowed(server):
    for host in ("127.0.0.1", "localhost", "[::1]"):
        status, _ = _request(
            server,
            _path(server),
            host=f"{host}:{server.port}",
            origin=f"http://{host}:{server.port}",
        )
        assert status == 200, host


@pytest.mark.parametrize(
    "host",
    [
        "evil.example:{port}",  # DNS rebinding: a foreign name resolving to 127.0.0.1
        "127.0.0.1",
        "127.0.0.1:1",
        "localhost.evil.example:{port}",
        "0.0.0.0:{port}",
        "",
    ],
)
def test_a_request_with_a_foreign_host_is_forbidden(server, host):
    status, body = _request(server, _path(server), host=host.format(port=server.port))
    assert status == 403 and "Host" in body


def test_a_request_without_a_host_is_forbidden(server):
    with socket.create_connection(("127.0.0.1", server.port), timeout=WAIT_S) as s:
        s.sendall(f"GET /?token={server.token} HTTP/1.0\r\n\r\n".encode())
        reply = s.makefile("rb").readline()
    assert reply.split()[1] == b"403"


@pytest.mark.parametrize("method", ["POST", "PUT", "DELETE", "PATCH", "OPTIONS"])
def test_no_method_changes_anything_and_a_foreign_one_is_forbidden_first(server, method):
    status, _ = _request(server, _path(server), method=method)
    assert status == 405
    status, _ = _request(server, "/", method=method)
    assert status == 403
    status, _ = _request(server, _path(server), method=method, origin="http://evil.example")
    assert status == 403


def test_the_responses_keep_the_token_in_the_page(server):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=WAIT_S)
    try:
        conn.request("GET", _path(server), headers={"Host": f"127.0.0.1:{server.port}"})
        r = conn.getresponse()
        r.read()
        assert r.getheader("Referrer-Policy") == "no-referrer"
        assert r.getheader("X-Frame-Options") == "DENY"
        assert r.getheader("Cache-Control") == "no-store"
    finally:
        conn.close()


def test_it_listens_on_the_ipv4_and_ipv6_loopback_only(server):
    assert set(server.addresses) <= {"127.0.0.1", "::1"}
    assert "127.0.0.1" in server.addresses
    if _has_ipv6_loopback():
        assert "::1" in server.addresses
        status, _ = _request(server, _path(server), host=f"[::1]:{server.port}", address="::1")
        assert status == 200


def _has_ipv6_loopback():
    if not socket.has_ipv6:
        return False
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as s:
            s.bind(("::1", 0))
    except OSError:
        return False
    return True


def _non_loopback_addresses():
    """This machine's addresses that are not loopback (nor link-local, which
    needs an interface to be named), from `ip` or the host name."""
    found = set()
    if shutil.which("ip"):
        out = subprocess.run(["ip", "-o", "addr", "show"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            parts = line.split()
            if len(parts) > 3 and parts[2] in ("inet", "inet6"):
                found.add(parts[3].split("/")[0])
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None):
            found.add(str(info[4][0]).split("%")[0])
    except OSError:
        pass
    out = []
    for a in sorted(found):
        ip = ipaddress.ip_address(a)
        if not (ip.is_loopback or ip.is_link_local or ip.is_unspecified):
            out.append(a)
    return out


def test_a_non_loopback_address_of_the_machine_is_refused(server):
    addresses = _non_loopback_addresses()
    if not addresses:
        pytest.skip("this machine has no non-loopback address (ip addr, the host name)")
    # the control: the loopback answers on the same port
    assert _request(server, _path(server))[0] == 200
    for a in addresses:
        family = socket.AF_INET6 if ":" in a else socket.AF_INET
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.settimeout(WAIT_S)
            code = s.connect_ex((a, server.port))
        assert code == errno.ECONNREFUSED, (a, errno.errorcode.get(code, code))


class _Stream:
    """The event stream, read message by message: (server_s, id, state)."""

    def __init__(self, server=None, *, port=None, token=None):
        port = server.port if server is not None else port
        token = server.token if server is not None else token
        self.conn = http.client.HTTPConnection("127.0.0.1", port, timeout=WAIT_S)
        self.conn.request("GET", f"/events?token={token}", headers={"Host": f"127.0.0.1:{port}"})
        self.r = self.conn.getresponse()
        assert self.r.status == 200
        assert self.r.getheader("Content-Type").startswith("text/event-stream")

    def next(self):
        msg = {}
        while True:
            line = self.r.fp.readline().decode()
            assert line, "the stream ended"
            line = line.rstrip("\n")
            if line.startswith(": server_s="):
                msg["server_s"] = float(line.split("=", 1)[1])
            elif line.startswith("id: "):
                msg["id"] = int(line[4:])
            elif line.startswith("data: "):
                msg["state"] = json.loads(line[6:])
            elif line == "" and "state" in msg:
                return msg["server_s"], msg["id"], msg["state"]

    def close(self):
        self.conn.close()


def _events(server, n, publish_every_s=None):
    """The first ``n`` messages of the event stream, with a thread
    publishing a new state every ``publish_every_s``."""
    stop = threading.Event()

    def publisher():
        k = 0
        while not stop.wait(publish_every_s):
            k += 1
            server.publish({"n": k})

    t = None
    if publish_every_s is not None:
        t = threading.Thread(target=publisher, daemon=True)
        t.start()
    stream = _Stream(server)
    try:
        return [stream.next() for _ in range(n)]
    finally:
        stop.set()
        stream.close()
        if t is not None:
            t.join()


def test_the_stream_starts_with_the_current_state(server):
    server.publish({"n": 7})
    (first,) = _events(server, 1)
    assert first[2] == {"n": 7}


def test_the_stream_pushes_new_states_at_5_hz_or_more(server):
    # the rate is the server's own: messages per second of its clock (the
    # comment line each message carries), not the test's wall time
    assert view_server.PUSH_INTERVAL_S <= 1 / 5
    msgs = _events(server, 40, publish_every_s=0.01)
    times = [m[0] for m in msgs]
    rate_hz = (len(times) - 1) / (times[-1] - times[0])
    assert rate_hz >= 5.0, rate_hz
    # each message is a newer state than the one before (none repeated)
    ids = [m[1] for m in msgs]
    assert all(b > a for a, b in zip(ids, ids[1:], strict=False))
    ns = [m[2]["n"] for m in msgs]
    assert all(b > a for a, b in zip(ns, ns[1:], strict=False))


def _wait_for(condition):
    end = time.monotonic() + WAIT_S
    while not condition():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.01)


def test_the_stream_sends_a_state_once_and_no_more_than_the_tick(server):
    server.publish({"n": 1})
    stream = _Stream(server)
    try:
        assert stream.next()[2] == {"n": 1}
        _wait_for(lambda: server.pushes == 1)  # counted once written out
        # no new state: nothing more is pushed over a few ticks (states, not
        # keep-alives, are counted) while the stream stays open
        deadline = time.monotonic() + 5 * view_server.PUSH_INTERVAL_S
        while time.monotonic() < deadline:
            time.sleep(view_server.PUSH_INTERVAL_S)
        assert server.pushes == 1
        server.publish({"n": 2})
        assert stream.next()[2] == {"n": 2}
        _wait_for(lambda: server.pushes == 2)
    finally:
        stream.close()


def test_a_state_that_is_not_json_fails_where_it_is_published(server):
    with pytest.raises(ValueError):
        server.publish({"x": float("nan")})
    assert _events(server, 1)[0][2] == {"n": 0}


def test_close_ends_an_open_stream():
    s = ViewServer({"n": 0}, render=_page)
    conn = http.client.HTTPConnection("127.0.0.1", s.port, timeout=WAIT_S)
    conn.request("GET", _path(s, where="/events"), headers={"Host": f"127.0.0.1:{s.port}"})
    r = conn.getresponse()
    assert r.status == 200
    s.close()
    rest = r.read()  # the stream ends (not a timeout)
    conn.close()
    assert b"data: " in rest or rest == b""
    with socket.socket() as c:
        assert c.connect_ex(("127.0.0.1", s.port)) == errno.ECONNREFUSED


def test_close_sends_the_last_state_to_an_open_stream_first():
    s = ViewServer({"n": 0}, render=_page)
    stream = _Stream(s)
    try:
        assert stream.next()[2] == {"n": 0}
        s.publish({"n": 99, "end": True})  # the session's last state, then close at once
        s.close()
        assert stream.next()[2] == {"n": 99, "end": True}
    finally:
        stream.close()


def test_a_live_session_pushes_states_at_5_hz_or_more_on_its_own_clock(tmp_path):
    """calibrate --live --view on a simulated 50 Hz board (a pty): the
    states its stream brings while the board streams, counted per second
    of the session's own clock (each state's elapsed_s)."""
    pytest.importorskip("serial")
    pytest.importorskip("plotly")
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from live_view_session import ViewSession

    from ecompass import live_view

    assert live_view.VIEW_INTERVAL_S <= 1 / 5
    session = ViewSession(tmp_path, 800, 50.0)
    try:
        url = urllib.parse.urlsplit(session.url)
        token = urllib.parse.parse_qs(url.query)["token"][0]
        stream = _Stream(port=url.port, token=token)
        try:
            session.go()
            states = []
            while not states or not states[-1]["ended"]:
                states.append(stream.next()[2]["live"])
        finally:
            stream.close()
        code, _ = session.finish()
        assert code == 0, "".join(session.stderr)
    finally:
        session.kill()
    streaming = [x for x in states if 0 < x["samples"] < 800 and not x["ended"]]
    span_s = streaming[-1]["elapsed_s"] - streaming[0]["elapsed_s"]
    rate_hz = (len(streaming) - 1) / span_s
    print(f"{len(streaming)} states over {span_s:.1f} s of the session: {rate_hz:.1f} Hz")
    assert span_s > 5.0  # the board streams 16 s: the count covers most of it
    assert rate_hz >= 5.0
    assert states[-1]["samples"] == 800


def test_hal_solve_live_with_view_serves_the_poses_and_solves_as_without(tmp_path):
    """hal solve --live --view on a simulated six-pose log: the URL on
    stderr, stdout the same mapping as without --view, and the stream's
    states are the accelerometer's readings with what is awaited."""
    pytest.importorskip("plotly")
    import subprocess
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import live_board

    sim = live_board.board_samples(1000, 1, "six-pose", "ned", "-z,+x,-y", "+y,+z,+x")
    log = tmp_path / "poses.txt"
    log.write_text(
        "".join(live_board.raw_line(a, m) for a, m in zip(sim.accel_g, sim.mag_ut, strict=True))
    )
    cmd = [sys.executable, "-m", "ecompass", "hal", "solve", "--live", str(log), "--frame", "ned"]
    plain = subprocess.run(cmd, capture_output=True, text=True, timeout=WAIT_S)
    viewed = subprocess.run([*cmd, "--view"], capture_output=True, text=True, timeout=WAIT_S)
    assert plain.returncode == 0, plain.stderr
    assert viewed.returncode == 0, viewed.stderr
    assert json.loads(viewed.stdout) == json.loads(plain.stdout)
    assert json.loads(plain.stdout)["accel"] == ["-z", "+x", "-y"]
    url = [x for x in viewed.stderr.splitlines() if x.startswith("ecompass: view: ")]
    assert len(url) == 1 and url[0].split()[2].startswith("http://127.0.0.1:")
    assert "view:" not in plain.stderr


def test_hal_state_draws_the_readings_and_names_the_pose_awaited():
    pytest.importorskip("plotly")
    import numpy as np

    from ecompass import live_view

    view = live_view.LiveView(ViewServer({}, render=_page), "board")
    try:
        for k in range(30):
            view.add(np.r_[0.0, 0.0, 1.0 + 0.001 * k, 20.0, 0.0, 40.0])
        state = live_view.hal_state(view, "waiting for pose x_down")
    finally:
        view.close()
    assert state["sensor"] == "accel"
    assert len(state["points"]["raw"]) == 30
    assert state["points"]["raw"][-1] == pytest.approx([0.0, 0.0, 1.029])
    assert state["live"]["samples"] == 30
    assert state["live"]["message"] == "waiting for pose x_down"
    assert state["live"]["ended"] is False
