"""The cockpit server without a browser: pages, config, pilot input validated before the bus, the input
mapping (dead zone, expo, trim) applied to the page's raw axes, and run-control commands."""

from __future__ import annotations

import array
import fcntl
import json
import queue
import socket
import termios
import threading
import time
import urllib.error
import urllib.request

import pytest
import zenoh
from viewer_harness import Circle
from websockets.sync.client import connect

from simulator import bus, messages
from simulator.messages import PilotInput
from tests.helpers import free_port, wait_until
from web.cockpit import CockpitServer

RUN = "cockpit-server"
BAD_INPUTS = ('{"t_ns": 1, "seq": 1, "stick_pitch": 5}', "not json", '{"t_ns": 1, "seq": 2, "pedal": NaN}')


@pytest.fixture
def cockpit(session: zenoh.Session):
    server = CockpitServer(session, RUN, "127.0.0.1", free_port(), view_url="http://127.0.0.1:1/")
    server.start()
    yield server
    server.close()


def test_serves_the_page_and_its_config(cockpit: CockpitServer) -> None:
    page = urllib.request.urlopen(cockpit.url, timeout=5).read().decode()
    assert '<canvas id="pfd"' in page
    assert b"WebSocket" in urllib.request.urlopen(cockpit.url + "cockpit.js", timeout=5).read()
    config = json.load(urllib.request.urlopen(cockpit.url + "config.json", timeout=5))
    assert config == {"run": RUN, "view_url": "http://127.0.0.1:1/"}
    with pytest.raises(urllib.error.HTTPError, match="404"):
        urllib.request.urlopen(cockpit.url + "../etc/passwd", timeout=5)


def test_valid_input_reaches_the_bus_byte_for_byte_and_bad_input_is_refused(
    cockpit: CockpitServer, session: zenoh.Session
) -> None:
    received: list[bytes] = []
    arrived = threading.Event()

    def on_pilot(sample: zenoh.Sample) -> None:
        received.append(sample.payload.to_bytes())
        arrived.set()

    subscriber = session.declare_subscriber(bus.key(RUN, "pilot"), on_pilot)
    good = messages.encode(PilotInput(t_ns=1, seq=0, stick_pitch=0.25, source="test"))
    with connect(cockpit.url.replace("http", "ws") + "ws") as socket:
        replies = []
        for bad in BAD_INPUTS:
            socket.send(bad)
            replies.append(_next(socket, "error"))
        assert all("pilot input refused" in r for r in replies)
        assert "$.stick_pitch" in replies[0]  # the error names the field
        socket.send(good.decode())
        assert arrived.wait(5)
    subscriber.undeclare()
    assert received == [good]
    assert cockpit.inputs_refused == 3 and cockpit.inputs_published == 1


def test_a_taken_port_is_a_clear_error(session: zenoh.Session, cockpit: CockpitServer) -> None:
    second = CockpitServer(session, RUN, "127.0.0.1", cockpit.port, view_url="")
    with pytest.raises(OSError, match=f"cannot listen on 127.0.0.1:{cockpit.port}"):
        second.start()
    second.close()


def _ask(socket, frame: dict) -> dict:
    socket.send(json.dumps(frame))
    while True:
        reply = json.loads(socket.recv(timeout=10))
        if reply["topic"] == "reply":
            return reply["msg"]


def test_commands_from_the_page_reach_the_node_and_every_failure_is_a_clear_reply(
    cockpit: CockpitServer, session: zenoh.Session
) -> None:
    asked: list[object] = []

    def speed(request: object) -> messages.CommandReply:
        asked.append(request)
        return messages.CommandReply(ok=True, t_s=1.5, speed=request.speed, paused=False)  # type: ignore[attr-defined]

    def autopilot(request: object) -> messages.CommandReply:
        status = messages.AutopilotStatus(t_ns=0, seq=0, engaged=request.engage, targets=request.targets)  # type: ignore[attr-defined]
        return messages.CommandReply(ok=True, t_s=2.0, autopilot=status)

    queryables = bus.serve_commands(session, RUN, {"speed": speed, "autopilot": autopilot})
    try:
        with connect(cockpit.url.replace("http", "ws") + "ws") as socket:
            ok = _ask(socket, {"command": "speed", "request": {"speed": 2.5}, "id": 7})
            assert ok == {"id": 7, "command": "speed", "ok": True, "t_s": 1.5, "speed": 2.5, "paused": False}
            assert asked == [messages.SpeedRequest(speed=2.5)]
            bad = _ask(socket, {"command": "speed", "request": {"speed": -1}, "id": 8})
            assert not bad["ok"] and "speed" in bad["error"] and "$.speed" in bad["error"]
            request = {"engage": ["altitude_hold"], "targets": {"altitude_m": 1100.0}}
            engaged = _ask(socket, {"command": "autopilot", "request": request, "id": 11})
            assert engaged["ok"] and engaged["autopilot"]["engaged"] == ["altitude_hold"]  # a nested message
            assert engaged["autopilot"]["targets"] == {"altitude_m": 1100.0}
            unknown = _ask(socket, {"command": "warp", "id": 9})
            assert not unknown["ok"] and "unknown command 'warp'" in unknown["error"]
            nobody = _ask(socket, {"command": "pause", "id": 10})
            assert nobody == {"id": 10, "command": "pause", "ok": False, "error": nobody["error"]}
            assert f"no node of run {RUN!r} answered 'pause'" in nobody["error"]
            malformed = _ask(socket, {"command": 5})
            assert not malformed["ok"] and "command refused" in malformed["error"]
    finally:
        for queryable in queryables:
            queryable.undeclare()
    assert len(asked) == 1  # the bad request never reached the node


def test_a_client_that_never_reads_holds_up_neither_the_other_pages_nor_commands(
    session: zenoh.Session,
) -> None:
    """A stalled browser fills its own socket and its own push task waits; the other page still gets
    the latest State, and its commands are still answered. The stalled client has a 4 KiB receive
    buffer, and States go out at 500 Hz, so its socket is full within a second or two."""
    server = CockpitServer(session, RUN, "127.0.0.1", free_port(), view_url="", push_hz=500.0)
    server.start()
    stalled_sock = socket.socket()
    stalled_sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    stalled_sock.connect(("127.0.0.1", server.port))
    connect(f"ws://127.0.0.1:{server.port}/ws", sock=stalled_sock)  # and never read from again
    publisher = session.declare_publisher(bus.key(RUN, "state"))
    circle = Circle()
    try:
        with connect(server.url.replace("http", "ws") + "ws") as page:
            seen = []
            for seq in range(2500):  # 5 s at 500 Hz
                publisher.put(messages.encode(circle.state(seq / 500.0, seq)))
                time.sleep(0.002)
                while True:
                    try:
                        frame = json.loads(page.recv(timeout=0))
                    except TimeoutError:
                        break
                    if frame["topic"] == "state":
                        seen.append(frame["msg"]["seq"])
            waiting = array.array("i", [0])
            fcntl.ioctl(stalled_sock, termios.FIONREAD, waiting)
            assert waiting[0] > 2000  # the stalled client's buffer filled up: it really is stalled
            assert len(seen) > 500 and seen == sorted(seen)  # the page kept up all along
            deadline = time.monotonic() + 5
            while seen[-1] != 2499 and time.monotonic() < deadline:
                frame = json.loads(page.recv(timeout=5))
                if frame["topic"] == "state":
                    seen.append(frame["msg"]["seq"])
            assert seen[-1] == 2499  # and has the last State
            reply = _ask(page, {"command": "status", "id": 1})  # commands still go through
            assert reply["command"] == "status" and "no node" in reply["error"]
    finally:
        publisher.undeclare()
        stalled_sock.close()
        server.close()


def _next(socket, topic: str) -> dict:
    """The next frame of ``topic`` the page is sent (others skipped)."""
    while True:
        frame = json.loads(socket.recv(timeout=10))
        if frame["topic"] == topic:
            return frame["msg"]


def test_raw_axes_are_mapped_dead_zone_expo_and_trim_before_the_bus(
    cockpit: CockpitServer, session: zenoh.Session
) -> None:
    """The page sends raw axes; the sim is sent them through the pilot's mapping. Figures by hand from
    pilot_models.input_mapping's definition: dead zone d rescales |r| > d to (|r| − d)/(1 − d); expo e
    gives (1 − e)·x + e·x³; the trim adds, and the sum is clipped to ±1."""
    published: queue.SimpleQueue[PilotInput] = queue.SimpleQueue()
    subscriber = session.declare_subscriber(
        bus.key(RUN, "pilot"), lambda s: published.put(messages.decode(s.payload.to_bytes(), PilotInput))
    )

    def sent(socket, seq: int, **raw: float) -> PilotInput:
        socket.send(json.dumps({"raw": {"t_ns": 5, "seq": seq, "source": "browser-test", **raw}}))
        return published.get(timeout=5)

    try:
        with connect(cockpit.url.replace("http", "ws") + "ws") as socket:
            mapping = _next(socket, "mapping")  # sent on connecting: the defaults
            assert mapping["pitch"] == {"dead_zone": 0.05, "expo": 0.0, "trim": 0.0, "trim_step": 0.01,
                                        "trim_limit": 0.5}  # fmt: skip
            inside = sent(socket, 0, pitch=0.04, roll=-0.049, pedal=0.05)
            assert (inside.stick_pitch, inside.stick_roll, inside.pedal) == (0.0, 0.0, 0.0)
            assert inside.source == "browser-test" and inside.throttle is None and inside.seq == 0
            assert sent(socket, 1, roll=0.525).stick_roll == pytest.approx(0.5)  # (0.525 − 0.05) / 0.95
            echoed = _next(socket, "pilot")  # the page is shown what the sim was sent
            assert echoed["seq"] in (0, 1)

            socket.send(json.dumps({"mapping": {"axis": "roll", "expo": 0.5}}))
            assert _next(socket, "mapping")["roll"]["expo"] == 0.5
            assert sent(socket, 2, roll=0.525).stick_roll == pytest.approx(0.5 * 0.5 + 0.5 * 0.125)
            assert sent(socket, 3, roll=-1.0).stick_roll == pytest.approx(-1.0)  # same full deflection

            for _ in range(3):  # three presses of pitch trim nose up
                socket.send(json.dumps({"trim": {"axis": "pitch", "direction": 1}}))
            assert wait_until(lambda: cockpit.mapping.trims["pitch"] == pytest.approx(0.03))
            assert sent(socket, 4).stick_pitch == pytest.approx(0.03)  # stick centred: the trim alone
            assert sent(socket, 5, pitch=1.0, throttle=0.7).stick_pitch == 1.0  # clipped
            assert published.empty()

            socket.send(json.dumps({"mapping": {"axis": "pitch", "dead_zone": 1.5}}))
            error = _next(socket, "error")
            assert "mapping refused" in error and "dead_zone must be within [0.0, 0.99], got 1.5" in error
            socket.send(json.dumps({"trim": {"axis": "yaw", "direction": 1}}))
            assert "$.trim.axis" in _next(socket, "error")
            socket.send(json.dumps({"raw": {"t_ns": 1, "seq": 6, "pitch": 1.5}}))
            assert "$.raw.pitch" in _next(socket, "error")
    finally:
        subscriber.undeclare()
    assert cockpit.mapping.axes["pitch"].dead_zone == 0.05  # the refused change changed nothing
