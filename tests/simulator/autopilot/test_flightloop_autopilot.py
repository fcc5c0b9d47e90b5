"""Our autopilot on every library aircraft: designed margins, and the issue's step responses flown on the
NONLINEAR airframe (simulate.fly: State → law → RK4 step, as the sim loop does), in still air and in
moderate turbulence; the law's refusals."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from scipy import signal
from scipy.signal import find_peaks

from simulator.aircraft import load_aircraft
from simulator.atmosphere import calibrated_airspeed_mps, isa
from simulator.autopilot.design import Block, ClosedLoop, Plant, StateSpace, design, margins
from simulator.autopilot.flightloop_law import BANK_LIMIT_DEFAULT_RAD, FlightloopLaw
from simulator.autopilot.law import AutopilotError
from simulator.autopilot.simulate import Flight, StepChecks, fly
from simulator.messages import AutopilotRequest
from simulator.runway import Runway
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level

AIRCRAFT = ("navion", "c172", "f16")
RATE_HZ = {"navion": 50.0, "c172": 50.0, "f16": 100.0}
"""Loop rates of the flights: the fastest loops cross over near 5 rad/s (the C172's pitch loop, half a
50 Hz step costs 6 deg of its 60 there; the F-16's pitch damper, 100 Hz: 3 deg of its 100)."""
FT = 0.3048
KT = 1852.0 / 3600.0
ALT_STEP_AT_S, HEADING_AT_S, CAS_AT_S, END_S = 1.0, 31.0, 61.0, 101.0


def test_margins_of_a_textbook_loop() -> None:
    """K/(s(s+1)(s+2)) with K = 2: phase crossover at √2 rad/s where |L| = K/6, so GM = 20 log10 3;
    gain crossover where ω²(ω²+1)(ω²+4) = K², PM = 180 − 90 − atan ω − atan(ω/2)."""
    a, b, c, d = signal.tf2ss([2.0], [1.0, 3.0, 2.0, 0.0])
    m = margins(StateSpace(a, b, c, d))
    wc = float(np.sqrt(np.roots([1.0, 5.0, 4.0, -4.0]).real.max()))
    assert m.gain_margin_db == pytest.approx(20.0 * math.log10(3.0), abs=0.02)
    assert m.crossover_radps == pytest.approx(wc, rel=2e-3)
    assert m.phase_margin_deg == pytest.approx(
        90.0 - math.degrees(math.atan(wc) + math.atan(wc / 2.0)), abs=0.1
    )


def test_a_loop_broken_at_its_output_is_minus_gain_times_the_plant() -> None:
    """The pitch damper alone, broken at its output: L = −k_q · q/δe of the aircraft's own linear model."""
    model = load_aircraft("navion")
    result = trim_straight_level(model)
    plant = Plant.of(model, result)
    loop = ClosedLoop(plant, {"pitch_damper": Block("elevator_q", (("q", 1.0),), (0.2,))}).broken_at(
        "elevator_q"
    )
    from simulator.linearise import linearise

    tf = linearise(model, result, "stability").transfer_function("q", "elevator")
    w = np.logspace(-2, 2, 50)
    expected = -0.2 * signal.freqresp(tf, w)[1]
    assert np.allclose(loop.response(w), expected, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_every_loop_meets_its_margins_on_every_aircraft(aircraft: str) -> None:
    result = design(load_aircraft(aircraft))
    assert result.stable
    assert len(result.loops) == 13
    for loop in result.loops:
        m = loop.margins
        assert m.gain_margin_db >= 6.0, (loop.name, loop.configuration, m)
        assert m.phase_margin_deg >= 45.0, (loop.name, loop.configuration, m)


@cache
def _flight(aircraft: str, turbulence: str | None) -> tuple[Flight, dict[str, float]]:
    """Engage altitude, heading and CAS hold at the trim; +100 ft at 1 s, +15 deg heading at 31 s, −5 kt
    CAS at 61 s; fly to 101 s. Returns the flight and the targets after each step."""
    model = load_aircraft(aircraft)
    result = trim_straight_level(model)
    dt = 1.0 / RATE_HZ[aircraft]
    law = FlightloopLaw(model, result, dt, Runway())
    steps = StepChecks(dt, ALT_STEP_AT_S, HEADING_AT_S, CAS_AT_S)
    flight = fly(model, result.state, law, result.controls, dt, END_S, steps, turbulence=turbulence, seed=3)
    return flight, steps.targets


def _cas(flight: Flight) -> np.ndarray:
    return np.array(
        [calibrated_airspeed_mps(v, isa(h)) for v, h in zip(flight.tas_mps, flight.h_m, strict=True)]
    )


def _figures(aircraft: str, turbulence: str | None) -> dict[str, float]:
    flight, targets = _flight(aircraft, turbulence)
    t = flight.t_s
    h_error_ft = (flight.h_m - targets["altitude_m"] - 100.0 * FT) / FT
    step = (t >= ALT_STEP_AT_S) & (t < HEADING_AT_S)
    outside = np.nonzero(np.abs(h_error_ft[step]) > 5.0)[0]
    settle = t[step][outside[-1]] - ALT_STEP_AT_S if outside.size else 0.0
    psi_error_deg = np.degrees(flight.euler_rad[:, 2]) - 15.0
    turn = (t >= HEADING_AT_S) & (t < CAS_AT_S)
    cas_error_kt = (_cas(flight) - targets["cas_mps"] + 5.0 * KT) / KT
    held = t >= CAS_AT_S + 20.0
    return {
        "altitude_overshoot_ft": float(h_error_ft[step].max()),
        "altitude_settling_s": float(settle),
        "heading_overshoot_deg": float(psi_error_deg[turn].max()),
        "heading_error_end_deg": float(psi_error_deg[turn][-1]),
        "bank_max_deg": float(np.degrees(np.abs(flight.euler_rad[turn, 0]).max())),
        "cas_error_max_kt": float(np.abs(cas_error_kt[held]).max()),
        "altitude_rms_ft": float(np.sqrt(np.mean(h_error_ft[t >= ALT_STEP_AT_S + 30.0] ** 2))),
        "heading_rms_deg": float(np.sqrt(np.mean(psi_error_deg[t >= HEADING_AT_S + 30.0] ** 2))),
        "cas_rms_kt": float(np.sqrt(np.mean(cas_error_kt[held] ** 2))),
    }


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_altitude_heading_and_speed_steps_on_the_nonlinear_airframe(aircraft: str) -> None:
    f = _figures(aircraft, None)
    print(aircraft, {k: round(v, 3) for k, v in f.items()})
    assert f["altitude_overshoot_ft"] < 10.0
    assert f["altitude_settling_s"] < 30.0  # within ±5 ft (5 % of the step) for good after this
    assert f["bank_max_deg"] <= math.degrees(BANK_LIMIT_DEFAULT_RAD)
    assert f["heading_overshoot_deg"] < 1.0
    assert abs(f["heading_error_end_deg"]) < 1.0  # and it got there
    assert f["cas_error_max_kt"] < 1.0


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_the_same_in_moderate_turbulence_stays_stable(aircraft: str) -> None:
    """Moderate Dryden turbulence (MIL-F-8785C, seeded): the loops stay stable and hold their targets in
    the RMS sense (bounds generous: the gusts, not the loops, set the figures; printed for the note)."""
    f = _figures(aircraft, "moderate")
    print(aircraft, "moderate turbulence", {k: round(v, 3) for k, v in f.items()})
    assert f["altitude_rms_ft"] < 40.0  # measured 10-19 ft
    assert f["heading_rms_deg"] < 5.0  # 1.0-2.7 deg
    assert f["cas_rms_kt"] < 8.0  # 2.8-4.7 kt: mostly the gust itself (σ_u ≈ 1.5-2 m/s at these heights)
    assert f["bank_max_deg"] < 40.0


def test_out_of_range_unknown_and_orphan_targets_are_refused_naming_the_range() -> None:
    model = load_aircraft("navion")
    result = trim_straight_level(model)
    law = FlightloopLaw(model, result, 0.02, Runway())
    state = state_message(model, result.state, result.controls, 0, 20_000_000)
    law.request(AutopilotRequest(engage=("cas_hold",)), state)
    with pytest.raises(AutopilotError, match=r"cas_mps = 200.0 is out of range: allowed \d+(\.\d+)? to \d+"):
        law.request(AutopilotRequest(targets={"cas_mps": 200.0}), state)
    with pytest.raises(AutopilotError, match=r"bank_limit_rad = 1\.0 is out of range"):
        law.request(AutopilotRequest(engage=("heading_hold",), targets={"bank_limit_rad": 1.0}), state)
    assert law.engaged() == ("cas_hold",)  # all or nothing: the heading mode was not engaged
    with pytest.raises(AutopilotError, match="needs mode 'altitude_hold'"):
        law.request(AutopilotRequest(targets={"altitude_m": 1200.0}), state)
    with pytest.raises(AutopilotError, match="unknown target 'speed'"):
        law.request(AutopilotRequest(targets={"speed": 1.0}), state)
    with pytest.raises(AutopilotError, match="cannot be engaged together"):
        law.request(AutopilotRequest(engage=("pitch_hold", "altitude_hold")), state)
    law.request(AutopilotRequest(engage=("altitude_acquire",)), state)  # a phase name engages its mode
    assert "altitude_acquire" in law.engaged()
    law.update(state, result.controls)
    assert "altitude_hold" in law.engaged()  # at the present altitude: captured at the first tick
    assert law.notices == [f"altitude {state.h_msl_m:.1f} m captured +0.0 m from it"]
    law.request(AutopilotRequest(disengage=("all",)), state)
    assert law.engaged() == ()
    assert law.update(state, result.controls) == result.controls  # nothing engaged: the pilot flies


def _approach(
    aircraft: str, runway: Runway, engage: tuple[str, ...], targets: dict[str, float], end_s: float
):
    """Fly the law with ``engage`` (and ``targets``) from the trim; sample (t, engaged, along, across m,
    height above the glide slope m) every 10 ticks."""
    model = load_aircraft(aircraft)
    result = trim_straight_level(model)
    dt = 1.0 / RATE_HZ[aircraft]
    law = FlightloopLaw(model, result, dt, runway)
    rows = []

    def event(tick, state, law) -> None:
        if tick == 0:
            law.request(AutopilotRequest(engage=engage, targets=targets), state)
        if tick % 10 == 0:
            along, across = runway.along_across_m(state.position_ned_m)
            height = runway.threshold_ned_m[2] - state.position_ned_m[2]
            rows.append(
                (
                    tick * dt,
                    law.engaged(),
                    along,
                    across,
                    height - runway.glide_slope_height_m(state.position_ned_m),
                )
            )

    fly(model, result.state, law, result.controls, dt, end_s, event)
    return rows, law.notices


@pytest.mark.parametrize("aircraft", ["navion", "c172"])
def test_ils_approach_captures_and_tracks_localiser_and_glide_slope(aircraft: str) -> None:
    """300 m right of the centre line, 30 m below the glide slope, 6 km out: both arm, capture, track."""
    model = load_aircraft(aircraft)
    h0 = model.trim_altitude_m
    aim_m = 330.0 / math.tan(math.radians(3.0))  # the glide slope 330 m above the threshold here
    runway = Runway(threshold_ned_m=(aim_m - 300.0, -300.0, -(h0 - 300.0)), heading_rad=0.0)
    rows, notices = _approach(aircraft, runway, ("localiser", "glide_slope", "cas_hold"), {}, 90.0)
    assert {"localiser_armed", "glide_slope_armed", "heading_hold", "altitude_acquire"} <= set(rows[0][1])
    assert any(n.startswith("glide slope captured") for n in notices)
    assert any(n.startswith("localiser captured") for n in notices)
    t = np.array([r[0] for r in rows])
    across = np.array([r[3] for r in rows])
    above = np.array([r[4] for r in rows])
    assert "glide_slope" in rows[-1][1] and "localiser" in rows[-1][1]
    assert np.abs(above[t > 30.0]).max() < 2.0
    assert across[0] == pytest.approx(300.0)
    assert across.min() > -15.0  # overshoot of a 300 m intercept from the right
    assert np.abs(across[t > 60.0]).max() < 5.0


@pytest.mark.parametrize("aircraft", ["c172", "f16"])
def test_course_capture_from_a_lateral_offset(aircraft: str) -> None:
    """A course line north, 300 m to the right: intercept within 30 deg, then track."""
    line = Runway(threshold_ned_m=(0.0, 300.0, 0.0), heading_rad=0.0)
    targets = {"course_rad": 0.0, "course_north_m": 0.0, "course_east_m": 300.0}
    rows, _ = _approach(aircraft, line, ("course", "altitude_hold"), targets, 120.0)
    t = np.array([r[0] for r in rows])
    across = np.array([r[3] for r in rows])
    assert across[0] == pytest.approx(-300.0)
    assert (
        across.max() < 30.0
    )  # the F-16 at 172 m/s overshoots 13 m (its integral's slow tail), the C172 none
    assert np.abs(across[t > 100.0]).max() < 10.0


def _log_decrement_damping(signal_: np.ndarray) -> float:
    """Damping ratio from the first and third peaks of |signal| (one full period apart)."""
    peaks, _ = find_peaks(np.abs(signal_))
    delta = math.log(abs(signal_[peaks[0]]) / abs(signal_[peaks[2]]))
    return delta / math.sqrt(4.0 * math.pi**2 + delta * delta)


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_yaw_damper_damps_the_dutch_roll_of_the_nonlinear_airframe(aircraft: str) -> None:
    """3 m/s of sideslip velocity, hands off, with and without the yaw damper (designed for the linear
    Dutch roll ζ = 0.4): the log decrement of β on the nonlinear airframe (measured 0.21 → 0.37 Navion,
    0.21 → 0.38 C172, 0.12 → 0.33 F-16; below 0.4 as β carries the roll and spiral modes too)."""
    model = load_aircraft(aircraft)
    result = trim_straight_level(model)
    law = FlightloopLaw(model, result, 0.01, Runway())
    x = list(result.state)
    x[4] += 3.0
    damping = []
    for engage in ((), ("yaw_damper",)):

        def event(tick, state, law, engage=engage) -> None:
            if tick == 0 and engage:
                law.request(AutopilotRequest(engage=engage), state)

        flight = fly(model, tuple(x), law, result.controls, 0.01, 10.0, event)
        beta = flight.air_rad[:, 1]
        damping.append(_log_decrement_damping(beta - beta[-1]))
    assert damping[1] > damping[0] + 0.12
    assert damping[1] > 0.3
