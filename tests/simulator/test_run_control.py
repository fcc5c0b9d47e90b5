"""Run control of the sim over the bus: pause, resume, status, reset, and the errors."""

from __future__ import annotations

import threading
import time

import pytest
import zenoh

from simulator import bus, messages
from simulator.messages import Event, PilotInput, State
from simulator.sim_node import SimConfig, SimNode
from tests.helpers import wait_until

RUN = "control"


@pytest.fixture
def flying(session: zenoh.Session):
    """A real-time sim on the test's bus, its States and Events as a subscriber sees them."""
    states: list[State] = []
    events: list[Event] = []

    def on_sample(sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic == "state":
            states.append(messages.decode(sample.payload.to_bytes(), State))
        elif topic == "events":
            events.append(messages.decode(sample.payload.to_bytes(), Event))

    subscriber = session.declare_subscriber(bus.key(RUN, "**"), on_sample)
    node = SimNode(SimConfig(run=RUN), session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()
    assert wait_until(lambda: len(states) > 20)
    yield states, events
    stop.set()
    thread.join(10)
    node.close()
    subscriber.undeclare()


def test_pause_stops_sim_time_and_resume_goes_on_from_the_next_tick(session, flying) -> None:
    states, events = flying
    paused = bus.send_command(session, RUN, "pause")
    assert paused.ok and paused.paused
    time.sleep(0.1)
    count = len(states)
    time.sleep(0.5)
    assert len(states) == count  # no ticks while paused
    status = bus.send_command(session, RUN, "status")
    assert status.paused and status.t_s == pytest.approx(states[-1].t_ns / 1e9 + 0.002)
    assert not bus.send_command(session, RUN, "resume").paused
    assert wait_until(lambda: len(states) > count + 50)
    assert [s.seq for s in states] == list(range(len(states)))  # nothing skipped, nothing repeated
    assert [e.kind for e in events if e.kind in ("paused", "resumed")] == ["paused", "resumed"]


def test_reset_puts_the_aircraft_back_at_its_trim_and_forgets_the_pilot(session, flying) -> None:
    states, events = flying
    pilot = session.declare_publisher(bus.key(RUN, "pilot"))
    pilot.put(messages.encode(PilotInput(t_ns=0, seq=0, stick_roll=0.5, source="test")))
    assert wait_until(lambda: abs(states[-1].euler_rad[0]) > 0.2)  # banked
    trim_controls = states[0].controls
    assert bus.send_command(session, RUN, "reset").ok
    assert wait_until(lambda: any(e.kind == "reset" for e in events))
    reset_t = next(e.t_ns for e in events if e.kind == "reset")
    assert wait_until(lambda: states[-1].t_ns >= reset_t)  # the event goes out before that tick's State
    after = next(s for s in states if s.t_ns == reset_t)
    assert after.position_ned_m == states[0].position_ned_m
    assert after.euler_rad == states[0].euler_rad and after.controls == trim_controls
    assert after.t_ns > states[0].t_ns  # sim time goes on


def test_commands_nobody_answers_and_unknown_commands_are_clear_errors(session, flying) -> None:
    with pytest.raises(bus.BusError, match="no node of run 'control' answered 'seek'"):
        bus.send_command(session, RUN, "seek", messages.SeekRequest(t_s=1.0), timeout_s=0.5)
    with pytest.raises(bus.BusError, match="unknown command 'explode'"):
        bus.send_command(session, RUN, "explode")
    # A malformed request to a command that takes none is still answered (the payload is ignored).
    replies = list(session.get(bus.command_key(RUN, "status"), payload=b"garbage", timeout=5))
    assert messages.decode(replies[0].ok.payload.to_bytes(), messages.CommandReply).ok


def test_load_flies_another_aircraft_then_a_scenario_without_sim_time_going_back(session, flying) -> None:
    """``load``: the F-16 at its default trim from the next tick, then the C172 take-off scenario (on
    its gear on the runway); sim time and State seq run on without a gap, each load is an Event, and a
    second and third RunInfo say what flies; an unknown aircraft or both fields at once are refused
    with the reason (the available aircraft named), and the present aircraft keeps flying."""
    states, events = flying
    runs: list[messages.RunInfo] = []
    subscriber = session.declare_subscriber(
        bus.key(RUN, "run"), lambda s: runs.append(messages.decode(s.payload.to_bytes(), messages.RunInfo))
    )
    try:
        reply = bus.send_command(session, RUN, "load", messages.LoadRequest(aircraft="f16"), 30.0)
        assert reply.ok and reply.loaded == "aircraft f16"
        assert wait_until(lambda: states[-1].aircraft == "f16")
        first = next(s for s in states if s.aircraft == "f16")
        assert first.h_msl_m == pytest.approx(3048.0, abs=1e-6)  # the F-16's own trim altitude
        bad = bus.send_command(session, RUN, "load", messages.LoadRequest(aircraft="wright-flyer"), 30.0)
        assert not bad.ok and "unknown aircraft 'wright-flyer'; available: c172, f16" in bad.error
        both = bus.send_command(session, RUN, "load", messages.LoadRequest(aircraft="c172", scenario="x"))
        assert not both.ok and "exactly one" in both.error
        reply = bus.send_command(session, RUN, "load", messages.LoadRequest(scenario="c172-takeoff"), 30.0)
        assert reply.ok
        assert wait_until(lambda: states[-1].aircraft == "c172")
        on_runway = next(s for s in states if s.aircraft == "c172")
        assert on_runway.h_msl_m < 2.0 and abs(on_runway.v_ned_mps[0]) < 1e-6
        assert wait_until(lambda: len(runs) == 2)
    finally:
        subscriber.undeclare()
    assert [s.seq for s in states] == list(range(len(states)))  # sim time never went back
    assert [r.aircraft for r in runs] == ["f16", "c172"] and [r.seq for r in runs] == [1, 2]
    assert runs[1].scenario.endswith("c172-takeoff.toml") and runs[0].t_ns == first.t_ns
    assert [e.text.split(":")[0] for e in events if e.kind == "loaded"] == [
        "aircraft f16",
        "scenario c172-takeoff",
    ]
