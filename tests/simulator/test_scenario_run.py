"""``flightloop run SCENARIO`` end to end (real processes, bus and MCAP), reset to the scenario's start,
the live turbulence command through real Zenoh, and what the logged State says."""

from __future__ import annotations

import math
import subprocess
import threading
from dataclasses import replace
from pathlib import Path

import msgspec
import pytest
import zenoh
from mcap.reader import make_reader

from simulator import airframe, bus, earth, messages
from simulator.aircraft import load_aircraft
from simulator.cli import build_parser, main
from simulator.fly import _scenario_config
from simulator.messages import Controls, Event, State, TurbulenceRequest
from simulator.rigid_body import assemble_derivatives, translational_acceleration
from simulator.scenario import SCENARIOS_DIR, load_scenario
from simulator.sim_node import SimNode
from simulator.trim import trim_straight_level
from simulator.turbulence_command import TurbulenceSwitch, switch_seed
from tests.helpers import FLIGHTLOOP, REPO, wait_until


def flightloop(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*FLIGHTLOOP, *args], cwd=REPO, capture_output=True, text=True, timeout=120)


def test_run_records_the_new_state_fields_and_attaches_the_scenario(tmp_path: Path, endpoint: str) -> None:
    out = tmp_path / "cruise.mcap"
    result = flightloop(
        "run", "navion-cruise", "--fast", "--duration", "2", "--record", str(out), "--bus", endpoint
    )
    assert result.returncode == 0, result.stderr
    assert "flew 2 s: 1000 ticks" in result.stdout
    states, attachments = [], {}
    with out.open("rb") as stream:
        reader = make_reader(stream)
        for _schema, channel, message in reader.iter_messages():
            if channel.topic.endswith("/state"):
                states.append(messages.decode(message.data, State))
            elif channel.topic.endswith("/run"):
                info = messages.decode(message.data, messages.RunInfo)
        stream.seek(0)
        attachments = {a.name: a.data for a in make_reader(stream).iter_attachments()}
    assert len(states) == 1000
    scenario_file = SCENARIOS_DIR / "navion-cruise.toml"
    assert info.scenario == str(scenario_file)
    assert attachments["scenario/navion-cruise.toml"] == scenario_file.read_bytes()
    first, last = states[0], states[-1]
    # heading east from the origin at 47.4647 N, 122.3078 W: latitude fixed, longitude growing by
    # east / (N cos lat) (flat-Earth mapping), height 1000 m
    assert first.lat_deg == pytest.approx(47.4647, abs=1e-12) and first.lon_deg == pytest.approx(-122.3078)
    _, k_east = earth.flat_earth_deg_per_m(47.4647)
    assert last.lon_deg - first.lon_deg == pytest.approx(last.position_ned_m[1] * k_east, rel=1e-9)
    assert last.position_ned_m[1] == pytest.approx(2.0 * 53.6, rel=1e-3)
    assert last.lat_deg == pytest.approx(first.lat_deg, abs=1e-9)
    # trimmed: aero + thrust + weight balance (the specific force is the aero + thrust force over m)
    mass = load_aircraft("navion").mass_properties.mass_kg
    total = [a + b for a, b in zip(first.force_aero_body_n, first.force_propulsion_body_n, strict=True)]
    assert total == pytest.approx([mass * f for f in first.specific_force_body_mps2], rel=1e-12)
    assert first.force_propulsion_body_n[0] > 0.0 and first.force_aero_body_n[0] < 0.0  # thrust = drag
    assert first.tas_mps > first.cas_mps > 0.9 * first.tas_mps  # 1000 m: CAS ≈ EAS < TAS
    assert first.eas_mps == pytest.approx(first.cas_mps, rel=2e-3)
    assert all(math.isfinite(v) for v in (first.cas_mps, first.eas_mps, *first.moment_aero_body_nm))


def test_run_bad_scenario_is_one_line_naming_file_and_element(tmp_path: Path, capsys) -> None:
    """The command line itself (``simulator.cli.main``, in this process: no flight starts)."""
    bad = tmp_path / "bad.toml"
    bad.write_text('aircraft = "navion"\n[initial.trim]\ntas_mps = -5.0\n')
    assert main(["run", str(bad), "--fast"]) == 2
    error = capsys.readouterr().err
    assert (
        error == f"flightloop: error: scenario {bad}, line 3: [initial.trim] tas_mps: must be > 0, not -5.0\n"
    )
    assert main(["fly", "--headless", "--scenario", "navion-cruise", "--aircraft", "f16"]) == 2
    assert "--aircraft: set by the scenario navion-cruise" in capsys.readouterr().err


def test_pilot_flies_a_scenario_that_names_none_and_is_refused_by_one_that_does(
    tmp_path: Path, capsys
) -> None:
    fly_args = ["fly", "--headless", "--fast", "--scenario", "navion-cruise", "--pilot", "3-2-1-1"]
    parsed = build_parser("fly").parse_args(fly_args)
    assert _scenario_config(parsed).pilot == "3-2-1-1"
    scripted = tmp_path / "scripted.toml"
    scripted.write_text('aircraft = "navion"\npilot = "pitch-doublet"\n')
    assert _scenario_config(build_parser("fly").parse_args([*fly_args[:4], str(scripted)])).pilot == (
        "pitch-doublet"
    )
    assert main(["run", str(scripted), "--fast", "--pilot", "3-2-1-1"]) == 2
    assert f"--pilot: set by the scenario {scripted}" in capsys.readouterr().err


class Live:
    """A scenario flown in real time on the test's bus; its States and Events, in publication order."""

    def __init__(self, session: zenoh.Session, name: str, run: str) -> None:
        self.config = replace(load_scenario(name).config, mode="realtime", duration_s=None, run=run)
        self.states: list[State] = []
        self.events: list[Event] = []
        self._subscriber = session.declare_subscriber(bus.key(run, "**"), self._on_sample)
        self.node = SimNode(self.config, session)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.node.run, args=(self.stop,), daemon=True)
        self.thread.start()

    def _on_sample(self, sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic == "state":
            self.states.append(messages.decode(sample.payload.to_bytes(), State))
        elif topic == "events":
            self.events.append(messages.decode(sample.payload.to_bytes(), Event))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(10)
        self.node.close()
        self._subscriber.undeclare()


def test_reset_returns_to_the_scenarios_explicit_start(session: zenoh.Session) -> None:
    """The upset scenario's start is an explicit state, not a trim: a reset after it has fallen away
    puts back exactly that state (position, attitude, velocity, rates, controls)."""
    live = Live(session, "navion-upset", "upset")
    try:
        assert wait_until(lambda: len(live.states) > 150)  # 0.3 s: it has rolled and dropped
        first = live.states[0]
        assert live.states[-1].euler_rad != first.euler_rad
        assert bus.send_command(session, "upset", "reset").ok
        assert wait_until(lambda: any(e.kind == "reset" for e in live.events))
        reset_t = next(e.t_ns for e in live.events if e.kind == "reset")
        assert wait_until(lambda: live.states[-1].t_ns >= reset_t)
        after = next(s for s in live.states if s.t_ns == reset_t)
        for name in ("position_ned_m", "q_body_to_ned", "v_body_mps", "omega_body_radps", "controls"):
            assert getattr(after, name) == getattr(first, name), name
        assert math.degrees(after.euler_rad[0]) == pytest.approx(60.0, abs=1e-9)
    finally:
        live.close()


def test_the_turbulence_command_switches_the_gusts_in_flight(session: zenoh.Session) -> None:
    live = Live(session, "navion-cruise", "gusty")
    try:
        assert wait_until(lambda: len(live.states) > 50)
        calm = [s.alpha_rad for s in live.states[-50:]]
        assert max(calm) - min(calm) < 1e-9  # trimmed in still air
        still = bus.send_command(session, "gusty", "turbulence", TurbulenceRequest(severity="none"))
        assert still.ok and still.turbulence == "none"
        query = session.get(bus.command_key("gusty", "turbulence"), payload=b'{"severity":"extreme"}')
        bad = next(msgspec.json.decode(r.ok.payload.to_bytes(), type=messages.CommandReply) for r in query)
        assert not bad.ok and "severity" in bad.error and "extreme" in bad.error
        reply = bus.send_command(session, "gusty", "turbulence", TurbulenceRequest(severity="severe"))
        assert reply.ok and reply.turbulence == "severe"
        assert wait_until(lambda: any(e.text == "turbulence severe (dryden)" for e in live.events))
        switched = next(e.t_ns for e in live.events if e.text == "turbulence severe (dryden)")
        assert wait_until(lambda: live.states[-1].t_ns > switched + 500_000_000)
        gusty = [s.alpha_rad for s in live.states if s.t_ns > switched][:250]
        assert max(gusty) - min(gusty) > 0.005  # severe turbulence at 1000 m: tenths of a degree and more
        assert bus.send_command(session, "gusty", "turbulence", TurbulenceRequest(severity="none")).ok
        assert wait_until(lambda: live.events[-1].text == "turbulence none")
    finally:
        live.close()


def test_a_turbulence_switch_is_seeded_from_the_run_seed_and_its_tick() -> None:
    """Same seed and switch tick: the same gusts bit for bit; another tick or seed: other gusts."""

    def gusts(seed: int, tick: int) -> list[tuple[float, ...]]:
        switch = TurbulenceSwitch(10.0, 0.002, "none", "dryden", seed)
        switch._request(TurbulenceRequest(severity="moderate"))
        assert switch.apply(tick) == "turbulence moderate (dryden)" and switch.apply(tick + 1) is None
        return [switch.generator.step(300.0, 50.0) for _ in range(100)]

    assert gusts(3, 1000) == gusts(3, 1000)
    assert gusts(3, 1000) != gusts(3, 1001) and gusts(3, 1000) != gusts(4, 1000)
    assert switch_seed(3, 1000) == switch_seed(3, 1000) >= 0


@pytest.mark.parametrize("key", ["navion", "c172", "f16"])
def test_state_forces_and_moments_reproduce_the_airframes_own_rates(key: str) -> None:
    """Away from trim, in wind and gusts: (aero + propulsion) force and moment through the rigid-body
    equations give exactly the airframe's derivatives, so nothing is missing or counted twice (the
    Cmα̇ term included)."""
    model = load_aircraft(key)
    trim = trim_straight_level(model)
    x = list(trim.state)
    x[5] += 3.0  # more alpha
    x[10:13] = (0.05, 0.1, -0.02)
    controls = Controls(elevator_rad=trim.controls.elevator_rad - 0.02, aileron_rad=0.01, rudder_rad=0.01,
                        throttle=trim.controls.throttle)  # fmt: skip
    air = airframe.AirMotion((2.0, 1.0, 0.5), (0.3, 0.1, 0.2), (0.01, 0.02, 0.0))
    out = airframe.outputs(model, tuple(x), controls, air)
    force = [a + b for a, b in zip(out.force_aero_body_n, out.force_propulsion_body_n, strict=True)]
    moment = [a + b for a, b in zip(out.moment_aero_body_nm, out.moment_propulsion_body_nm, strict=True)]
    props = model.mass_properties
    accelerations = translational_acceleration(1.0 / props.mass_kg, tuple(x), *force)
    rates = assemble_derivatives(props, tuple(x), *accelerations, *moment)
    expected = airframe.derivatives(model, tuple(x), controls, air)
    assert rates[:13] == pytest.approx(expected[:13], rel=1e-12, abs=1e-12)
    assert out.force_propulsion_body_n[0] > 0.0 and out.moment_aero_body_nm[1] != 0.0


def test_the_flat_earth_mapping_matches_the_ellipsoid_near_the_origin() -> None:
    """1 km north or east of an origin at 47 N: the WGS-84 points the mapping gives are 1 km from the
    origin (the chord of a 1 km arc differs from it by 1e-6 m), and the inverse returns the metres."""
    origin = (47.0, 11.0)
    o = earth.geodetic_to_ecef(math.radians(47.0), math.radians(11.0), 0.0)
    for north, east in ((1000.0, 0.0), (0.0, 1000.0)):
        lat, lon = earth.flat_earth_geodetic_deg(north, east, origin)
        p = earth.geodetic_to_ecef(math.radians(lat), math.radians(lon), 0.0)
        assert math.dist(o, p) == pytest.approx(1000.0, abs=1e-3)
        assert earth.flat_earth_ned_m(lat, lon, origin) == pytest.approx((north, east), abs=1e-9)
    assert earth.flat_earth_geodetic_deg(0.0, 1e6, (0.0, 179.0))[1] < -170.0  # wraps at the date line
    with pytest.raises(ValueError, match=r"within ±89\.9"):
        earth.flat_earth_deg_per_m(90.0)
