"""The bus: sessions on loopback, node presence, and messages between any two nodes."""

from __future__ import annotations

import threading

import pytest

from simulator import bus


def test_two_nodes_that_connect_to_the_first_hear_each_other(endpoint: str) -> None:
    """Zenoh peers don't forward for each other: each node must be reachable directly (gossip)."""
    first, second, third = (bus.open_session(endpoint) for _ in range(3))
    received = threading.Event()
    subscriber = third.declare_subscriber("flightloop/t/pilot", lambda _sample: received.set())
    token = bus.announce(third, "t", "listener")
    try:
        bus.wait_for_nodes(second, "t", ["listener"], timeout_s=10)
        publisher = second.declare_publisher("flightloop/t/pilot")
        for _ in range(100):
            publisher.put(b"{}")
            if received.wait(0.05):
                break
        assert received.is_set()
    finally:
        token.undeclare()
        subscriber.undeclare()
        for session in (third, second, first):
            session.close()


def test_presence_and_a_node_that_never_comes(session, endpoint: str) -> None:
    other = bus.open_session(endpoint)
    token = bus.announce(other, "run-a", "recorder")
    try:
        bus.wait_for_nodes(session, "run-a", ["recorder"], timeout_s=10)
        assert "recorder" in bus.nodes_present(session, "run-a")
        with pytest.raises(bus.BusError, match="viewer did not join run 'run-a'"):
            bus.wait_for_nodes(session, "run-a", ["viewer"], timeout_s=0.5)
        with pytest.raises(bus.BusError, match="gave up"):
            bus.wait_for_nodes(session, "run-a", ["viewer"], timeout_s=10, give_up=lambda: "gave up")
    finally:
        token.undeclare()
        other.close()


@pytest.mark.parametrize("endpoint_text", ["127.0.0.1:7447", "tcp/127.0.0.1", "tcp//:1", ""])
def test_malformed_endpoints_are_refused(endpoint_text: str) -> None:
    with pytest.raises(bus.BusError, match="bad bus endpoint"):
        bus.open_session(endpoint_text)


@pytest.mark.parametrize("run", ["", "a/b", "x" * 65, "white space", "star*"])
def test_bad_run_names_are_refused(run: str) -> None:
    with pytest.raises(bus.BusError, match="bad run name"):
        bus.check_run_name(run)
