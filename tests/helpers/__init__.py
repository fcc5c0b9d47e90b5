"""What the tests share: the repo, the flightloop command, free ports; small programs run as processes."""

from __future__ import annotations

import socket
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import zenoh

from simulator import bus, messages
from simulator.sim_node import RunSummary, SimConfig, SimNode

REPO = Path(__file__).resolve().parents[2]
FLIGHTLOOP = [sys.executable, "-m", "simulator.cli"]
"""The ``flightloop`` console script, run from this interpreter."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_until(condition: Callable[[], object], timeout_s: float = 20.0) -> bool:
    """Poll ``condition`` every 10 ms until it is true (True) or ``timeout_s`` has passed (False)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return False


def fly_and_collect(
    session: zenoh.Session, config: SimConfig, types: dict[str, type]
) -> tuple[RunSummary, dict[str, list]]:
    """Fly ``config`` (a fast-mode run) with a SimNode in this process on ``session``; return its
    RunSummary and every message of the topics in ``types`` (topic name -> message class) of its run,
    decoded, in arrival order, once every State of the run has arrived."""
    got: dict[str, list] = {topic: [] for topic in types}

    def on_sample(sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic in types:
            got[topic].append(messages.decode(sample.payload.to_bytes(), types[topic]))

    subscriber = session.declare_subscriber(bus.key(config.run, "**"), on_sample)
    try:
        node = SimNode(config, session)
        try:
            summary = node.run(threading.Event())
        finally:
            node.close()
        if "state" in got:
            wait_until(lambda: len(got["state"]) >= summary.ticks)
    finally:
        subscriber.undeclare()
    return summary, got
