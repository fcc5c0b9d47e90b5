"""The cockpit server without a browser: pages, config, and pilot input validated before the bus."""

from __future__ import annotations

import json
import threading
import urllib.error
import urllib.request

import pytest
import zenoh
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
