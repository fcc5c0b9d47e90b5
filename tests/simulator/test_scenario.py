"""Scenario files: every malformed one is an error naming the file and the element; the shipped ones
load, start where they say and fly; a trimmed turn holds its turn."""

from __future__ import annotations

import itertools
import math
import threading
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import msgspec
import pytest
import zenoh

from simulator import airframe, bus, messages
from simulator.aircraft import load_aircraft
from simulator.earth import G0_MPS2
from simulator.messages import Event, State
from simulator.scenario import ScenarioError, load_scenario, shipped_scenarios
from simulator.sim_node import SimNode
from tests.helpers import free_port

CRUISE = """
aircraft = "navion"
[initial]
position_ned_m = [0.0, 0.0, -1000.0]
[initial.trim]
tas_mps = 53.6
"""

MALFORMED = [
    ('aircrft = "navion"\n', ["aircrft", "unknown key 'aircrft'"]),
    ('aircraft = "concorde"\n', ["aircraft", "unknown aircraft 'concorde'"]),
    ('description = "no aircraft"\n', ["missing key 'aircraft'"]),
    (CRUISE + "", []),  # the good one, for contrast (no error)
    ('aircraft = "navion"\nduration_s = "long"\n', ["line 2", "duration_s", "must be a finite number"]),
    ('aircraft = "navion"\nseed = -1\n', ["seed", "non-negative integer"]),
    ('aircraft = "navion"\nrate_hz = 10\n', ["rate_hz", "outside 50-2000 Hz"]),
    (
        'aircraft = "navion"\nautopilot_law = "hal9000"\n',
        ["autopilot_law", "unknown autopilot law 'hal9000'"],
    ),
    ('aircraft = "navion"\nmode = "slow"\n', ["mode", "'slow' is not one of realtime, fast"]),
    (
        'aircraft = "navion"\nearth = "wgs84"\n[initial.trim]\nbank_deg = 20.0\n',
        [
            "line 4",
            "[initial.trim] bank_deg",
            "on the round Earth (wgs84) a trim is straight or at a turn_rate",
        ],
    ),
    ('aircraft = "navion"\nearth = "round"\n', ["earth", "'round' is not one of flat, wgs84"]),
    ('aircraft = "navion"\n[initial\n', ["not valid TOML", "line 2"]),
    (
        CRUISE.replace("tas_mps = 53.6", "tas_mps = 53.6\nbank_deg = 95.0"),
        ["line 7", "[initial.trim] bank_deg", "outside -89..89"],
    ),
    (CRUISE.replace("tas_mps = 53.6", "tas_mps = 20.0"), ["[initial.trim]", "cannot trim", "stall"]),
    (
        CRUISE.replace("tas_mps = 53.6", "tas_mps = 53.6\ncas_mps = 50.0"),
        ["[initial.trim] cas_mps", "give one of"],
    ),
    (CRUISE.replace("tas_mps = 53.6", "speed = 53.6"), ["[initial.trim] speed", "unknown key 'speed'"]),
    (
        CRUISE.replace("tas_mps = 53.6", "tas_mps = 53.6\nvertical_speed_mps = 60.0"),
        ["[initial.trim] vertical_speed_mps", "below the airspeed"],
    ),
    (
        CRUISE.replace("[0.0, 0.0, -1000.0]", "[0.0, -1000.0]"),
        ["[initial] position_ned_m", "three finite numbers"],
    ),
    (
        CRUISE.replace(
            "position_ned_m = [0.0, 0.0, -1000.0]", "position_ned_m = [0.0, 0.0, -1000.0]\nalt_m = 900"
        ),
        ["[initial] alt_m", "not both"],
    ),
    (
        CRUISE.replace("[0.0, 0.0, -1000.0]", "[0.0, 0.0, -90000.0]"),
        ["[initial.trim]", "outside the standard atmosphere"],
    ),
    (CRUISE + "[initial.state]\neuler_deg = [0, 0, 0]\n", ["[initial] state", "not both"]),
    (
        'aircraft = "navion"\n[initial]\nalt_m = 1000.0\n[initial.state]\nv_body_mps = [50.0, 0.0, 2.0]\n',
        ["[initial.state]", "missing table [initial.state.controls]"],
    ),
    (
        'aircraft = "navion"\n[initial]\nalt_m = 1000.0\n[initial.state]\nv_body_mps = [50.0, 0.0, 2.0]\n'
        "[initial.state.controls]\nelevator_deg = 80.0\n",
        ["[initial.state.controls] elevator_deg", "outside"],
    ),
    (
        'aircraft = "navion"\n[initial.state]\nv_body_mps = [50.0, 0.0, 2.0]\n[initial.state.controls]\n',
        ["[initial.state]", "needs the height"],
    ),
    (
        'aircraft = "c172"\n[initial]\nposition_ned_m = [0.0, 0.0, -5.0]\n[initial.trim]\non_ground = true\n',
        ["[initial.trim] on_ground", "runway is at h = 0 m"],
    ),
    (
        'aircraft = "c172"\n[initial.trim]\non_ground = true\ntas_mps = 30.0\n',
        ["[initial.trim] tas_mps", "at rest"],
    ),
    (
        'aircraft = "f16_checkcase"\n[initial.trim]\non_ground = true\n',
        ["[initial.trim] on_ground", "no landing gear"],
    ),
    (CRUISE + '[[wind]]\ntype = "hurricane"\n', ["[wind[0]] type", "'hurricane' is not one of steady"]),
    (CRUISE + "[[wind]]\nv_ned_mps = [1.0, 0.0, 0.0]\n", ["[wind[0]]", "missing key 'type'"]),
    (
        CRUISE + '[[wind]]\ntype = "steady"\nv_ned_mps = [1.0, 0.0, 0.0]\n[[wind]]\ntype = "steady"\n',
        ["[wind[1]]", "missing key 'v_ned_mps'"],
    ),
    (
        CRUISE + '[[wind]]\ntype = "gust"\namplitude_ned_mps = [0.0, 0.0, 3.0]\n',
        ["[wind[0]]", "'rise_s' or 'length_m'"],
    ),
    (
        CRUISE + '[[wind]]\ntype = "steady"\nv_ned_mps = [1, 0, 0]\nroughness_m = 1\n',
        ["[wind[0]] roughness_m", "unknown key"],
    ),
    (
        CRUISE + '[[wind]]\ntype = "steady"\nv_ned_mps = [0, 3e8, 0]\n',
        ["[wind[0]] v_ned_mps", "3e+08 m/s; at most 150 m/s"],
    ),
    (
        CRUISE + '[turbulence]\nseverity = "awful"\n',
        ["[turbulence] severity", "'awful' is not one of none, light"],
    ),
    (CRUISE + '[[autopilot]]\nengage = "altitude"\n', ["[autopilot[0]]", "Expected `array`"]),
    (CRUISE + "[[autopilot]]\ntargets = { altitude_m = true }\n", ["[autopilot[0]]", "Expected `float`"]),
    (CRUISE + "[[autopilot]]\nat_s = -1.0\n", ["[autopilot[0]] at_s", "outside"]),
    (CRUISE + "[runway]\nheading_deg = 400.0\n", ["[runway] heading_deg", "outside"]),
    (
        CRUISE + 'pilot = "no-such-script"\n',
        ["[initial.trim] pilot", "unknown key"],
    ),  # after a table: its key
    ('pilot = "no-such-script"\n' + CRUISE, ["pilot", "no such file and no shipped script"]),
    (
        CRUISE + '[cueing]\nalgorithm = "magic"\n',
        ["[cueing] algorithm", "'magic' is not one of none, classical"],
    ),
    (
        CRUISE + '[cueing]\nalgorithm = "classical"\nplatform = "hexapod9000"\n',
        ["[cueing] platform", "unknown platform"],
    ),
    (
        CRUISE + '[cueing]\nalgorithm = "classical"\n[cueing.parameters]\nroll_scale = 1.0\n',
        [
            "line 10",
            "[cueing.parameters] roll_scale",
            "no parameter 'roll_scale'",
            "known: specific_force_scale",
        ],
    ),
    (
        CRUISE + '[cueing]\nalgorithm = "classical"\n[cueing.parameters]\nangular_rate_scale = [1.0, 0.5]\n',
        ["line 10", "[cueing.parameters] angular_rate_scale", "must be (3,)"],
    ),
    (
        CRUISE
        + '[cueing]\nalgorithm = "optimal"\n[cueing.parameters]\nrate_weight = 1.0\nangle_weight = -1\n',
        ["line 11", "[cueing.parameters] angle_weight", "must be a positive number"],
    ),
    (
        CRUISE + '[cueing]\nalgorithm = "neutral"\n[cueing.parameters]\ntilt_zeta = 1.0\n',
        ["line 9", "[cueing.parameters]:", "'neutral' takes no parameters"],
    ),
    (
        CRUISE + "[cueing.parameters]\ntilt_zeta = 1.0\n",
        ["[cueing.parameters]:", "'none' takes no parameters"],
    ),
    (CRUISE + "[origin]\nlat_deg = 91.0\n", ["[origin] lat_deg", "outside -90..90"]),
    ("control_delay_s = -0.1\n" + CRUISE, ["line 1", "control_delay_s", "outside 0..1"]),
    ("sp_damping_scale = 5\n" + CRUISE, ["line 1", "sp_damping_scale", "outside 0..3"]),
    ("flap_deg = 10\n" + CRUISE, ["line 1", "flap_deg", "Ryan Navion has no flaps"]),
    ("flap_deg = 40\n" + CRUISE.replace("navion", "c172"), ["flap_deg", "40 deg is outside 0-30 deg"]),
    ('flap_deg = "down"\n' + CRUISE, ["flap_deg", "must be a finite number"]),
]


@pytest.mark.parametrize(("text", "complaints"), MALFORMED)
def test_a_malformed_scenario_names_the_file_and_the_element(
    tmp_path: Path, text: str, complaints: list[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    if not complaints:
        assert load_scenario(str(path)).config.aircraft == "navion"
        return
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    message = str(info.value)
    assert message.startswith(f"scenario {path}"), message
    for complaint in complaints:
        assert complaint in message, message
    assert "\n" not in message


def test_cueing_parameters_are_read_into_the_config(tmp_path: Path) -> None:
    """``[cueing.parameters]`` reaches SimConfig as given (the cueing stage builds them); without it the
    parameters are empty (the algorithm's defaults)."""
    path = tmp_path / "tuned.toml"
    path.write_text(
        CRUISE + '[cueing]\nalgorithm = "classical"\n'
        "[cueing.parameters]\nangular_rate_scale = [1.0, 0.58, 0.14]\ntilt_omega_radps = 5\n"
    )
    config = load_scenario(str(path)).config
    assert config.cueing == "classical"
    assert config.cueing_parameters == {"angular_rate_scale": [1.0, 0.58, 0.14], "tilt_omega_radps": 5}
    path.write_text(CRUISE + '[cueing]\nalgorithm = "classical"\n')
    assert load_scenario(str(path)).config.cueing_parameters == {}


def test_an_unknown_scenario_lists_the_shipped_ones() -> None:
    with pytest.raises(ScenarioError, match=r"no shipped scenario of that name.*navion-cruise"):
        load_scenario("no-such-scenario")


def test_speeds_altitude_and_heading_are_converted_once_at_the_edge(tmp_path: Path) -> None:
    """CAS at altitude is converted to TAS with the atmosphere; heading turns the trim; a geodetic
    position becomes local NED from the origin."""
    path = tmp_path / "cas.toml"
    path.write_text(
        'aircraft = "navion"\n[origin]\nlat_deg = 45.0\nlon_deg = 7.0\n'
        "[initial]\nlat_deg = 45.01\nlon_deg = 7.0\nalt_m = 2000.0\n"
        "[initial.trim]\ncas_mps = 50.0\nheading_deg = 90.0\ngamma_deg = 1.0\n"
    )
    start = load_scenario(str(path)).config.start
    out = airframe.outputs(load_aircraft("navion"), start.state, start.controls)
    assert out.cas_mps == pytest.approx(50.0, abs=1e-6)
    assert out.tas_mps > 51.0  # thinner air at 2000 m
    assert math.degrees(out.euler_rad[2]) == pytest.approx(90.0, abs=1e-9)
    assert out.position_ned_m[0] == pytest.approx(1111.0, rel=2e-3)  # 0.01 deg of latitude ≈ 1111 m
    assert out.position_ned_m[2] == -2000.0
    climb = -out.v_ned_mps[2] / out.tas_mps
    assert math.degrees(math.asin(climb)) == pytest.approx(1.0, abs=1e-6)


class Flight:
    """A scenario flown in fast mode on the test's bus: its States and Events, in publication order."""

    def __init__(self, session: zenoh.Session, name: str, duration_s: float, run: str) -> None:
        self.scenario = load_scenario(name)
        config = replace(self.scenario.config, mode="fast", duration_s=duration_s, run=run)
        self.states: list[State] = []
        self.events: list[Event] = []
        self.done = threading.Event()
        subscriber = session.declare_subscriber(bus.key(run, "**"), self._on_sample)
        node = SimNode(config, session)
        try:
            self.summary = node.run(threading.Event())
            assert self.done.wait(10)
        finally:
            node.close()
            subscriber.undeclare()

    def _on_sample(self, sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic == "state":
            self.states.append(messages.decode(sample.payload.to_bytes(), State))
        elif topic == "events":
            event = messages.decode(sample.payload.to_bytes(), Event)
            self.events.append(event)
            if event.kind == messages.RUN_ENDED:
                self.done.set()


@pytest.fixture(scope="module")
def flights() -> Iterator[dict[str, Flight]]:
    """Every shipped scenario flown for 2 s, once for the tests of this module, on a bus of their own."""
    session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
    try:
        yield {name: Flight(session, name, 2.0, f"scenario-{name}") for name in shipped_scenarios()}
    finally:
        session.close()


@pytest.mark.parametrize("name", shipped_scenarios())
def test_each_shipped_scenario_loads_starts_where_it_says_and_flies(
    flights: dict[str, Flight], name: str
) -> None:
    flight = flights[name]
    start = flight.scenario.config.start
    first = flight.states[0]
    assert first.position_ned_m == tuple(start.state[0:3])
    assert first.q_body_to_ned == tuple(start.state[6:10])
    # the controls of tick 0 are the start's (an autopilot engaging there is bumpless), with the flaps
    # where the scenario sets them (None: an aircraft without flaps)
    flaps = (
        None
        if getattr(load_aircraft(flight.scenario.config.aircraft), "flaps", None) is None
        else math.radians(flight.scenario.config.flap_deg)
    )
    assert first.controls.flap_rad == flaps and start.controls.flap_rad is None
    assert msgspec.structs.astuple(first.controls)[:-1] == pytest.approx(
        msgspec.structs.astuple(start.controls)[:-1], abs=1e-12
    )
    assert len(flight.states) == 1000 and flight.summary.end_reason == "flew 2 s"
    assert not [e for e in flight.events if e.kind == "airframe_frozen"], flight.events
    assert all(math.isfinite(s.h_msl_m) and s.h_msl_m > -1.0 for s in flight.states)


def test_the_c172_waits_on_the_runway_and_the_f16_holds_its_verification_condition(flights) -> None:
    ground = flights["c172-takeoff"]
    assert max(math.hypot(*s.v_ned_mps) for s in ground.states) < 0.01  # at rest on its gear
    assert math.degrees(ground.states[-1].euler_rad[2]) % 360.0 == pytest.approx(340.0, abs=0.01)
    f16 = flights["f16-verification"]
    assert f16.states[0].h_msl_m == 3051.96
    assert f16.states[0].mach == pytest.approx(0.525, abs=1e-9)
    assert f16.states[-1].h_msl_m == pytest.approx(3051.96, abs=0.5)  # trimmed: it stays there
    assert f16.states[0].lat_deg == pytest.approx(36.01917, abs=1e-9)


def test_a_trimmed_turn_holds_its_bank_height_and_turn_rate(session: zenoh.Session) -> None:
    """The navion-turn scenario, hands off for 20 s: bank within 0.1 deg of 30 deg, height within 1 m,
    heading rate within 0.01 % of the trim's (the trim is exact to 1e-6; the spiral mode, slow and near
    neutral, drifts little in 20 s). The trim's rate is within 2 % of g tan(phi) / V: that relation is
    exact for the wind-axis bank and no side force, and the rudder's side force and alpha put the Euler
    bank some 0.25 deg from the wind-axis one (1 % in the rate)."""
    flight = Flight(session, "navion-turn", 20.0, "turn")
    states, start = flight.states, flight.scenario.config.start
    textbook = G0_MPS2 * math.tan(math.radians(30.0)) / states[0].tas_mps
    assert start.turn_rate_radps == pytest.approx(textbook, rel=0.02)
    assert max(abs(math.degrees(s.euler_rad[0]) - 30.0) for s in states) < 0.1
    assert max(abs(s.h_msl_m - 1000.0) for s in states) < 1.0
    psi = [s.euler_rad[2] for s in states]
    turned = sum(math.remainder(b - a, 2.0 * math.pi) for a, b in itertools.pairwise(psi))
    rate = turned / (states[-1].t_ns - states[0].t_ns) * 1e9
    assert turned > 2.0  # a third of a turn
    assert rate == pytest.approx(start.turn_rate_radps, rel=1e-4)


def test_a_pilot_script_is_found_beside_the_scenario_or_by_its_shipped_name(tmp_path: Path) -> None:
    (tmp_path / "mine.toml").write_text('[[input]]\naxis = "stick_pitch"\nshape = "step"\namplitude = 0.1\n')
    beside = tmp_path / "beside.toml"
    beside.write_text(CRUISE.replace('aircraft = "navion"', 'aircraft = "navion"\npilot = "mine.toml"'))
    assert load_scenario(str(beside)).config.pilot == str(tmp_path / "mine.toml")
    shipped = tmp_path / "shipped.toml"
    shipped.write_text(CRUISE.replace('aircraft = "navion"', 'aircraft = "navion"\npilot = "3-2-1-1"'))
    assert load_scenario(str(shipped)).config.pilot == "3-2-1-1"
    (tmp_path / "broken.toml").write_text(
        '[[input]]\naxis = "stick_pitch"\nshape = "wiggle"\namplitude = 0.1\n'
    )
    broken = tmp_path / "uses-broken.toml"
    broken.write_text(CRUISE.replace('aircraft = "navion"', 'aircraft = "navion"\npilot = "broken.toml"'))
    with pytest.raises(
        ScenarioError, match=r"uses-broken\.toml, line 3: pilot: pilot script .*broken\.toml.*wiggle"
    ):
        load_scenario(str(broken))


def test_a_trim_in_a_steady_wind_is_flown_relative_to_the_air(session: zenoh.Session, tmp_path: Path) -> None:
    """A uniform, steady crosswind: the air-relative motion is the still-air trim's, exactly an
    equilibrium (TAS, alpha and height hold to rounding), and the ground track drifts with the wind."""
    path = tmp_path / "crosswind.toml"
    path.write_text(CRUISE + '[[wind]]\ntype = "steady"\nv_ned_mps = [0.0, 8.0, 0.0]\n')
    flight = Flight(session, str(path), 4.0, "crosswind")
    states = flight.states
    assert max(abs(s.tas_mps - 53.6) for s in states) < 1e-6
    assert max(abs(s.alpha_rad - states[0].alpha_rad) for s in states) < 1e-8
    assert max(abs(s.h_msl_m - 1000.0) for s in states) < 1e-4
    assert states[0].v_ned_mps[1] == pytest.approx(8.0, abs=1e-9)  # the wind's drift, east
    assert states[-1].position_ned_m[1] == pytest.approx(8.0 * 4.0, rel=1e-3)
