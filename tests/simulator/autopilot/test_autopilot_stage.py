"""The autopilot through a real SimNode on a real Zenoh bus: the ``autopilot`` command, the status
topic, out-of-range refusals, pilot override, and an unknown law."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
import zenoh

from simulator import bus, messages
from simulator.aircraft import load_aircraft
from simulator.autopilot.law import AutopilotError
from simulator.messages import AutopilotRequest, AutopilotStatus, Event, PilotInput, State
from simulator.sim_node import SimConfig, SimNode
from simulator.trim import trim_straight_level
from tests.helpers import fly_and_collect, wait_until

RUN = "autopilot"


def test_autopilot_command_status_refusal_and_pilot_override(session: zenoh.Session) -> None:
    states: list[State] = []
    events: list[Event] = []
    statuses: list[AutopilotStatus] = []

    def on_sample(sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        data = sample.payload.to_bytes()
        if topic == "state":
            states.append(messages.decode(data, State))
        elif topic == "events":
            events.append(messages.decode(data, Event))
        elif topic == "autopilot":
            statuses.append(messages.decode(data, AutopilotStatus))

    subscriber = session.declare_subscriber(bus.key(RUN, "**"), on_sample)
    node = SimNode(SimConfig(run=RUN, rate_hz=100.0), session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()
    try:
        assert wait_until(lambda: len(states) > 10)
        h0 = states[-1].h_msl_m
        engage = AutopilotRequest(
            engage=("altitude_hold", "heading_hold"), targets={"altitude_m": h0 + 30.0, "heading_rad": 0.1}
        )
        reply = bus.send_command(
            session, RUN, "autopilot", engage, timeout_s=30.0
        )  # the first builds the law
        assert reply.ok, reply.error
        assert reply.autopilot is not None and reply.autopilot.law == "flightloop"
        assert set(reply.autopilot.engaged) >= {"altitude_acquire", "heading_hold", "yaw_damper"}
        assert reply.autopilot.targets["altitude_m"] == pytest.approx(h0 + 30.0)
        assert wait_until(lambda: states[-1].h_msl_m > h0 + 3.0 and states[-1].euler_rad[0] > 0.02)
        assert any("heading_hold" in s.engaged for s in statuses)  # published on the topic

        far = AutopilotRequest(targets={"altitude_m": 1e6})
        refused = bus.send_command(session, RUN, "autopilot", far, timeout_s=10.0)
        assert not refused.ok
        assert "altitude_m" in refused.error and "allowed" in refused.error
        unknown = bus.send_command(
            session, RUN, "autopilot", AutopilotRequest(engage=("warp",)), timeout_s=10.0
        )
        assert not unknown.ok and "unknown mode 'warp'" in unknown.error
        kept = bus.send_command(session, RUN, "autopilot", AutopilotRequest(), timeout_s=10.0)
        assert kept.autopilot.targets["altitude_m"] == pytest.approx(h0 + 30.0)  # nothing of them applied

        pilot = session.declare_publisher(bus.key(RUN, "pilot"))
        pilot.put(messages.encode(PilotInput(t_ns=0, seq=0, stick_pitch=0.3, source="test")))
        assert wait_until(lambda: any(e.kind == "autopilot_disconnect" for e in events))
        disconnect = next(e for e in events if e.kind == "autopilot_disconnect")
        assert "pitch axis" in disconnect.text and "altitude" in disconnect.text
        after = bus.send_command(session, RUN, "autopilot", AutopilotRequest(), timeout_s=10.0).autopilot
        assert "heading_hold" in after.engaged  # the roll axis flies on
        assert not {"altitude_acquire", "altitude_hold"} & set(after.engaged)
        pilot.undeclare()
    finally:
        stop.set()
        thread.join(10)
        node.close()
        subscriber.undeclare()
    assert math.isfinite(states[-1].h_msl_m)


def test_an_unknown_law_is_a_clear_error(session: zenoh.Session) -> None:
    with pytest.raises(ValueError, match=r"unknown autopilot law 'hal9000'; the laws are .*flightloop"):
        SimNode(SimConfig(run=RUN, autopilot_law="hal9000"), session)


def test_configured_requests_fly_from_the_first_tick_with_status_at_2_hz(session: zenoh.Session) -> None:
    climb = AutopilotRequest(engage=("vertical_speed", "cas_hold"), targets={"vertical_speed_mps": 2.0})
    config = SimConfig(run="configured", rate_hz=100.0, mode="fast", duration_s=10.0, autopilot=(climb,))
    _summary, got = fly_and_collect(session, config, {"state": State, "autopilot": AutopilotStatus})
    states, statuses = got["state"], got["autopilot"]
    assert len(states) == 1000
    assert statuses[0].t_ns == 0 and statuses[0].reason == "configuration"
    assert statuses[0].engaged == ("vertical_speed", "cas_hold")
    assert 20 <= len(statuses) <= 24  # 2 Hz over 10 s, and the engagement
    climb_rate = -np.array([s.v_ned_mps[2] for s in states])
    assert abs(climb_rate[-100:].mean() - 2.0) < 0.1  # climbing at the selected 2 m/s
    jump = abs(
        states[0].controls.elevator_rad - trim_straight_level(load_aircraft("navion")).controls.elevator_rad
    )
    assert jump < 1e-3  # engaged where the aircraft was; the new target's pitch command is rate limited


def test_a_refused_configured_request_ends_the_run_naming_the_range(session: zenoh.Session) -> None:
    bad = AutopilotRequest(engage=("vertical_speed",), targets={"vertical_speed_mps": 500.0})
    node = SimNode(SimConfig(run="refused", mode="fast", duration_s=1.0, autopilot=(bad,)), session)
    try:
        with pytest.raises(AutopilotError, match=r"vertical_speed_mps = 500.0 is out of range: allowed"):
            node.run(threading.Event())
    finally:
        node.close()
