"""Pilot-script actions: [[autopilot]], [[turbulence]] and [[gust]] on the script's timeline.

Loader errors name file, line, table and key; each action fires at the tick of its trigger in a real
fast run on a loopback bus (the autopilot's status and Events, the gust in the angle of attack, the
turbulence Event); the same script and seed fly the same States bit for bit; a reset restarts the
timeline; re-simulation refuses a run whose script started a gust.
"""

from __future__ import annotations

import math
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import zenoh

from pilot_models.scripted import (
    Conditions,
    ControlInput,
    Marker,
    Script,
    Trigger,
    initial_state,
    scripted_input,
)
from recordings.reader import RecordingError
from recordings.resim import resimulate
from simulator import bus, messages
from simulator.aircraft import load_aircraft
from simulator.messages import AutopilotRequest, AutopilotStatus, Event, State, TurbulenceRequest
from simulator.pilot_script import PilotScriptError, ScriptGust, load_pilot_script
from simulator.pilot_source import ScriptedPilotSource
from simulator.sim_node import SimConfig, SimNode, controls_from_pilot
from simulator.trim import trim_straight_level
from tests.helpers import FLIGHTLOOP, REPO, fly_and_collect

RATE_HZ = 500.0
DT_NS = 2_000_000


def write(tmp_path: Path, text: str, name: str = "script.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "complaint"),
    [
        ('[[gust]]\namplitude_ned_mps = [0, 0, -3]\n', "line 1: [gust[0]]: missing key 'rise_s' or"),
        ('[[gust]]\namplitude_ned_mps = [0, 0, -3]\nrise_s = 1\nlength_m = 30\n',
         "line 4: [gust[0]] length_m: give one of rise_s, length_m, not both"),
        ('[[gust]]\namplitude_ned_mps = [0, -3]\nrise_s = 1\n',
         "line 2: [gust[0]] amplitude_ned_mps: must be a list of three finite numbers"),
        ('[[gust]]\namplitude_ned_mps = [0, 0, 1]\nrise_s = 0\n', "line 3: [gust[0]] rise_s: must be > 0"),
        ('[[gust]]\namplitude_ned_mps = [0, 0, 1]\nrise_s = 1\nhold = "yes"\n',
         "line 4: [gust[0]] hold: must be true or false"),
        ('[[gust]]\namplitude_ned_mps = [0, 0, 1]\nrise_s = 1\nstart_s = 3\n',
         "line 4: [gust[0]] start_s: unknown key 'start_s'"),
        ('[[turbulence]]\nseverity = "extreme"\n', "line 2: [turbulence[0]] severity: 'extreme' is not"),
        ('[[turbulence]]\nat_s = 1\n', "line 1: [turbulence[0]]: missing key 'severity'"),
        ('[[turbulence]]\nseverity = "light"\nmodel = "kolmogorov"\n',
         "line 3: [turbulence[0]] model: 'kolmogorov' is not one of dryden, von_karman"),
        ('[[autopilot]]\nat_s = 2\n', "line 1: [autopilot[0]]: asks for nothing"),
        ('[[autopilot]]\ntargets = { heading_deg = "north" }\n',
         "line 2: [autopilot[0]] targets: heading_deg: must be a number"),
        ('[[autopilot]]\nengage = "altitude_hold"\n', "line 1: [autopilot[0]]: Expected `array`"),
        ('[[autopilot]]\nengage = ["altitude_hold"]\nafter = "climb"\n',
         "line 3: [autopilot[0]] after: 'climb' names no input or action"),
        ('[[autopilot]]\nengage = ["altitude_hold"]\nat_s = 1\nairspeed_below_mps = 40\n',
         "line 4: [autopilot[0]] airspeed_below_mps: give one trigger"),
        ('[[autopilot]]\nengage = ["altitude_hold"]\n\n[[turbulence]]\nseverity = "light"\ndelay_s = -1\n',
         "line 6: [turbulence[0]] delay_s: must be ≥ 0"),
        ("gust = 3\n", "'gust' must be an array of tables ([[gust]])"),
    ],
)  # fmt: skip
def test_bad_actions_name_file_line_table_and_key(tmp_path: Path, text: str, complaint: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(PilotScriptError) as error:
        load_pilot_script(str(path))
    assert str(error.value).startswith(f"pilot script {path}")
    assert complaint in str(error.value)


def test_actions_load_in_si_with_degrees_converted_and_after_across_tables(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        '[[autopilot]]\nname = "hold"\nengage = ["heading_hold"]\n'
        "targets = { heading_deg = 90, cas_mps = 50 }\n"
        '[[turbulence]]\nseverity = "light"\nafter = "gust"\n'
        '[[gust]]\nname = "gust"\namplitude_ned_mps = [1, 2, 3]\nlength_m = 40\nhold = false\n'
        'after = "hold"\ndelay_s = 0.5\n',
    )
    plan = load_pilot_script(str(path))
    assert plan.actions == (
        AutopilotRequest(engage=("heading_hold",), targets={"heading_rad": math.pi / 2, "cas_mps": 50.0}),
        TurbulenceRequest("light"),
        ScriptGust((1.0, 2.0, 3.0), length_m=40.0, hold=False),
    )
    assert plan.script.markers == (
        Marker(Trigger("time", 0.0), "hold"),
        Marker(Trigger("after", "gust"), ""),
        Marker(Trigger("after", "hold", 0.5), "gust"),
    )
    gust = plan.actions[2].at(7.0, 50.0)  # 40 m flown at 50 m/s: 0.8 s to the peak
    assert (gust.start_s, gust.rise_s, gust.hold) == (7.0, 0.8, False)


def test_markers_happen_once_at_their_trigger_and_chain_by_name() -> None:
    script = Script(
        (),
        markers=(Marker(Trigger("after", "b"), "a"), Marker(Trigger("altitude_change_above", 5.0, 0.1), "b")),
    )
    state = initial_state(script)
    happened = []
    for k in range(100):
        t = k * 0.01
        state, out = scripted_input(script, state, Conditions(t, altitude_change_m=10.0 * (t >= 0.5)))
        happened += [(k, i) for i in out.markers]
    # b fires at 0.5 s and happens 0.1 s later (k = 60); a, after b and later in no order, one tick after.
    assert happened == [(60, 1), (61, 0)]
    state = initial_state(script)
    for k in range(100):  # the other way round: a later marker after an earlier one happens in its tick
        script_b = Script((), markers=script.markers[::-1])
        state, out = scripted_input(script_b, state, Conditions(k * 0.01, altitude_change_m=10.0 * (k >= 50)))
        if out.markers:
            assert (k, out.markers) == (60, (0, 1))
            break


@dataclass
class Flown:
    """One run's States (as bytes), Events and autopilot statuses, in publication order."""

    states: list[bytes] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    statuses: list[AutopilotStatus] = field(default_factory=list)

    def on_sample(self, sample: zenoh.Sample) -> None:
        topic, payload = str(sample.key_expr).rsplit("/", 1)[-1], sample.payload.to_bytes()
        if topic == "state":
            self.states.append(payload)
        elif topic == "events":
            self.events.append(messages.decode(payload, Event))
        elif topic == "autopilot":
            self.statuses.append(messages.decode(payload, AutopilotStatus))

    def state(self, tick: int) -> State:
        return messages.decode(self.states[tick], State)

    def event(self, kind: str) -> Event:
        return next(e for e in self.events if e.kind == kind)


def fly(session: zenoh.Session, script: Path, run: str, duration_s: float = 5.0, **config) -> Flown:
    flown = Flown()
    subscriber = session.declare_subscriber(bus.key(run, "**"), flown.on_sample)
    node = SimNode(
        SimConfig(run=run, mode="fast", rate_hz=RATE_HZ, duration_s=duration_s, pilot=str(script), **config),
        session,
    )
    try:
        summary = node.run(threading.Event())
    finally:
        node.close()
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and not any(e.kind == messages.RUN_ENDED for e in flown.events):
        time.sleep(0.01)
    subscriber.undeclare()
    assert summary.end_reason == f"flew {duration_s:g} s"
    return flown


AUTOPILOT = """
[[autopilot]]
name = "hold"
engage = ["altitude_hold", "heading_hold", "cas_hold"]
targets = { altitude_m = 1030.0, vertical_speed_mps = 4.0 }
at_s = 0.5

[[autopilot]]
name = "refused"
targets = { altitude_m = 99999.0 }
at_s = 1.0

[[autopilot]]
name = "turn"
targets = { heading_deg = 20.0 }
altitude_change_above_m = 2.0
"""
TURBULENCE = """
[[turbulence]]
severity = "moderate"
after = "gust"
delay_s = 1.0
"""
GUST = """
[[gust]]
name = "gust"
amplitude_ned_mps = [0.0, 0.0, -3.0]
rise_s = 0.5
at_s = 3.0
"""


def test_each_action_fires_at_its_trigger_tick_and_the_run_repeats_bit_for_bit(
    tmp_path: Path, session: zenoh.Session
) -> None:
    script = write(tmp_path, AUTOPILOT + TURBULENCE + GUST)
    first = fly(session, script, "actions-a")
    again = fly(session, script, "actions-b")
    calm = fly(session, write(tmp_path, AUTOPILOT + GUST, "calm.toml"), "actions-calm")  # no turbulence
    assert len(first.states) == 2500
    assert first.states == again.states  # the same script and seed: the same log, bit for bit
    assert first.statuses == again.statuses
    assert [(e.t_ns, e.kind, e.text) for e in first.events] == [
        (e.t_ns, e.kind, e.text) for e in again.events
    ]

    # The autopilot engages at 0.5 s from the script (status and Event), and flies from that tick.
    engaged = next(s for s in first.statuses if s.reason == "pilot script")
    assert engaged.t_ns == 250 * DT_NS
    assert {"altitude_acquire", "heading_hold", "cas_hold"} <= set(engaged.engaged)
    assert engaged.targets["altitude_m"] == 1030.0
    assert first.event("autopilot").t_ns == 250 * DT_NS
    assert first.state(249).controls == first.state(0).controls != first.state(260).controls
    # The out-of-range request is refused with an Event at 1 s; the run goes on to its end.
    refused = first.event("autopilot_refused")
    assert refused.t_ns == 500 * DT_NS and "altitude_m" in refused.text
    assert first.events[-1].kind == messages.RUN_ENDED and first.events[-1].text == "flew 5 s"
    # The turn: the tick after the first State 2 m above the start (a trigger sees the last State).
    h0 = first.state(0).h_msl_m
    above = next(k for k in range(len(first.states)) if first.state(k).h_msl_m - h0 > 2.0)
    turned = next(s for s in first.statuses if s.targets.get("heading_rad", 0.0) > 0.3)
    assert turned.targets["heading_rad"] == pytest.approx(math.radians(20.0), abs=1e-12)
    assert turned.t_ns == (above + 1) * DT_NS

    # The gust (1 - cos, 3 m/s up from 3 s over 0.5 s): nothing at its start tick, then alpha rises.
    assert first.event("gust").t_ns == 1500 * DT_NS
    assert "(0, 0, -3) m/s NED over 0.5 s, held" in first.event("gust").text
    late = write(tmp_path, AUTOPILOT + GUST.replace("at_s = 3.0", "at_s = 9.0"), "late.toml")
    no_gust = fly(session, late, "actions-late")  # the gust after the end of the run
    assert no_gust.states[:1501] == calm.states[:1501] != no_gust.states[:1502]
    alpha_gust = [calm.state(k).alpha_rad - no_gust.state(k).alpha_rad for k in (1501, 1550, 1625)]
    assert 0.0 < alpha_gust[0] < 1e-5 < alpha_gust[1] < alpha_gust[2]
    # Half-way up (1.5 m/s) the frozen-attitude increment is atan(1.5 / V) = 1.63 deg; the aircraft has
    # begun to answer (short period ~0.5 s, heave), so less, but most of it (measured 1.35 deg: 83 %).
    frozen = math.atan2(1.5, calm.state(1625).tas_mps)
    assert 0.7 * frozen < alpha_gust[2] < frozen

    # Turbulence: 1 s after the gust, which comes later in the file, so it sees the gust one tick late
    # (3.002 s + 1 s); switched with the switch's Event, and the tick's air is rough already.
    switched = first.event("turbulence")
    assert (switched.t_ns, switched.text) == (2001 * DT_NS, "turbulence moderate (dryden)")
    assert first.states[:2001] == calm.states[:2001] and first.states[2001] != calm.states[2001]
    rough = [first.state(k).alpha_rad - calm.state(k).alpha_rad for k in range(2001, 2500)]
    assert max(map(abs, rough)) > math.radians(0.1)


def test_a_reset_restarts_the_timeline(tmp_path: Path, session: zenoh.Session) -> None:
    gust = "[[gust]]\namplitude_ned_mps = [0, 0, -3]\nrise_s = 0.2\nat_s = 0.3\n"
    script = write(tmp_path, gust + '[[turbulence]]\nseverity = "light"\nat_s = 0.6\n')
    flown = Flown()
    run = "actions-reset"
    subscriber = session.declare_subscriber(bus.key(run, "**"), flown.on_sample)
    node = SimNode(SimConfig(run=run, mode="realtime", pilot=str(script)), session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()

    def wait_for(condition) -> bool:
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not condition():
            time.sleep(0.01)
        return condition()

    try:
        assert wait_for(lambda: len(flown.states) > 400)  # 0.8 s: the gust came at 0.3 s, turbulence 0.6 s
        assert bus.send_command(session, run, "reset").ok
        assert wait_for(lambda: len([e for e in flown.events if e.kind == "gust"]) == 2)
        reset = flown.event("reset").t_ns // DT_NS
        gusts = [e.t_ns // DT_NS for e in flown.events if e.kind == "gust"]
        assert gusts == [150, reset + 150]  # the script's times count from the reset
        assert wait_for(lambda: len(flown.states) > reset + 320)
        # The script's turbulence (0.6 s) is taken back at the reset and switched in again 0.6 s later.
        switches = [(e.t_ns // DT_NS, e.text) for e in flown.events if e.kind == "turbulence"]
        light = "turbulence light (dryden)"
        assert switches == [(300, light), (reset, "turbulence none"), (reset + 300, light)]
        states = [messages.decode(p, State) for p in flown.states]
        by_tick = {s.seq: s for s in states}
        # The restarted timeline flies the same air again: the gust's alpha, tick for tick.
        for k in (149, 151, 200, 250):
            assert by_tick[reset + k].alpha_rad == pytest.approx(by_tick[k].alpha_rad, abs=1e-9)
        assert by_tick[200].alpha_rad - by_tick[100].alpha_rad > math.radians(1.0)
    finally:
        stop.set()
        thread.join(10)
        node.close()
        subscriber.undeclare()


def test_the_source_restarts_its_actions_from_the_reset_time(tmp_path: Path) -> None:
    plan = load_pilot_script(
        str(write(tmp_path, '[[turbulence]]\nseverity = "light"\nat_s = 0.5\n[[gust]]\namplitude_ned_mps = '
                  '[0, 0, 1]\nrise_s = 1\nafter = "x"\n[[autopilot]]\nname = "x"\n'
                  'targets = { cas_mps = 50 }\nairspeed_below_mps = 40\n'))
    )  # fmt: skip
    model = load_aircraft("navion")
    trim = trim_straight_level(model)
    source = ScriptedPilotSource(
        plan, model, trim, lambda p: controls_from_pilot(model, trim.controls, p), 0.1, 0
    )

    def due(t0_s: float) -> list[tuple[int, str]]:
        out = []
        for k in range(10):
            _pilot, actions = source.pilot_input(t0_s + k * 0.1, None)  # the script's time, s
            out += [(k, type(a).__name__) for a in actions]
        return out

    # TAS 0 < 40 at once; the gust after it in the same tick (markers resolve in file order); at 0.5 s:
    assert due(0.0) == [(0, "AutopilotRequest"), (0, "ScriptGust"), (5, "TurbulenceRequest")]
    assert due(1.0) == []  # each happens once
    source.reset()
    assert due(0.0) == [(0, "AutopilotRequest"), (0, "ScriptGust"), (5, "TurbulenceRequest")]


@pytest.mark.parametrize(
    ("table", "refusal"),
    [
        (
            "[[gust]]\namplitude_ned_mps = [0, 0, -3]\nrise_s = 0.2\n",
            "the pilot script started a gust at 0.5 s",
        ),
        (
            '[[turbulence]]\nseverity = "light"\n',
            r"switched live \(by a command or the pilot script\) at 0.5 s",
        ),
    ],
)
def test_resim_refuses_a_run_whose_script_changed_the_air(
    tmp_path: Path, endpoint: str, table: str, refusal: str
) -> None:
    script = write(tmp_path, f"{table}at_s = 0.5\n")
    out = tmp_path / "air.mcap"
    done = subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--duration", "1", "--pilot", str(script),
         "--record", str(out), "--bus", endpoint],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    with pytest.raises(RecordingError, match=f"{refusal}; re-simulation does not replay"):
        resimulate(out)


def test_an_input_after_a_later_input_starts_when_that_one_ends() -> None:
    """Before the markers came, an input ``after`` one later in the file never started."""
    late = ControlInput("stick_roll", "pulse", 0.1, Trigger("time", 0.0), width_s=0.05, name="first")
    script = Script((ControlInput("stick_pitch", "step", 0.2, Trigger("after", "first")), late))
    state = initial_state(script)
    pitch = []
    for k in range(10):
        state, out = scripted_input(script, state, Conditions(k * 0.01))
        pitch.append(out.stick_pitch)
    assert pitch == [0.0] * 5 + [0.2] * 5  # the pulse ends at 0.05 s (k = 5); the step starts there


def test_the_shipped_autopilot_steps_script_flies_its_timeline(session: zenoh.Session) -> None:
    """autopilot-steps on the Navion: climb from 2 s, the turn the tick after 50 m higher, moderate
    turbulence at 20 s and the gust 10 s after it."""
    flown = fly(session, Path("autopilot-steps"), "actions-shipped", duration_s=31.0)
    events = {e.kind: e for e in reversed(flown.events)}  # the first of each kind
    assert events["autopilot"].t_ns == 1000 * DT_NS and "altitude_acquire" in events["autopilot"].text
    h0 = flown.state(0).h_msl_m
    above = next(k for k in range(len(flown.states)) if flown.state(k).h_msl_m - h0 > 50.0)
    turned = next(s for s in flown.statuses if s.targets.get("heading_rad", 0.0) > 0.5)
    assert turned.t_ns == (above + 1) * DT_NS and 10.0 < turned.t_ns / 1e9 < 20.0  # climbing at 4 m/s
    turbulence = events["turbulence"]
    assert (turbulence.t_ns, turbulence.text) == (10_000 * DT_NS, "turbulence moderate (dryden)")
    assert events["gust"].t_ns == 15_000 * DT_NS and "(0, 0, -3) m/s NED" in events["gust"].text
    assert "refused" not in " ".join(e.kind for e in flown.events)


def test_an_input_triggered_on_a_sim_event_starts_the_tick_after_it(
    session: zenoh.Session, tmp_path: Path
) -> None:
    """``on_event``: a pitch step waiting on the sim's ``turbulence`` Event (which the script's own
    turbulence switch at 1 s causes) starts on the tick after that Event, not before; a trigger naming
    no event kind is an error naming the key."""
    script = tmp_path / "on-event.toml"
    script.write_text(
        '[[turbulence]]\nat_s = 1.0\nseverity = "light"\n\n'
        '[[input]]\naxis = "stick_pitch"\nshape = "step"\namplitude = 0.1\non_event = "turbulence"\n'
    )
    config = SimConfig(run="on-event", rate_hz=100.0, mode="fast", duration_s=2.0, pilot=str(script))
    _summary, got = fly_and_collect(session, config, {"state": State, "events": Event})
    switched = next(e for e in got["events"] if e.kind == "turbulence")
    trim = got["state"][0].controls.elevator_rad
    moved = next(s for s in got["state"] if abs(s.controls.elevator_rad - trim) > 1e-6)
    assert moved.t_ns == switched.t_ns + 10_000_000  # the next 100 Hz tick
    script.write_text('[[input]]\naxis = "stick_pitch"\nshape = "step"\namplitude = 0.1\non_event = 3\n')
    with pytest.raises(PilotScriptError, match=r"on_event: must name the kind of a sim Event"):
        load_pilot_script(str(script))
