"""The F-16's own SAS and autopilot (F16_control.dml / F16_gnc.dml) as the f16_daveml law, flown on the
nonlinear F-16 at 100 Hz (plain loop: State → law → airframe.step): trim hold, the four verification
manoeuvres, the signs of every output, pilot pass-through, the navigator, and refused requests.

The 3-minute holds and the full-length manoeuvres are in bench/bench_f16_reference.py; here the hold is
30 s after a disturbance and the manoeuvres run until they have settled (the figures are the same)."""

from __future__ import annotations

import dataclasses
import math

import pytest
import zenoh

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.autopilot import simulate
from simulator.autopilot.f16_checks import MANOEUVRES, Manoeuvre, fly, step_figures, verification_trim
from simulator.autopilot.f16_reference import (
    CIRCLE_RADIUS_M,
    NAME,
    F16DaveMLLaw,
    make_f16_daveml,
    navigator_position_deg,
)
from simulator.autopilot.law import AutopilotError
from simulator.daveml import load_daveml
from simulator.gear import rest_deflections
from simulator.messages import AutopilotRequest, AutopilotStatus, Controls, State
from simulator.rigid_body import euler_to_quat
from simulator.runway import Runway
from simulator.sim_node import SimConfig, SimNode, state_message
from simulator.turbulence import KT_MPS
from tests.helpers import fly_and_collect

F16 = load_aircraft("f16")
MODEL = load_aircraft("f16_checkcase")
TRIM = verification_trim(MODEL)
DT_S = 0.01
DT_NS = 10_000_000
FT = 0.3048


def new_law() -> F16DaveMLLaw:
    return make_f16_daveml(MODEL, TRIM, DT_S, Runway())


def message(x: tuple[float, ...] = TRIM.state, controls: Controls = TRIM.controls) -> State:
    return state_message(MODEL, x, controls, 0, DT_NS)


def keas(state: State) -> float:
    return state.eas_mps / KT_MPS


# ------------------------------------------------------------------------------------------------
# the airframe it flies, and what it refuses
# ------------------------------------------------------------------------------------------------


def test_trim_is_the_files_design_point() -> None:
    """Our trim at 10,013 ft, Mach 0.525 against the file's design values (designAngleOfAttack
    2.65381°, designEquivalentAirspeed 287.809 kt, longStkTrim 0.129638, throttleTrim 0.139019).
    Tolerances as in test_f16.py: the file's trim used Jackson's atmosphere and gravity, ours the 1976
    atmosphere and g0 (measured α 2.6553°, 287.94 KEAS, stick 0.12967, throttle 0.13899)."""
    alpha_deg, theta_deg, keas_design = new_law().design_point
    assert alpha_deg == pytest.approx(2.653813535191715, abs=0.01)
    assert theta_deg == pytest.approx(alpha_deg)  # level
    assert keas_design == pytest.approx(287.8088596053291, abs=0.2)
    assert -math.degrees(TRIM.controls.elevator_rad) / 25.0 == pytest.approx(0.1296382327486013, abs=5e-4)
    assert TRIM.controls.throttle == pytest.approx(0.1390191130965607, abs=2e-4)


def test_refuses_other_aircraft_slow_surfaces_and_slow_loops() -> None:
    with pytest.raises(AutopilotError, match=r"flies only the F-16.*'navion' is not"):
        make_f16_daveml(load_aircraft("navion"), TRIM, DT_S, Runway())
    with pytest.raises(AutopilotError, match=r"elevator actuator \(time constant 0.0495.*'f16_checkcase'"):
        make_f16_daveml(F16, TRIM, DT_S, Runway())  # Stevens & Lewis' actuators
    rate_limited = dataclasses.replace(MODEL, aileron=dataclasses.replace(MODEL.aileron, rate_max_radps=10.0))
    with pytest.raises(AutopilotError, match=r"aileron actuator \(time constant 0.005 s, rate limit 572.9"):
        make_f16_daveml(rate_limited, TRIM, DT_S, Runway())
    with pytest.raises(AutopilotError, match=r"loop step in \(0, 0.01\] s .* got 0.02"):
        make_f16_daveml(MODEL, TRIM, 0.02, Runway())


def test_the_files_gains_destabilise_the_stevens_lewis_actuators() -> None:
    """Why the law flies the check-case F-16: SAS alone, a 0.01 rad/s roll-rate kick. With surfaces that
    follow the commands it dies out; with f16.toml's actuators (20.2 rad/s, rate limited) it grows."""
    peaks = {}
    for label, model in (("checkcase", MODEL), ("stevens_lewis", F16)):
        law = new_law()  # built on the check-case F-16, flown here on either airframe
        law.request(AutopilotRequest(engage=("sas",)), message())
        x = (
            *TRIM.state[:10],
            0.01,
            *TRIM.state[11:],
            *rest_deflections(model.gear),
        )  # the check case has none
        controls, peak = TRIM.controls, 0.0
        for tick in range(500):
            state = state_message(model, x, controls, tick, DT_NS)
            controls = law.update(state, TRIM.controls)
            x = airframe.step(model, x, controls, DT_S)
            if tick >= 300:
                peak = max(peak, abs(x[10]))
        peaks[label] = peak
    assert peaks["checkcase"] < 1e-5
    assert peaks["stevens_lewis"] > 0.3


# ------------------------------------------------------------------------------------------------
# signs and pass-through
# ------------------------------------------------------------------------------------------------


def perturbed(field: str, delta: float) -> tuple[float, ...]:
    """The trim state with one quantity changed (angles rad, rates rad/s, speeds m/s, height m)."""
    x = list(TRIM.state)
    if field in ("p", "q", "r"):
        x[10 + "pqr".index(field)] += delta
    elif field == "u":
        x[3] += delta
    elif field == "v":
        x[4] += delta
    elif field == "h":
        x[2] -= delta
    else:  # Euler angle: rotate the attitude, keep the body velocity (so α, β are unchanged)
        phi, theta, psi = 0.0, TRIM.theta_rad, 0.0
        phi, theta, psi = (phi + delta, theta, psi) if field == "phi" else (phi, theta + delta, psi)
        x[6:10] = euler_to_quat(phi, theta, psi)
    return tuple(x)


# (mode, perturbation, delta, output that must move, its sign, the state rate it drives (None: the body
# x force, for the throttle), that rate's sign)
SIGNS = [
    ("sas", "q", 0.01, "elevator_rad", +1, 11, -1),  # pitching up: trailing edge down, pitch down
    ("sas", "theta", 0.01, "elevator_rad", +1, 11, -1),
    ("sas", "u", 1.0, "elevator_rad", -1, 11, +1),  # fast: nose up (and throttle back, below)
    ("sas", "u", 1.0, "throttle", -1, None, -1),
    ("sas", "p", 0.01, "aileron_rad", +1, 10, -1),  # rolling right: left-roll aileron
    ("sas", "phi", 0.01, "aileron_rad", +1, 10, -1),
    ("sas", "r", 0.01, "rudder_rad", +1, 12, -1),  # yawing right: trailing edge left, yaw left
    ("sas", "v", 1.0, "rudder_rad", -1, 12, +1),  # wind from the right: yaw right into it
    ("autopilot", "h", 0.3, "elevator_rad", +1, 11, -1),  # above the commanded altitude: nose down
    ("autopilot", "u", 1.0, "throttle", -1, None, -1),  # faster than commanded: throttle back
]


@pytest.mark.parametrize(("mode", "field", "delta", "output", "sign", "rate_index", "rate_sign"), SIGNS)
def test_output_signs(
    mode: str, field: str, delta: float, output: str, sign: int, rate_index: int | None, rate_sign: int
) -> None:
    """Each output moves the right way for a small perturbation, and applied to the airframe (surfaces
    and power state at the new commands) it drives the perturbed motion back."""
    law = new_law()
    law.request(AutopilotRequest(engage=(mode,)), message())
    at_trim = law.update(message(), TRIM.controls)
    for name in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle"):
        assert getattr(at_trim, name) == pytest.approx(getattr(TRIM.controls, name), abs=1e-12)
    commanded = law.update(message(perturbed(field, delta)), TRIM.controls)
    change = getattr(commanded, output) - getattr(at_trim, output)
    assert sign * change > 1e-5
    x = list(TRIM.state)
    if rate_index is None:
        x[16] += 100.0 * change  # the engine's power state at the new power lever angle
        rate = MODEL.forces(tuple(x), 0.0, 0.0, 0.0, 0.0)[0] - MODEL.forces(TRIM.state, 0.0, 0.0, 0.0, 0.0)[0]
    else:
        x[13 + ("elevator_rad", "aileron_rad", "rudder_rad").index(output)] += change
        rate = airframe.derivatives(MODEL, tuple(x), TRIM.controls)[rate_index]
        rate -= airframe.derivatives(MODEL, TRIM.state, TRIM.controls)[rate_index]
    assert rate_sign * rate > 0.0


def test_heading_error_rolls_towards_the_heading() -> None:
    law = new_law()
    law.request(
        AutopilotRequest(engage=("autopilot",), targets={"heading_rad": math.radians(10.0)}), message()
    )
    assert law.update(message(), TRIM.controls).aileron_rad < -0.01  # right roll (aileron + rolls left)
    law.request(AutopilotRequest(targets={"heading_rad": math.radians(-10.0)}), message())
    assert law.update(message(), TRIM.controls).aileron_rad > 0.01


@pytest.mark.parametrize(
    "pilot",
    [
        TRIM.controls,
        Controls(elevator_rad=-0.2, aileron_rad=0.1, rudder_rad=-0.2, throttle=0.05),  # throttle below trim
        Controls(elevator_rad=0.43, aileron_rad=-0.3, rudder_rad=0.5, throttle=1.0),
    ],
)
def test_pilot_passes_through_with_nothing_engaged(pilot: Controls) -> None:
    """The inverse mixer (stick, lateral stick, pedal with the aileron-rudder interconnect undone) and
    the file's forward mixer give back the pilot's controls."""
    out = new_law().update(message(), pilot)
    for name in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle"):
        assert getattr(out, name) == pytest.approx(getattr(pilot, name), abs=1e-12)


def test_pilot_adds_to_the_sas_and_is_ignored_by_the_autopilot() -> None:
    law = new_law()
    law.request(AutopilotRequest(engage=("sas",)), message())
    pilot = Controls(
        elevator_rad=TRIM.controls.elevator_rad - 0.05, aileron_rad=0.02, rudder_rad=-0.03, throttle=0.5
    )
    out = law.update(message(), pilot)  # at the trim the LQR adds nothing
    assert out.elevator_rad == pytest.approx(pilot.elevator_rad, abs=1e-12)
    assert out.aileron_rad == pytest.approx(pilot.aileron_rad, abs=1e-12)
    assert out.rudder_rad == pytest.approx(pilot.rudder_rad, abs=1e-12)
    assert out.throttle == pytest.approx(pilot.throttle, abs=1e-12)
    law.request(AutopilotRequest(engage=("autopilot",)), message())
    assert law.update(message(), pilot) == law.update(message(), TRIM.controls)


# ------------------------------------------------------------------------------------------------
# flying: hold, manoeuvres, circle
# ------------------------------------------------------------------------------------------------


def test_autopilot_recovers_and_holds_the_trim_after_a_disturbance() -> None:
    """Engaged at the trim, then a kick (p 0.05, q 0.02, r 0.02 rad/s, +3 m/s u, +2 m/s v: 5 KEAS,
    0.7° of sideslip). With the autopilot the F-16 is back at the engaged altitude, speed and heading
    within 30 s (measured at 30 s: < 0.001 ft, < 1e-4 kt, < 1e-4°; the bounds are 10x the errors 20 s
    in). With the SAS alone it keeps the altitude and heading the kick gave it (+4.0 ft, +0.66°);
    the unaugmented F-16 flies off on its phugoid (measured +244 ft at 30 s)."""
    x0 = list(TRIM.state)
    x0[10] += 0.05
    x0[11] += 0.02
    x0[12] += 0.02
    x0[3] += 3.0
    x0[4] += 2.0
    start = message()
    final = {}
    for modes in (("autopilot",), ("sas",), ()):
        law = new_law()
        law.request(AutopilotRequest(engage=modes), start)
        flight = simulate.fly(MODEL, tuple(x0), law, TRIM.controls, DT_S, 30.0)
        final[modes] = (flight.h_m[-1] - start.h_msl_m) / FT, math.degrees(flight.euler_rad[-1, 2])
        if modes == ("autopilot",):
            assert abs(flight.tas_mps[-1] - start.tas_mps) < 0.01 * KT_MPS
            assert abs(flight.euler_rad[-1, 0]) < math.radians(0.003)
            assert max(abs(flight.h_m - start.h_msl_m)) < 1.0  # m; measured peak 0.77 m (2.5 ft)
    assert abs(final[("autopilot",)][0]) < 0.02 and abs(final[("autopilot",)][1]) < 0.003
    assert final[("sas",)][0] == pytest.approx(4.0, abs=0.5)
    assert final[("sas",)][1] == pytest.approx(0.66, abs=0.05)
    assert final[()][0] > 100.0


SHORT = {
    "altitude +100 ft": 25.0,
    "airspeed -5 KEAS": 25.0,
    "heading +15 deg": 35.0,
    "lateral offset 2000 ft": 60.0,
}
"""Test durations, s: each manoeuvre has settled by then (the bench flies them longer)."""
LIMITS = {
    # overshoot, settling time s, |final error| (signal units). Measured: altitude 8.40 ft, 9.8 s,
    # 0.0003 ft; airspeed 1.24 kt, 9.8 s, 0.007 kt; heading 0°, 12.0 s, 1e-6°; offset 0 ft, 32.7 s,
    # 11 ft at 60 s (0.004 ft at 100 s: the bench). The bounds where it gives them (altitude:
    # overshoot < 10 ft, settled within 30 s; heading: overshoot < 1°); elsewhere the measured value
    # with a margin of about a quarter, and the offset's final error within its settling band.
    "altitude +100 ft": (10.0, 30.0, 1.0),
    "airspeed -5 KEAS": (1.5, 12.5, 0.05),
    "heading +15 deg": (1.0, 15.0, 0.05),
    "lateral offset 2000 ft": (40.0, 41.0, 40.0),
}


@pytest.mark.parametrize("manoeuvre", MANOEUVRES, ids=lambda m: m.name)
def test_verification_manoeuvre(manoeuvre: Manoeuvre) -> None:
    short = dataclasses.replace(manoeuvre, duration_s=SHORT[manoeuvre.name])
    history = fly(new_law(), MODEL, TRIM, DT_S, short.duration_s, [(short.t_command_s, short)])
    figures = step_figures(history, short)
    overshoot, settling, final = LIMITS[manoeuvre.name]
    assert figures.overshoot < overshoot
    assert figures.settling_time_s < settling
    assert abs(figures.final_error) < final
    assert figures.max_bank_deg < 40.0  # the file's bank command is limited to 30°; measured 37.4° peak


def test_gnc_navigator_sees_the_circle_where_we_put_it() -> None:
    """F16_gnc.dml evaluated at our navigator position: the lateral offset is the distance from the
    circle (+ outside, right of a counter-clockwise track) and the base course the circle's
    counter-clockwise tangent, everywhere around it (0.01 ft, 0.01°: the file's 3.14159265)."""
    gnc = load_daveml("F16_gnc.dml")
    for bearing_deg in (0.0, 50.0, 135.0, 180.0, 260.0, 359.0):
        for distance_m in (CIRCLE_RADIUS_M - 500.0, CIRCLE_RADIUS_M, CIRCLE_RADIUS_M + 2000.0):
            b = math.radians(bearing_deg)
            lat, lon = navigator_position_deg(distance_m * math.cos(b), distance_m * math.sin(b))
            values = gnc.evaluate({"circlePoleSW": 0.0, "ownshipN_deg": lat, "ownshipE_deg": lon})
            assert values["latOffset"] == pytest.approx((distance_m - CIRCLE_RADIUS_M) / FT, abs=0.01)
            tangent = (bearing_deg - 90.0 + 180.0) % 360.0 - 180.0
            assert (values["baseChiCmd"] - tangent + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=0.01)


def test_circle_mode_flies_the_navigators_circle() -> None:
    """Engaged on the circle (centre 3 nmi to the left), the F-16 turns left at the circle's rate V/R
    (measured bank 28.3°, rate 1.74 °/s) and stays outside it by the proportional law's standing offset
    (measured 433 ft from 60 s on; bounded here by 700 ft over 20-40 s)."""
    law = new_law()
    law.request(AutopilotRequest(engage=("circle",)), message())
    assert law.engaged() == ("sas", "autopilot", "circle")
    centre = law.targets()["circle_north_m"], law.targets()["circle_east_m"]
    x, controls = TRIM.state, TRIM.controls
    headings, errors = [], []
    for tick in range(4000):
        state = state_message(MODEL, x, controls, tick, DT_NS)
        controls = law.update(state, TRIM.controls)
        x = airframe.step(MODEL, x, controls, DT_S)
        if tick >= 2000:
            north, east = state.position_ned_m[0] - centre[0], state.position_ned_m[1] - centre[1]
            errors.append(math.hypot(north, east) - CIRCLE_RADIUS_M)
            headings.append(state.euler_rad[2])
    assert max(abs(e) for e in errors) < 700.0 * FT
    rate = (headings[-1] - headings[0]) / (len(headings) * DT_S)
    assert rate == pytest.approx(-message().tas_mps / CIRCLE_RADIUS_M, rel=0.1)


# ------------------------------------------------------------------------------------------------
# requests
# ------------------------------------------------------------------------------------------------


def test_engaging_holds_the_present_values() -> None:
    law = new_law()
    assert law.name == NAME and set(law.modes()) == {"sas", "autopilot", "course", "circle"}
    assert law.engaged() == () and law.targets() == {}
    start = message()
    law.request(AutopilotRequest(engage=("autopilot",)), start)
    assert law.engaged() == ("sas", "autopilot")
    assert law.targets() == pytest.approx(
        {"altitude_m": start.h_msl_m, "eas_mps": keas(start) * KT_MPS, "heading_rad": 0.0}
    )
    law.request(AutopilotRequest(engage=("course",)), start)
    assert law.engaged() == ("sas", "autopilot", "course")
    assert "heading_rad" not in law.targets()
    assert law.targets()["course_rad"] == pytest.approx(0.0)
    law.request(AutopilotRequest(disengage=("course",)), start)
    assert law.engaged() == ("sas", "autopilot") and law.targets()["heading_rad"] == pytest.approx(0.0)
    law.request(AutopilotRequest(disengage=("autopilot",)), start)  # as a pilot override does
    assert law.engaged() == ("sas",) and law.targets() == {}  # the SAS the autopilot engaged stays
    assert law.axes["pitch"] == law.axes["roll"] == law.axes["yaw"] == ("autopilot", "course", "circle")
    law.disengage_all("pilot override")
    assert law.engaged() == ()


@pytest.mark.parametrize(
    ("request_", "match"),
    [
        (
            AutopilotRequest(engage=("altitude_hold",)),
            "unknown mode 'altitude_hold'; .* offers sas, autopilot",
        ),
        (AutopilotRequest(disengage=("yaw",)), "unknown mode 'yaw'"),
        (AutopilotRequest(engage=("autopilot",), targets={"mach": 0.5}), "unknown target 'mach'"),
        (AutopilotRequest(targets={"altitude_m": 3000.0}), "'altitude_m' needs the autopilot mode engaged"),
        (AutopilotRequest(engage=("autopilot",), targets={"altitude_m": 20_000.0}), r"outside 500\.\.9000 m"),
        (AutopilotRequest(engage=("autopilot",), targets={"eas_mps": math.nan}), r"eas_mps = nan is outside"),
        (AutopilotRequest(engage=("autopilot",), targets={"eas_mps": 50.0}), r"outside 120\.\.200 m/s"),
        (AutopilotRequest(engage=("course",), targets={"heading_rad": 0.1}), "needs the autopilot without"),
        (AutopilotRequest(engage=("course", "circle")), "engage one of them"),
        (AutopilotRequest(engage=("autopilot",), targets={"circle_east_m": 0.0}), "needs the circle mode"),
    ],
)
def test_malformed_requests_are_refused_whole(request_: AutopilotRequest, match: str) -> None:
    law = new_law()
    law.request(AutopilotRequest(engage=("sas",)), message())
    with pytest.raises(AutopilotError, match=match):
        law.request(request_, message())
    assert law.engaged() == ("sas",) and law.targets() == {}  # nothing of it applied


def test_the_autopilot_keeps_its_sas() -> None:
    law = new_law()
    law.request(AutopilotRequest(engage=("autopilot",)), message())
    with pytest.raises(AutopilotError, match="the autopilot needs the SAS"):
        law.request(AutopilotRequest(disengage=("sas",)), message())
    assert law.engaged() == ("sas", "autopilot")
    law.request(AutopilotRequest(disengage=("all",)), message())
    assert law.engaged() == ()


# ------------------------------------------------------------------------------------------------
# through the sim node, on a real Zenoh bus
# ------------------------------------------------------------------------------------------------


def test_the_sim_flies_it_from_its_registry(session: zenoh.Session) -> None:
    """A fast run of f16_checkcase at 100 Hz with the law from the stage's registry: the autopilot
    engaged at the start, +100 ft at 5 s; 20 s in, the State is within 1 ft of it (measured 0.4 ft)
    and the status names the law. The Stevens & Lewis F-16 is refused when the law is built."""
    run = "f16-reference"
    h0 = TRIM.state[2] * -1.0
    config = SimConfig(
        run=run, aircraft="f16_checkcase", rate_hz=100.0, mode="fast", duration_s=20.0,
        altitude_m=h0, tas_mps=message().tas_mps, autopilot_law=NAME,
        autopilot=(AutopilotRequest(engage=("autopilot",)),),
        autopilot_schedule=((5.0, AutopilotRequest(targets={"altitude_m": h0 + 100.0 * FT})),),
    )  # fmt: skip
    _summary, got = fly_and_collect(session, config, {"state": State, "autopilot": AutopilotStatus})
    states, statuses = got["state"], got["autopilot"]
    assert abs(states[-1].h_msl_m - (h0 + 100.0 * FT)) < 1.0 * FT
    assert statuses and all(s.law == NAME for s in statuses)
    assert ("sas", "autopilot") == statuses[-1].engaged
    with pytest.raises(AutopilotError, match="too slow for the file's gains"):
        SimNode(dataclasses.replace(config, aircraft="f16", run="f16-refused"), session)
