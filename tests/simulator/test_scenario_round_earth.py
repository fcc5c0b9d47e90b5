"""Flying on the round rotating Earth (simulator.round_earth): local and ECEF states are each other's
inverse, the forces are the flat airframe's, and a round-Earth trim flies steady."""

from __future__ import annotations

import math
import threading
from dataclasses import replace
from pathlib import Path

import pytest
import zenoh

from simulator import airframe, bus, earth, messages, round_earth
from simulator.aircraft import load_aircraft
from simulator.messages import Controls, State
from simulator.rigid_body import rotate_ned_to_body
from simulator.scenario import load_scenario
from simulator.sim_node import SimNode
from simulator.trim import trim_round_earth
from tests.helpers import wait_until

ORIGIN = (45.0, 7.0)


def test_local_and_ecef_states_are_each_others_inverse() -> None:
    local = (
        1500.0,
        -700.0,
        -2000.0,
        50.0,
        2.0,
        3.0,
        *earth.ned_to_ecef_quat(0.3, 0.2),
        0.1,
        -0.05,
        0.02,
        0.7,
    )
    x = round_earth.ecef_state(local, ORIGIN)
    assert len(x) == 14
    assert round_earth.local_state(x, ORIGIN) == pytest.approx(local, abs=1e-9)
    lat, lon, h = earth.ecef_to_geodetic(x[0:3])
    assert (math.degrees(lat), math.degrees(lon)) == pytest.approx(
        earth.flat_earth_geodetic_deg(1500.0, -700.0, ORIGIN), abs=1e-12
    )
    assert h == pytest.approx(2000.0, abs=1e-6)
    # at rest relative to the Earth, the inertial body rates are the Earth's rotation
    resting = round_earth.ecef_state(
        (0.0, 0.0, -10.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), ORIGIN
    )
    omega_ie = math.radians(45.0)
    assert resting[10:13] == pytest.approx(
        (earth.OMEGA_E_RADPS * math.cos(omega_ie), 0.0, -earth.OMEGA_E_RADPS * math.sin(omega_ie)), abs=1e-15
    )


@pytest.mark.parametrize("key", ["navion", "f16"])
def test_a_round_earth_trim_flies_steady_and_north_at_the_meridians_rate(key: str) -> None:
    """trim_round_earth's straight and level flight heading north at 45 deg, flown 10 s at 500 Hz: the
    height stays within 2 cm and the TAS within 5 mm/s (the trim is steady at the instant; latitude,
    gravity and the transport rate change slowly along the meridian), the bank holds the Coriolis
    balance, and the latitude grows at V / (M + h)."""
    model = load_aircraft(key)
    h, v = model.trim_altitude_m, model.trim_tas_mps
    trimmed = trim_round_earth(model, math.radians(ORIGIN[0]), math.radians(ORIGIN[1]), h, v)
    x = trimmed.state_ecef
    start = airframe.outputs(model, round_earth.local_state(x, ORIGIN), trimmed.controls)
    for _ in range(5000):
        x = round_earth.step(model, x, trimmed.controls, 0.002, ORIGIN)
    local = round_earth.local_state(x, ORIGIN)
    end = airframe.outputs(model, local, trimmed.controls)
    assert -local[2] == pytest.approx(h, abs=0.02)
    assert end.tas_mps == pytest.approx(start.tas_mps, abs=5e-3)
    assert end.euler_rad[0] == pytest.approx(trimmed.phi_rad, abs=1e-6) and trimmed.phi_rad != 0.0
    m_radius, _ = earth.radii_of_curvature_m(math.radians(ORIGIN[0]))
    lat = math.degrees(earth.ecef_to_geodetic(x[0:3])[0])
    assert math.radians(lat - ORIGIN[0]) == pytest.approx(10.0 * v / (m_radius + h), rel=1e-3)


def test_the_round_earth_rates_use_the_flat_airframes_force_and_moment() -> None:
    """The force and moment solved back from the flat rates at the local state are the airframe's
    (aero + propulsion from airframe.outputs, Cmα̇ included; the gear is out of reach at 800 m), and
    the round-Earth rates are earth.derivatives_ecef of them; the model's own states keep their rates."""
    model = load_aircraft("f16")
    local = (0.0, 0.0, -800.0, 145.0, 3.0, 12.0, 1.0, 0.0, 0.0, 0.0, 0.1, 0.2, -0.1, 0.01, 0.02, 0.0, 40.0)
    local += (0.001,) * (airframe.n_states(model) - len(local))  # tyre deflections, relaxing
    controls = Controls(elevator_rad=-0.05, aileron_rad=0.02, rudder_rad=0.01, throttle=0.7)
    air = airframe.AirMotion((3.0, -2.0, 0.5))
    x = round_earth.ecef_state(local, ORIGIN)
    out = airframe.outputs(model, local, controls, air)
    force = [a + b for a, b in zip(out.force_aero_body_n, out.force_propulsion_body_n, strict=True)]
    moment = [a + b for a, b in zip(out.moment_aero_body_nm, out.moment_propulsion_body_nm, strict=True)]
    expected = earth.derivatives_ecef(model.mass_properties, x[:13], force, moment)
    rates = round_earth.derivatives(model, x, controls, ORIGIN, air)
    assert rates[:13] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert rates[13:] == airframe.derivatives(model, local, controls, air)[13:]


def test_a_wgs84_scenario_flies_on_the_rotating_ellipsoid(session: zenoh.Session) -> None:
    """navion-round-earth, 6 s in the sim loop: trimmed on the ellipsoid it holds its height (3 cm) and
    the Coriolis bank, its latitude grows at V / (M + h), and the State's body rates are those relative
    to inertial space: the Earth's rotation plus the transport rate along the meridian."""
    config = replace(load_scenario("navion-round-earth").config, mode="fast", duration_s=6.0, run="round")
    states: list[State] = []
    infos: list[messages.RunInfo] = []

    def on_sample(sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic == "state":
            states.append(messages.decode(sample.payload.to_bytes(), State))
        elif topic == "run":
            infos.append(messages.decode(sample.payload.to_bytes(), messages.RunInfo))

    subscriber = session.declare_subscriber(bus.key("round", "**"), on_sample)
    node = SimNode(config, session)
    try:
        assert node.run(threading.Event()).end_reason == "flew 6 s"
        assert wait_until(lambda: len(states) == 3000)
    finally:
        node.close()
        subscriber.undeclare()
    first, last = states[0], states[-1]
    assert infos[0].earth == "wgs84" and infos[0].scenario.endswith("navion-round-earth.toml")
    assert max(abs(s.h_msl_m - 1000.0) for s in states) < 0.03
    assert last.euler_rad[0] == pytest.approx(config.start.phi_rad, abs=1e-6) and config.start.phi_rad < 0.0
    m_radius, _ = earth.radii_of_curvature_m(math.radians(45.0))
    assert math.radians(last.lat_deg - first.lat_deg) == pytest.approx(
        (last.t_ns - first.t_ns) * 1e-9 * 53.6 / (m_radius + 1000.0), rel=1e-3
    )
    transport = (0.0, -first.v_ned_mps[0] / (m_radius + 1000.0), 0.0)
    omega_in = [a + b for a, b in zip(earth.earth_rate_ned_radps(math.radians(45.0)), transport, strict=True)]
    assert first.omega_body_radps == pytest.approx(
        rotate_ned_to_body(first.q_body_to_ned, omega_in), abs=1e-9
    )


def test_an_explicit_wgs84_start_takes_its_body_rates_as_inertial(tmp_path: Path) -> None:
    path = tmp_path / "spin.toml"
    path.write_text(
        'aircraft = "navion"\nearth = "wgs84"\n[initial]\nlat_deg = 60.0\nlon_deg = 10.0\nalt_m = 500.0\n'
        "[initial.state]\nv_ned_mps = [50.0, 0.0, 0.0]\neuler_deg = [10.0, 5.0, 30.0]\n"
        "omega_body_deg_s = [0.0, 2.0, 0.0]\n[initial.state.controls]\nthrottle = 0.5\n"
    )
    config = load_scenario(str(path)).config
    model = load_aircraft("navion")
    state = round_earth.state_message(model, config.start.state, config.start.controls, 0, 2_000_000, None,
                                      config.origin_lat_lon_deg)  # fmt: skip
    assert state.omega_body_radps == pytest.approx((0.0, math.radians(2.0), 0.0), abs=1e-15)
    assert state.lat_deg == pytest.approx(60.0, abs=1e-12) and state.v_ned_mps == pytest.approx(
        (50.0, 0.0, 0.0)
    )
    assert config.start.state[10] != 0.0  # the local state's rates are relative to the Earth
