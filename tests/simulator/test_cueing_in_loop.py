"""Motion cueing in the sim loop on a real bus: platform commands, the head's motion, switches, faults."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import zenoh

import cueing.washout
from cueing.experiment import envelope_violations
from cueing.platform import moog_6dof2000e
from cueing.washout import head_specific_force
from simulator import bus, messages
from simulator.cueing_stage import DEFAULT_HEAD_FROM_CG_BODY_M
from simulator.messages import (
    CueingRequest,
    CueingState,
    Event,
    LoopStats,
    PilotInput,
    PlatformCommand,
    RunInfo,
    State,
)
from simulator.sim_node import SimConfig, SimNode
from tests.helpers import wait_until

RUN = "cueing"


class Topics:
    """Every message of the run, decoded, by topic."""

    def __init__(self, session: zenoh.Session) -> None:
        self.types = {"state": State, "platform": PlatformCommand, "cueing": CueingState, "events": Event}
        self.types.update(loop=LoopStats, run=RunInfo)
        self.got: dict[str, list] = {topic: [] for topic in self.types}
        self._sub = session.declare_subscriber(bus.key(RUN, "**"), self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic in self.types:
            self.got[topic].append(messages.decode(sample.payload.to_bytes(), self.types[topic]))

    def __getitem__(self, topic: str) -> list:
        return self.got[topic]

    def kinds(self) -> list[str]:
        return [event.kind for event in self.got["events"]]

    def close(self) -> None:
        self._sub.undeclare()


def legs_of(commands: list[PlatformCommand]) -> np.ndarray:
    return np.array([c.leg_lengths_m for c in commands])


@pytest.fixture
def topics(session: zenoh.Session):
    collected = Topics(session)
    yield collected
    collected.close()


def test_a_fast_flight_drives_the_platform_at_its_rate_inside_the_envelope(session, topics) -> None:
    config = SimConfig(run=RUN, mode="fast", duration_s=6.0, cueing="classical", pilot="3-2-1-1")
    node = SimNode(config, session)
    node.run(threading.Event())
    node.close()
    assert wait_until(lambda: "run_ended" in topics.kinds())
    everything, states = topics["platform"], topics["state"]
    cues = topics["cueing"][:375]  # the flight's; the rest are from the way home
    assert [c.seq for c in everything] == list(range(len(everything)))
    # 500 Hz loop, 60 Hz platform: every 8 ticks (62.5 Hz), t_ns on the tick exactly, also after the end
    assert all(c.t_ns == 8 * k * 2_000_000 and c.period_ns == 16_000_000 for k, c in enumerate(everything))
    commands = [c for c in everything if c.mode == "running"]
    assert len(commands) == 375  # ticks 0, 8, ..., 2992 of 3000
    assert {c.algorithm for c in commands} == {"classical"}
    geometry = moog_6dof2000e()
    legs = legs_of(commands)
    assert envelope_violations(legs_of(everything), geometry, 0.016) == 0  # the way home included
    assert np.ptp(legs) > 0.01  # the 3-2-1-1 moves the platform
    # the run's end brings the platform home: stopping commands from tick 3000 until at rest in neutral,
    # then cueing_stopped, then run_ended
    home = everything[375:]
    neutral = geometry.neutral_leg_length_m
    assert np.max(np.abs(legs[-1] - neutral)) > 1e-3  # it was away from neutral when the flight ended
    assert home[0].t_ns == 3000 * 2_000_000 and {c.mode for c in home} == {"stopping"}
    assert {c.fault_reason for c in home} == {"run ended: flew 6 s"}
    assert (
        np.max(np.abs(legs_of(home[-1:]) - neutral)) < 1e-9 and np.max(np.abs(home[-1].leg_speeds_mps)) < 1e-9
    )
    assert 2 < len(home) < 120  # within 2 s
    kinds = topics.kinds()
    assert kinds.index("cueing_stopped") < kinds.index("run_ended")
    stopped = next(e for e in topics["events"] if e.kind == "cueing_stopped")
    assert "at rest in neutral" in stopped.text and f"after {len(home)} commands" in stopped.text
    # the head's motion is the CG's moved by f + ω̇ × r + ω × (ω × r), ω̇ over one cueing period
    by_t = {s.t_ns: s for s in states}
    omega = np.array([by_t[c.t_ns].omega_body_radps for c in cues])
    f_cg = np.array([by_t[c.t_ns].specific_force_body_mps2 for c in cues])
    omega_dot = np.vstack([np.zeros(3), np.diff(omega, axis=0) / 0.016])
    expected = head_specific_force(f_cg, omega, omega_dot, DEFAULT_HEAD_FROM_CG_BODY_M)
    assert np.array([c.specific_force_head_body_mps2 for c in cues]) == pytest.approx(expected, abs=1e-9)
    assert np.max(np.abs(expected - f_cg)) > 1e-3  # the head is not the CG
    assert np.array([c.omega_head_body_radps for c in cues]) == pytest.approx(omega, abs=0)
    loop = topics["loop"]
    assert all(s.cueing_max_us >= s.cueing_mean_us > 0.0 for s in loop if s.window_ticks >= 8)


def test_the_runs_washout_parameters_fly_are_recorded_and_come_back_on_a_switch(session) -> None:
    """Classical cueing with the roll rate scaled 1.0 (default 0.07) in a roll to a bank: the platform
    rolls further (the default's roll is mostly tilt coordination); RunInfo records the parameters; a
    live switch back to the run's algorithm flies them again, one to another algorithm its defaults."""
    parameters = {"angular_rate_scale": [1.0, 0.58, 0.14]}

    def fly(given: dict) -> tuple[np.ndarray, RunInfo, SimNode]:
        topics = Topics(session)
        config = SimConfig(
            run=RUN, mode="fast", duration_s=3.5, cueing="classical", pilot="bank-to-bank",
            cueing_parameters=given,
        )  # fmt: skip
        node = SimNode(config, session)
        node.run(threading.Event())
        assert wait_until(lambda: "run_ended" in topics.kinds())
        topics.close()
        roll = np.array([c.euler_rad[0] for c in topics["platform"] if c.mode == "running"])
        return roll, topics["run"][0], node

    default_roll, default_info, node = fly({})
    node.close()
    roll, info, node = fly(parameters)
    try:
        assert default_info.cueing == info.cueing == "classical"
        assert default_info.cueing_parameters == {} and info.cueing_parameters == parameters
        assert np.max(np.abs(default_roll)) > np.radians(0.05)  # the bank moves the platform a little
        # 0.073 against 0.039 rad, and they differ by more than the default's whole roll (0.054 rad)
        assert np.max(np.abs(roll)) > 1.5 * np.max(np.abs(default_roll))
        assert np.max(np.abs(roll - default_roll)) > np.max(np.abs(default_roll))
        assert node.cueing.handle_request(CueingRequest(algorithm="classical")).ok
        assert node.cueing._pending.algorithm.params.angular_rate_scale[0] == 1.0
        assert node.cueing.handle_request(CueingRequest(algorithm="optimal")).ok
        assert node.cueing._pending.algorithm.params == cueing.washout.OptimalParameters()
    finally:
        node.close()


class CrashingWashout:
    """Holds a pose for 0.3 s of steps, then raises: a broken algorithm."""

    name = "crashing"

    def initial_state(self) -> dict:
        return {"t_s": 0.0}

    def step(self, state, specific_force, omega, dt_s):
        state["t_s"] += dt_s
        if state["t_s"] > 0.3:
            raise RuntimeError("broken on purpose")
        return cueing.washout.ClassicalWashout().step(
            cueing.washout.ClassicalWashout().initial_state(), (2.0, 0.0, -9.8), (0.0, 0.0, 0.0), dt_s
        )


@pytest.fixture
def flying(session, topics, monkeypatch):
    """A real-time sim at 120 Hz with classical cueing at 60 Hz, banking on a stick input."""
    monkeypatch.setitem(cueing.washout.ALGORITHMS, "crashing", CrashingWashout)
    config = SimConfig(run=RUN, rate_hz=120.0, cueing="classical", cueing_rate_hz=60.0)
    node = SimNode(config, session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()
    pilot = session.declare_publisher(bus.key(RUN, "pilot"))
    pilot.put(messages.encode(PilotInput(t_ns=0, seq=0, stick_roll=0.2, source="test")))
    assert wait_until(lambda: len(topics["platform"]) > 60)
    yield topics
    stop.set()
    thread.join(10)
    node.close()
    pilot.undeclare()


def test_a_live_switch_cross_fades_inside_the_limits(session, flying) -> None:
    reply = bus.send_command(session, RUN, "cueing", CueingRequest(algorithm="optimal"))
    assert reply.ok and reply.algorithm == "optimal"
    assert wait_until(lambda: "cueing_switched" in flying.kinds())
    switched = next(e for e in flying["events"] if e.kind == "cueing_switched")
    assert "optimal" in switched.text and "cross-faded" in switched.text
    assert wait_until(lambda: any(c.t_ns > switched.t_ns + 1.5e9 for c in flying["platform"]))
    commands = list(flying["platform"])
    assert [c.seq for c in commands] == list(range(len(commands)))
    assert {c.algorithm for c in commands if c.t_ns >= switched.t_ns} == {"optimal"}
    assert envelope_violations(legs_of(commands), moog_6dof2000e(), 1 / 60) == 0
    # the cross-fade: a hard switch would jump from the old command to the new algorithm's neutral start;
    # faded over 1 s (60 steps), no step of the request moves a fifth of that
    requested = np.array([[*c.requested_position_m, *c.requested_euler_rad] for c in commands])
    at = next(k for k, c in enumerate(commands) if c.t_ns >= switched.t_ns)
    hard_jump = np.abs(requested[at - 1]).max()
    steps = np.abs(np.diff(requested[at - 1 : at + 61], axis=0)).max(axis=1)
    assert hard_jump > 0.005 and steps.max() < hard_jump / 5


def test_a_crashing_algorithm_returns_the_platform_to_neutral_and_the_sim_flies_on(session, flying) -> None:
    assert bus.send_command(session, RUN, "cueing", CueingRequest(algorithm="crashing")).ok
    assert wait_until(lambda: "cueing_fault" in flying.kinds())
    fault = next(e for e in flying["events"] if e.kind == "cueing_fault")
    assert "crashing raised RuntimeError: broken on purpose" in fault.text
    geometry = moog_6dof2000e()
    neutral = geometry.neutral_leg_length_m
    assert wait_until(lambda: np.max(np.abs(np.array(flying["platform"][-1].leg_lengths_m) - neutral)) < 1e-6)
    commands = list(flying["platform"])
    faulted = [c for c in commands if c.t_ns >= fault.t_ns]
    assert {c.mode for c in faulted} == {"fault"} and faulted[0].requested_position_m is None
    assert "broken on purpose" in faulted[-1].fault_reason
    assert envelope_violations(legs_of(commands), geometry, 1 / 60) == 0
    count = len(flying["state"])
    assert wait_until(lambda: len(flying["state"]) > count + 60)  # the sim flies on
    # a switch clears the fault: cueing resumes from neutral
    assert bus.send_command(session, RUN, "cueing", CueingRequest(algorithm="classical")).ok
    assert wait_until(lambda: flying["platform"][-1].mode == "running")
    assert flying["platform"][-1].algorithm == "classical"


def test_bad_cueing_commands_are_answered_with_the_problem(session, flying) -> None:
    reply = bus.send_command(session, RUN, "cueing", CueingRequest(algorithm="wobbly"))
    assert not reply.ok and "unknown cueing algorithm 'wobbly'" in reply.error and "classical" in reply.error


def test_a_run_without_a_platform_says_so(session, topics) -> None:
    node = SimNode(SimConfig(run=RUN), session)
    try:
        reply = bus.send_command(session, RUN, "cueing", CueingRequest(algorithm="mpc"))
    finally:
        node.close()
    assert not reply.ok and "no motion platform" in reply.error
