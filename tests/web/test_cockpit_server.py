"""The cockpit server without a browser: pages, config, and pilot input validated before the bus."""

from __future__ import annotations

import array
import fcntl
import json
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
from tests.helpers import free_port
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
            replies.append(json.loads(socket.recv(timeout=5)))
        assert all(r["topic"] == "error" and "pilot input refused" in r["msg"] for r in replies)
        assert "$.stick_pitch" in replies[0]["msg"]  # the error names the field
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

    queryables = bus.serve_commands(session, RUN, {"speed": speed})
    try:
        with connect(cockpit.url.replace("http", "ws") + "ws") as socket:
            ok = _ask(socket, {"command": "speed", "request": {"speed": 2.5}, "id": 7})
            assert ok == {"id": 7, "command": "speed", "ok": True, "t_s": 1.5, "speed": 2.5, "paused": False}
            assert asked == [messages.SpeedRequest(speed=2.5)]
            bad = _ask(socket, {"command": "speed", "request": {"speed": -1}, "id": 8})
            assert not bad["ok"] and "speed" in bad["error"] and "$.speed" in bad["error"]
            unknown = _ask(socket, {"command": "autopilot", "id": 9})
            assert not unknown["ok"] and "unknown command 'autopilot'" in unknown["error"]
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
