"""LQR stability augmentation on every library aircraft: the designs (eigenvalues, margins), and the
law flying the nonlinear airframe (pulse rejection, attitude and pitch-rate tracking, requests)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from functools import cache

import msgspec
import numpy as np
import pytest

from simulator.aircraft import load_aircraft
from simulator.autopilot import lqr
from simulator.autopilot.law import AutopilotError
from simulator.autopilot.simulate import fly
from simulator.autopilot.stage import law_factory
from simulator.messages import AutopilotRequest, Controls
from simulator.modes import mode, modes
from simulator.runway import Runway
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level

AIRCRAFT = ("navion", "c172", "f16")
DT = 0.01
"""The law's step in the flights here (100 Hz; the margins are also checked at the sim's 500 Hz)."""


@cache
def _setup(key: str):
    model = load_aircraft(key)
    trim = trim_straight_level(model)
    return model, trim, lqr.design_schedule(model, trim, DT)


def _law(key: str) -> lqr.LqrLaw:
    model, trim, schedule = _setup(key)
    return lqr.LqrLaw(model, trim, DT, schedule=schedule)


@pytest.mark.parametrize("key", AIRCRAFT)
def test_closed_loop_is_stable_and_better_damped_than_the_aircraft(key: str) -> None:
    _model, _trim, schedule = _setup(key)
    for point in schedule:
        for name, design in point.designs.items():
            assert np.all(design.closed_loop_eigenvalues.real < -0.01), (key, point.tas_mps, name)
        for name, pairs in (("lon_sas", ("short period", "phugoid")), ("lat_sas", ("Dutch roll",))):
            d = point.designs[name]
            open_ = modes(d.open_loop)
            closed = modes(_closed_loop_model(d))
            for pair in pairs:  # better damped; the lightly damped modes (ζ < 0.3 open) by a wide margin
                before = mode(open_, pair).damping_ratio
                assert _damping(closed, pair) > before + (0.3 if before < 0.3 else 0.02), (key, pair)
            assert all(m.damping_ratio >= 0.45 for m in closed), (key, point.tas_mps, name)
        lat = point.designs["lat_sas"]
        spiral = mode(modes(lat.open_loop), "spiral").eigenvalue.real
        slowest = max(v.real for v in lat.closed_loop_eigenvalues)
        assert slowest < min(-0.5, spiral), (key, point.tas_mps)  # the spiral is gone


def _damping(modes_, name: str) -> float:
    """ζ of the mode ``name``; 1 if the augmentation has split it into two real roots (overdamped)."""
    if any(m.name == f"{name} (real)" for m in modes_):
        assert all(m.eigenvalue.real < 0.0 for m in modes_ if m.name == f"{name} (real)")
        return 1.0
    return mode(modes_, name).damping_ratio


def _closed_loop_model(design: lqr.Design):
    """The design's rigid-body linear model with the closed-loop A (named modes need no integrators)."""
    return replace(design.open_loop, a=design.a - design.b @ design.gain)


@pytest.mark.parametrize("key", AIRCRAFT)
def test_margins_as_designed_have_lqr_guarantee_and_as_implemented_meet_the_targets(key: str) -> None:
    model, trim, schedule = _setup(key)
    at_500_hz = lqr.design_schedule(model, trim, 0.002, speed_factors=(1.0,))[0]
    for point in [*schedule, at_500_hz]:
        for name, design in point.designs.items():
            for m in design.margins:  # continuous LQR, diagonal R: −6 dB … ∞, ≥ 60°
                assert m.gain_reduction_db >= 6.02 - 1e-3 and math.isinf(m.gain_increase_db), (name, m)
                assert m.phase_deg >= 60.0 - 1e-6, (name, m)
            for m in design.margins_implemented:  # the targets, with the hold and actuators
                assert m.gain_db >= 6.0 and m.phase_deg >= 45.0, (key, point.tas_mps, name, m)


def test_margins_see_what_the_actuators_cost() -> None:
    """The F-16's 20.2 rad/s surface lag takes phase from its fast loops; the derivative models have
    none, so only the hold's (tiny) delay is left."""
    _m, _t, schedule = _setup("f16")
    d = schedule[1].designs["lat_sas"]
    aileron, implemented = d.margins[0], d.margins_implemented[0]
    assert implemented.phase_deg < aileron.phase_deg - 20.0
    assert math.isfinite(implemented.gain_increase_db)
    _m, _t, schedule = _setup("navion")
    d = schedule[1].designs["lon_sas"]
    assert abs(d.margins_implemented[0].phase_deg - d.margins[0].phase_deg) < 3.0


def test_gain_schedule_interpolates_between_design_points() -> None:
    schedule = _setup("navion")[2]
    law = _law("navion")
    scheduled = law._gains["lon_sas"]
    low, high = schedule[0], schedule[-1]
    assert not np.allclose(low.designs["lon_sas"].gain, high.designs["lon_sas"].gain, rtol=0.05)
    np.testing.assert_allclose(scheduled.gain(schedule[1].qbar_pa), schedule[1].designs["lon_sas"].gain)
    np.testing.assert_allclose(scheduled.gain(0.1 * low.qbar_pa), low.designs["lon_sas"].gain)
    middle = 0.5 * (schedule[0].qbar_pa + schedule[1].qbar_pa)
    np.testing.assert_allclose(
        scheduled.gain(middle),
        0.5 * (schedule[0].designs["lon_sas"].gain + schedule[1].designs["lon_sas"].gain),
    )


def _engage(mode_name: str, targets: dict[str, float] | None = None, at_tick: int = 100):
    def event(tick, state, law) -> None:
        if tick == 0:
            law.request(AutopilotRequest(engage=(mode_name,)), state)
        if targets and tick == at_tick:
            law.request(AutopilotRequest(targets=targets), state)

    return event


@pytest.mark.parametrize("key", AIRCRAFT)
def test_a_pulse_dies_out_on_the_nonlinear_airframe(key: str) -> None:
    """Half a second of 30 % elevator, aileron and rudder, then hands off: the SAS brings the aircraft
    back to its condition; without it the Dutch roll, spiral and phugoid are still going."""
    model, trim, _ = _setup(key)
    c = trim.controls

    def pilot(t: float) -> Controls:
        if 1.0 <= t < 1.5:
            return msgspec.structs.replace(
                c,
                elevator_rad=c.elevator_rad - 0.3 * model.elevator_max_rad,
                aileron_rad=c.aileron_rad + 0.3 * model.aileron_max_rad,
                rudder_rad=0.3 * model.rudder_max_rad,
            )
        return c

    with_sas = fly(model, trim.state, _law(key), pilot, DT, 15.0, _engage("lqr_sas"))
    without = fly(model, trim.state, _law(key), pilot, DT, 15.0)
    peak = np.abs(with_sas.omega_radps).max()
    tail = slice(int(12.0 / DT), None)
    assert peak > math.radians(2.0)  # the pulse did disturb it
    assert np.abs(with_sas.omega_radps[tail]).max() < 0.01 * peak
    assert np.abs(with_sas.euler_rad[tail, 0]).max() < math.radians(0.2)
    assert np.abs(with_sas.air_rad[tail, 1]).max() < math.radians(0.1)
    assert abs(with_sas.euler_rad[-1, 1] - trim.theta_rad) < math.radians(0.3)
    assert abs(with_sas.tas_mps[-1] - with_sas.tas_mps[0]) < 0.3
    assert np.abs(without.euler_rad[tail, 0]).max() > 5.0 * np.abs(with_sas.euler_rad[tail, 0]).max()


@pytest.mark.parametrize("key", AIRCRAFT)
def test_attitude_hold_reaches_bank_and_pitch_targets_coordinated(key: str) -> None:
    model, trim, _ = _setup(key)
    bank, pitch = math.radians(30.0), trim.theta_rad + math.radians(2.0)
    law = _law(key)
    flight = fly(model, trim.state, law, trim.controls, DT, 25.0,
                 _engage("attitude_hold", {"bank_rad": bank, "pitch_rad": pitch}))  # fmt: skip
    tail = slice(int(20.0 / DT), None)
    assert np.abs(flight.euler_rad[tail, 0] - bank).max() < math.radians(0.5)
    assert np.abs(flight.euler_rad[tail, 1] - pitch).max() < math.radians(0.5)
    assert np.abs(flight.air_rad[:, 1]).max() < math.radians(2.0)
    assert np.abs(flight.air_rad[tail, 1]).max() < math.radians(0.2)
    assert abs(flight.tas_mps[-1] - flight.tas_mps[0]) < 1.0
    assert law.targets() == pytest.approx(
        {"bank_rad": bank, "pitch_rad": pitch, "tas_mps": flight.tas_mps[0]}
    )


@pytest.mark.parametrize("key", AIRCRAFT)
def test_pitch_rate_command_follows_the_target_then_holds_attitude(key: str) -> None:
    model, trim, _ = _setup(key)
    law = _law(key)

    def event(tick, state, law) -> None:
        if tick == 0:
            law.request(AutopilotRequest(engage=("pitch_rate_command",)), state)
        elif tick == 100:
            law.request(AutopilotRequest(targets={"pitch_rate_radps": 0.03}), state)
        elif tick == 400:
            law.request(AutopilotRequest(targets={"pitch_rate_radps": 0.0}), state)

    flight = fly(model, trim.state, law, trim.controls, DT, 12.0, event)
    q = flight.omega_radps[:, 1]
    assert np.abs(q[250:400] - 0.03).max() < 0.006  # within 20 % after 1.5 s (speed falls meanwhile)
    theta = flight.euler_rad[:, 1]
    assert theta[400] - theta[100] == pytest.approx(0.09, abs=0.02)
    # released: the attitude is held, but for the slow drift of a climb on a fixed throttle (the
    # speed bleeds off, α and the integrator follow): under a tenth of the rate it was pitching at
    assert np.abs(np.diff(theta[800:])).max() / DT < 0.003


def test_requests_are_all_or_nothing_and_engagement_is_bumpless() -> None:
    model, trim, _ = _setup("navion")
    law = _law("navion")
    state = state_message(model, trim.state, trim.controls, 0, 10_000_000)
    with pytest.raises(AutopilotError, match="unknown mode 'autoland'"):
        law.request(AutopilotRequest(engage=("autoland",)), state)
    with pytest.raises(AutopilotError, match=r"bank_rad = 2.0 is out of range: allowed -1.05 to 1.05"):
        law.request(AutopilotRequest(engage=("attitude_hold",), targets={"bank_rad": 2.0}), state)
    assert law.engaged() == ()
    with pytest.raises(AutopilotError, match="cannot be engaged together"):
        law.request(AutopilotRequest(engage=("lqr_sas", "attitude_hold")), state)
    with pytest.raises(AutopilotError, match="needs mode 'attitude_hold' engaged"):
        law.request(AutopilotRequest(engage=("lqr_sas",), targets={"pitch_rad": 0.1}), state)
    assert law.engaged() == ()
    law.request(AutopilotRequest(engage=("attitude_hold",)), state)
    engaged = law.update(state, trim.controls)  # bumpless at engagement
    for field in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle"):
        assert getattr(engaged, field) == pytest.approx(getattr(trim.controls, field), abs=1e-12)
    law.request(AutopilotRequest(engage=("lqr_sas",)), state)  # one mode at a time: it replaces
    assert law.engaged() == ("lqr_sas",)
    law.disengage_all("pilot override")
    assert law.engaged() == () and law.update(state, trim.controls) == trim.controls


def test_the_stage_builds_it_from_its_registry() -> None:
    model, trim, _ = _setup("navion")
    law = law_factory("lqr")(model, trim, DT, Runway())
    assert law.name == "lqr" and set(law.modes()) == {"lqr_sas", "pitch_rate_command", "attitude_hold"}
    assert law.axes["roll"] == ("attitude_hold",)  # the SAS stays when the pilot flies through it


@pytest.mark.parametrize("key", AIRCRAFT)
def test_design_report_is_plain_json(key: str) -> None:
    model, trim, _ = _setup(key)
    report = json.loads(json.dumps(lqr.design_report(model, trim, DT), allow_nan=False))
    assert report["law"] == "lqr" and len(report["schedule"]) == 3
    lat = report["schedule"][1]["designs"]["lat_sas"]
    assert {m["name"] for m in lat["closed_loop"]} == {"roll subsidence", "Dutch roll", "spiral"}
    assert [m["input"] for m in lat["margins_implemented"]] == ["aileron", "rudder"]
    assert np.array(lat["gain"]).shape == (2, 4)
    # a discrete design at the law's 100 Hz would differ by a few % (the continuous one is flown;
    # measured 1.5-7 % over the schedules)
    differences = [
        d["discrete_gain_relative_difference"] for p in report["schedule"] for d in p["designs"].values()
    ]
    assert 0.0 < min(differences) and max(differences) < 0.1
