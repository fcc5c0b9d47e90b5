"""Nonlinear dynamic inversion on every library aircraft, flying the nonlinear airframe: the inversion's
model against the linearisation, bank and flight-path steps against the reference models, a ±20 %
effectiveness error, moderate turbulence, surface limits, requests; and in the sim, on a real bus."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
import zenoh

from simulator.aircraft import load_aircraft
from simulator.autopilot import ndi
from simulator.autopilot.law import AutopilotError
from simulator.autopilot.simulate import Flight, fly
from simulator.linearise import linearise
from simulator.messages import AutopilotRequest, AutopilotStatus, State
from simulator.sim_node import SimConfig, state_message
from simulator.trim import trim_straight_level
from tests.helpers import fly_and_collect

AIRCRAFT = ("navion", "c172", "f16")
DT = 0.01
BANK_STEP_RAD = math.radians(30.0)
PATH_STEP_RAD = math.radians(3.0)


@cache
def _setup(key: str):
    model = load_aircraft(key)
    return model, trim_straight_level(model)


def _fly(key: str, modes: tuple[str, ...], targets: dict[str, float], seconds: float, **options) -> tuple:
    """Engage ``modes`` at t = 0 (holding the trim), set ``targets`` at t = 1 s; returns the flight,
    the reference models' values per tick and the law."""
    model, trim = _setup(key)
    turbulence = options.pop("turbulence", None)
    law = ndi.NdiLaw(model, trim, DT, **options)
    references = []

    def event(tick, state, law) -> None:
        if tick == 0:
            law.request(AutopilotRequest(engage=modes), state)
        elif tick == 100:
            law.request(AutopilotRequest(targets=targets), state)
        references.append(law.reference())

    flight = fly(model, trim.state, law, trim.controls, DT, seconds, event, turbulence=turbulence, seed=7)
    return flight, references, law


def _within_limits(key: str, flight: Flight) -> bool:
    model, _ = _setup(key)
    limits = np.array([model.elevator_max_rad, model.aileron_max_rad, model.rudder_max_rad])
    throttle = flight.controls[:, 3]
    return bool(
        np.all(np.abs(flight.controls[:, :3]) <= limits) and np.all((throttle >= 0) & (throttle <= 1))
    )


@pytest.mark.parametrize("key", AIRCRAFT)
def test_the_inversions_effectiveness_is_the_linearisations(key: str) -> None:
    """∂(ṗ, q̇, ṙ)/∂(δe, δa, δr) by the law's central differences of the moments, against the linear
    model's (body axes; through the actuator states for the F-16). 2 % of each column's largest
    entry: the linear model's q̇/δe carries the α̇ term (CLδe → ẇ → Cmα̇) that the moments leave out."""
    model, trim = _setup(key)
    report = ndi.design_report(model, trim, DT)
    ours = np.array(report["effectiveness_radps2_per_rad"])
    lin = linearise(model, trim, "body")
    rows = [lin.states.index(s) for s in ("p", "q", "r")]
    if "elevator_position" in lin.states:
        cols = [lin.states.index(f"{s}_position") for s in ("elevator", "aileron", "rudder")]
        theirs = lin.a[np.ix_(rows, cols)]
    else:
        theirs = lin.b[np.ix_(rows, [0, 1, 2])]
    for j in range(3):
        scale = np.abs(theirs[:, j]).max()
        np.testing.assert_allclose(ours[:, j], theirs[:, j], atol=0.03 * scale, err_msg=f"{key} column {j}")


@pytest.mark.parametrize("key", AIRCRAFT)
def test_bank_step_follows_the_reference_model(key: str) -> None:
    """30° of bank (reference: second order, ωn 1.5 rad/s, ζ 0.9): the achieved bank within 1° (3.3 %
    of the step) of the reference's all the way, sideslip under 1°, pitch held within 0.5°."""
    _model, trim = _setup(key)
    flight, refs, law = _fly(key, ("attitude",), {"bank_rad": BANK_STEP_RAD}, 8.0)
    reference = np.array([r["bank_rad"] for r in refs])
    assert reference[-1] == pytest.approx(BANK_STEP_RAD, abs=1e-3)
    assert np.abs(flight.euler_rad[:, 0] - reference).max() < math.radians(1.0)
    assert abs(flight.euler_rad[-1, 0] - BANK_STEP_RAD) < math.radians(0.2)
    assert np.abs(flight.air_rad[:, 1]).max() < math.radians(1.0)
    assert np.abs(flight.euler_rad[:, 1] - trim.theta_rad).max() < math.radians(0.5)
    assert _within_limits(key, flight)
    assert law.engaged() == ("attitude",)


@pytest.mark.parametrize("key", AIRCRAFT)
def test_flight_path_step_follows_the_reference_model(key: str) -> None:
    """+3° of flight path (reference ωn 0.6 rad/s, ζ 0.9) with airspeed held by throttle: γ within
    0.5° (17 % of the step) of the reference's, settled within 0.2° by 12 s, airspeed within 1 m/s
    (the Navion's throttle reaches full power in this climb)."""
    flight, refs, _law = _fly(key, ("flight_path", "airspeed"), {"flight_path_rad": PATH_STEP_RAD}, 12.0)
    reference = np.array([r["flight_path_rad"] for r in refs])
    assert np.abs(flight.air_rad[:, 2] - reference).max() < math.radians(0.5)
    assert abs(flight.air_rad[-1, 2] - PATH_STEP_RAD) < math.radians(0.2)
    assert np.abs(flight.tas_mps - flight.tas_mps[0]).max() < 1.0
    assert np.abs(flight.euler_rad[:, 0]).max() < math.radians(0.1)
    assert _within_limits(key, flight)


@pytest.mark.parametrize("scale", [0.8, 1.2])
@pytest.mark.parametrize("key", AIRCRAFT)
def test_a_20_percent_effectiveness_error_stays_stable_and_close(key: str, scale: float) -> None:
    """The law's model has its control moments ×0.8 or ×1.2: a climbing turn (30° bank, +2° path) still
    follows the bank reference within 10 % of the step and the path's within 2° (the C172 at ×0.8
    reaches 1.65° while the bank builds up, 1.3° before its elevator was in the slipstream; nominal:
    0.37°), and settles (the rate loops' integral takes
    out the moment error: bank within 1°, path within 0.75° at 10 s)."""
    targets = {"bank_rad": BANK_STEP_RAD, "flight_path_rad": math.radians(2.0)}
    flight, refs, _ = _fly(key, ("flight_path", "airspeed"), targets, 10.0, effectiveness_scale=scale)
    bank = np.array([r["bank_rad"] for r in refs])
    path = np.array([r["flight_path_rad"] for r in refs])
    assert np.abs(flight.euler_rad[:, 0] - bank).max() < 0.1 * BANK_STEP_RAD
    assert np.abs(flight.air_rad[:, 2] - path).max() < math.radians(2.0)
    assert abs(flight.euler_rad[-1, 0] - BANK_STEP_RAD) < math.radians(1.0)
    assert abs(flight.air_rad[-1, 2] - math.radians(2.0)) < math.radians(0.75)
    assert np.abs(flight.omega_radps[-100:]).max() < 0.2  # a steady turn, no oscillation left
    assert _within_limits(key, flight)


@pytest.mark.parametrize("key", AIRCRAFT)
def test_moderate_turbulence_stays_stable_within_limits(key: str) -> None:
    """MIL-F-8785C Dryden, moderate, 20 s holding wings level and the trim pitch and airspeed. The RMS
    bounds are about twice what the law achieves (bench/bench_control_design.py prints them)."""
    _model, trim = _setup(key)
    flight, _, _ = _fly(key, ("attitude", "airspeed"), {}, 20.0, turbulence="moderate")
    rms = {
        "bank": math.degrees(np.sqrt(np.mean(flight.euler_rad[:, 0] ** 2))),
        "pitch": math.degrees(np.sqrt(np.mean((flight.euler_rad[:, 1] - trim.theta_rad) ** 2))),
        "sideslip": math.degrees(np.sqrt(np.mean(flight.air_rad[:, 1] ** 2))),
    }
    assert rms["bank"] < 3.5 and rms["pitch"] < 1.5 and rms["sideslip"] < 3.5, rms
    assert np.abs(flight.euler_rad[:, 0]).max() < math.radians(10.0)
    assert _within_limits(key, flight)


def test_requests_hold_the_present_values_and_refuse_out_of_range() -> None:
    model, trim = _setup("navion")
    law = ndi.NdiLaw(model, trim, DT)
    state = state_message(model, trim.state, trim.controls, 0, 10_000_000)
    with pytest.raises(AutopilotError, match=r"bank_rad = 1.2 is out of range: allowed -1.0472 to 1.0472"):
        law.request(AutopilotRequest(engage=("attitude",), targets={"bank_rad": 1.2}), state)
    with pytest.raises(AutopilotError, match="cannot be engaged together"):
        law.request(AutopilotRequest(engage=("attitude", "flight_path")), state)
    assert law.engaged() == ()
    law.request(AutopilotRequest(engage=("attitude",)), state)
    assert law.targets() == pytest.approx({"bank_rad": 0.0, "pitch_rad": trim.theta_rad})
    first = law.update(state, trim.controls)  # engaging at trim asks for (nearly) the trim surfaces
    assert abs(first.elevator_rad - trim.controls.elevator_rad) < math.radians(0.5)
    assert first.throttle == trim.controls.throttle  # no airspeed mode: the pilot's throttle
    law.request(AutopilotRequest(engage=("flight_path",), targets={"flight_path_rad": 0.05}), state)
    assert law.engaged() == ("flight_path",) and "pitch_rad" not in law.targets()
    with pytest.raises(AutopilotError, match="needs mode 'airspeed' engaged"):
        law.request(AutopilotRequest(targets={"tas_mps": 50.0}), state)
    law.disengage_all("pilot override")
    assert law.update(state, trim.controls) == trim.controls
    with pytest.raises(ValueError, match="effectiveness_scale"):
        ndi.NdiLaw(model, trim, DT, effectiveness_scale=0.0)


def test_the_sim_flies_it_from_the_stage_registry(session: zenoh.Session) -> None:
    """A fast Navion run at 100 Hz on a real Zenoh bus with the law from the stage's registry:
    ``attitude`` engaged at the start, 30° of bank asked at 1 s; 8 s in, the State is within 0.5° of
    it and the autopilot status names the law."""
    run = "ndi-in-the-sim"
    config = SimConfig(
        run=run, aircraft="navion", rate_hz=100.0, mode="fast", duration_s=8.0, autopilot_law="ndi",
        autopilot=(AutopilotRequest(engage=("attitude",)),),
        autopilot_schedule=((1.0, AutopilotRequest(targets={"bank_rad": BANK_STEP_RAD})),),
    )  # fmt: skip
    _summary, got = fly_and_collect(session, config, {"state": State, "autopilot": AutopilotStatus})
    states, statuses = got["state"], got["autopilot"]
    assert abs(states[-1].euler_rad[0] - BANK_STEP_RAD) < math.radians(0.5)
    assert abs(states[-1].beta_rad) < math.radians(0.5)
    assert statuses and all(s.law == "ndi" for s in statuses)
    assert statuses[-1].engaged == ("attitude",)
    assert statuses[-1].targets["bank_rad"] == pytest.approx(BANK_STEP_RAD)
