"""The sim node on a real bus: pilot input reaches the controls; bad input is counted and dropped."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import zenoh

from simulator import bus, messages
from simulator.messages import Event, LoopStats, PilotInput, State
from simulator.sim_node import SimConfig, SimNode
from tests.helpers import wait_until


class Collector:
    """Every State, LoopStats and Event of a run, decoded, as a test subscriber sees them.

    One subscriber for the whole run: Zenoh runs each subscriber's callbacks on a thread of its own,
    so only one subscriber sees the sim's messages in the order they were published.
    """

    def __init__(self, session: zenoh.Session, run: str) -> None:
        self.states: list[State] = []
        self.loop: list[LoopStats] = []
        self.events: list[Event] = []
        self._lists = {
            "state": (self.states, State),
            "loop": (self.loop, LoopStats),
            "events": (self.events, Event),
        }
        self._subscriber = session.declare_subscriber(bus.key(run, "**"), self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic in self._lists:
            target, kind = self._lists[topic]
            target.append(messages.decode(sample.payload.to_bytes(), kind))

    def ended(self) -> bool:
        """Whether the run's last message (the run_ended event) has arrived."""
        return bool(self.events) and self.events[-1].kind == messages.RUN_ENDED


def fly_in_thread(
    session: zenoh.Session, config: SimConfig
) -> tuple[SimNode, threading.Event, threading.Thread]:
    node = SimNode(config, session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()
    return node, stop, thread


@contextmanager
def flying(session: zenoh.Session, config: SimConfig) -> Iterator[SimNode]:
    """A real-time run on a thread for the ``with`` block; stopped and closed after it."""
    node, stop, thread = fly_in_thread(session, config)
    try:
        yield node
    finally:
        stop.set()
        thread.join(10)
        node.close()


def test_pilot_input_moves_the_surfaces_and_bad_input_is_rejected(session: zenoh.Session) -> None:
    run = "pilot-test"
    collector = Collector(session, run)
    pilot = session.declare_publisher(bus.key(run, "pilot"))
    with flying(session, SimConfig(run=run, mode="realtime")):
        assert wait_until(lambda: len(collector.states) > 50)
        trim = collector.states[-1].controls
        cockpit = Cockpit(
            session, run, PilotInput(t_ns=0, seq=0, stick_pitch=0.5, throttle=0.9, source="test")
        )
        assert wait_until(lambda: collector.states[-1].controls.throttle == 0.9)
        flown = collector.states[-1].controls
        assert flown.elevator_rad < trim.elevator_rad  # aft stick: trailing edge up
        assert flown.aileron_rad == trim.aileron_rad
        # Malformed JSON, an out-of-range stick and a NaN are each counted, reported and dropped.
        for bad in (b"{not json", b'{"t_ns":0,"seq":1,"stick_pitch":3.0}', b'{"t_ns":0,"seq":2,"pedal":NaN}'):
            pilot.put(bad)
        assert wait_until(lambda: collector.loop and collector.loop[-1].rejected_messages_total == 3)
        assert wait_until(lambda: any(e.kind == "bad_message" for e in collector.events))
        assert collector.states[-1].controls.throttle == 0.9  # the last good input still holds
        cockpit.close()
    assert wait_until(collector.ended)


class Cockpit:
    """Sends one PilotInput 50 times a second on a thread of its own, as the cockpit page does."""

    def __init__(self, session: zenoh.Session, run: str, message: PilotInput) -> None:
        self._publisher = session.declare_publisher(bus.key(run, "pilot"))
        self._message, self._stop = message, threading.Event()
        self._thread = threading.Thread(target=self._send, daemon=True)
        self._thread.start()

    def _send(self) -> None:
        while not self._stop.wait(0.02):
            self._publisher.put(messages.encode(self._message))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self._publisher.undeclare()


def test_when_pilot_input_stops_arriving_the_sim_holds_trim_and_says_so(session: zenoh.Session) -> None:
    """A cockpit that dies with the stick aft: after HUMAN_INPUT_TIMEOUT_S of silence the real-time run
    flies the trim again (an Event ``pilot_input_lost`` names the source), and takes the input back when it
    comes again (``pilot_input_resumed``)."""
    from simulator.sim_node import HUMAN_INPUT_TIMEOUT_S

    run = "input-loss-test"
    collector = Collector(session, run)
    aft = PilotInput(t_ns=0, seq=0, stick_pitch=0.5, source="test cockpit")
    with flying(session, SimConfig(run=run, mode="realtime")):
        assert wait_until(lambda: len(collector.states) > 50)
        trim = collector.states[-1].controls
        cockpit = Cockpit(session, run, aft)
        assert wait_until(lambda: collector.states[-1].controls.elevator_rad < trim.elevator_rad)
        cockpit.close()
        stopped = time.monotonic()
        assert wait_until(lambda: collector.states[-1].controls == trim, timeout_s=HUMAN_INPUT_TIMEOUT_S + 5)
        held_s = time.monotonic() - stopped  # wall time the run still flew the last input
        assert 0.9 * HUMAN_INPUT_TIMEOUT_S < held_s < HUMAN_INPUT_TIMEOUT_S + 1.0
        lost = [e for e in collector.events if e.kind == "pilot_input_lost"]
        assert len(lost) == 1 and "'test cockpit'" in lost[0].text
        cockpit = Cockpit(session, run, aft)
        assert wait_until(lambda: any(e.kind == "pilot_input_resumed" for e in collector.events))
        assert wait_until(lambda: collector.states[-1].controls.elevator_rad < trim.elevator_rad)
        cockpit.close()
    assert wait_until(collector.ended)


def test_without_pilot_input_the_sim_holds_trim(session: zenoh.Session) -> None:
    run = "trim-test"
    collector = Collector(session, run)
    node, _stop, thread = fly_in_thread(session, SimConfig(run=run, mode="fast", duration_s=20.0))
    thread.join(60)
    assert not thread.is_alive()
    assert wait_until(collector.ended)
    node.close()
    first, last = collector.states[0], collector.states[-1]
    assert len(collector.states) == 10_000
    assert first.controls == last.controls
    assert abs(last.h_msl_m - first.h_msl_m) < 1.0
    assert abs(last.tas_mps - first.tas_mps) < 0.1
    assert abs(last.euler_rad[0]) < 1e-6  # wings stay level
    assert abs(last.euler_rad[1] - first.euler_rad[1]) < 1e-3
