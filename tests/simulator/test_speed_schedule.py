"""The synthetic pilot's gain adapted to the airspeed (simulator/speed_schedule.py): the schedule's trims,
its interpolation, and the crossover it keeps, linear and flown (identified in the loop)."""

from __future__ import annotations

import dataclasses
import math
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import zenoh

from pilot_models import forcing, identification
from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.flight import Flight
from simulator.pilot_script import PilotTask
from simulator.rigid_body import G0_MPS2
from simulator.sim_node import SimConfig, controls_from_pilot, state_message
from simulator.speed_schedule import (
    ADAPTATION_TIME_S,
    SPEED_FACTORS,
    PhaseCorrector,
    schedule_trims,
    speed_schedule,
)
from simulator.synthetic_pilot import (
    LOOP_GRID_RAD_S,
    OUTER_LOOP_SEPARATION,
    SyntheticPilot,
    attitude_element,
    attitude_open_loop,
    element_response_at,
    inner_crossover,
    linearised_motion,
    pilot_model,
)
from simulator.trim import FlightCondition, TrimError, trim
from tests.simulator.test_synthetic_pilot import IDENTIFICATION_RATE_HZ, fly_script

AXES = {"stick_roll": 0, "stick_pitch": 1}


def _design(aircraft: str, axis: str):
    """The run's flight, the crossover pilot designed at its trim, the element it was designed on, that
    loop's crossover (rad/s) and ``speed_schedule`` at that crossover, to be called with the factors."""
    flight = Flight(SimConfig(aircraft=aircraft, rate_hz=100, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, axis, AXES[axis], flight.dt_s)
    element = attitude_element(linear, axis)
    pilot = pilot_model("crossover", element, 0.0)
    design_wc = inner_crossover(pilot, element)
    response_at = partial(
        element_response_at, flight.model, flight.trim, controls_for, axis, AXES[axis], flight.dt_s
    )
    return (
        flight,
        pilot,
        element,
        design_wc,
        partial(speed_schedule, flight.model, flight.trim, response_at, design_wc),
    )


def test_speeds_the_engine_cannot_hold_level_are_trimmed_in_a_descent() -> None:
    """The Navion's schedule spans 0.7-1.6 times its trim's 53.6 m/s: level up to 1.25, and at 1.4 and 1.6
    (75 and 86 m/s, beyond its full-throttle level speed of about 72) in a 3° descent, the throttle
    within its travel; in ascending dynamic pressure, the run's trim among them."""
    flight = Flight(SimConfig(aircraft="navion", rate_hz=100, mode="fast"))
    trims = schedule_trims(flight.model, flight.trim)
    speeds = [math.hypot(*t.state[3:6]) for t in trims]
    assert speeds == pytest.approx([f * 53.6 for f in SPEED_FACTORS], rel=1e-3)
    assert flight.trim in trims
    gammas = [t.condition.gamma_rad for t in trims]
    assert gammas[:6] == [0.0] * 6
    assert gammas[6:] == pytest.approx([math.radians(-3.0)] * 2)
    assert all(0.0 <= t.controls.throttle <= 1.0 for t in trims)
    with pytest.raises(TrimError, match="throttle would exceed 1"):  # why the descent
        trim(flight.model, FlightCondition(1000.0, speeds[6]))


@pytest.mark.parametrize(("aircraft", "axis"), [("navion", "stick_roll"), ("f16", "stick_pitch")])
def test_between_its_trims_the_schedule_keeps_the_design_crossover_and_margin(
    aircraft: str, axis: str
) -> None:
    """At 1.17 times the trim's speed, between the schedule's trims at 1.1 and 1.25, the crossover pilot
    designed at the trim closes a loop on the element linearised there: with its stick through the
    schedule's lead or lag and scaled by its gain, within 2 % of the design's crossover and 1° of its
    phase margin; at its trim's gain, 15 % (Navion's bank) and 22 % (F-16's pitch) above it (measured:
    design 4.00 rad/s and 28.1°, adapted 3.99 rad/s and 28.3°, 3.99 and 28.2°, fixed 4.59 and 22.8°,
    4.88 and 19.5°)."""
    flight, pilot, trim_element, design_wc, schedule_over = _design(aircraft, axis)
    schedule = schedule_over()
    condition = flight.trim.condition
    faster = trim(flight.model, dataclasses.replace(condition, tas_mps=1.17 * condition.tas_mps))
    there = partial(controls_from_pilot, flight.model, faster.controls)
    element = attitude_element(
        linearised_motion(flight.model, faster, there, axis, AXES[axis], flight.dt_s), axis
    )
    loop = attitude_open_loop(pilot, element)
    qbar = airframe.outputs(flight.model, faster.state, faster.controls).qbar_pa
    lead = PhaseCorrector.frequency_response(schedule.phase_correction_rad(qbar), design_wc, LOOP_GRID_RAD_S)
    design, adapted, fixed = (
        identification.crossover(identification.FrequencyResponse(LOOP_GRID_RAD_S, loop_there))
        for loop_there in (
            attitude_open_loop(pilot, trim_element),
            schedule.stick_scale(qbar) * lead * loop,
            loop,
        )
    )
    for name, f in {"design": design, "adapted": adapted, "fixed": fixed}.items():
        print(f"{aircraft} {axis} {name}: ωc {f.omega_c_rad_s:.2f} rad/s, PM {f.phase_margin_deg:.1f}°")
    assert adapted.omega_c_rad_s == pytest.approx(design_wc, rel=0.02)
    assert adapted.phase_margin_deg == pytest.approx(design.phase_margin_deg, abs=1.0)
    assert fixed.omega_c_rad_s > 1.08 * design_wc


def test_the_schedule_is_one_at_the_trim_and_held_beyond_its_ends() -> None:
    _, _, _, _, schedule_over = _design("navion", "stick_roll")
    schedule = schedule_over()
    assert schedule.stick_scale(schedule.trim_qbar_pa) == pytest.approx(1.0, rel=1e-12)
    low, high = (math.exp(x) for x in (schedule.log_qbar[0], schedule.log_qbar[-1]))
    assert schedule.stick_scale(0.0) == schedule.stick_scale(low) > 1.0
    assert schedule.stick_scale(10 * high) == schedule.stick_scale(high) < 1.0
    for qbar in np.geomspace(low, high, 17):  # piecewise linear in log q̄ between the trims
        expected = np.interp(math.log(qbar), schedule.log_qbar, schedule.gain_ratio)
        assert 1.0 / schedule.stick_scale(qbar) == pytest.approx(expected, rel=1e-12)
    fixed = schedule_over((1.0,))
    assert {fixed.stick_scale(q) for q in (0.0, low, schedule.trim_qbar_pa, high)} == {1.0}


FLOWN_TASKS = {
    "stick_roll": ('task = "bank-hold"\nhold_altitude = true', "aileron"),
    "stick_pitch": ('task = "pitch-hold"', "elevator"),
}
"""The task flown on each stick axis and the surface the axis moves."""


@pytest.mark.parametrize(
    ("model", "aircraft", "axis", "cas_mps"),
    [
        ("crossover", "navion", "stick_roll", 63.0),
        ("ocm", "navion", "stick_roll", 63.0),
        ("multimodal", "navion", "stick_roll", 63.0),
        ("crossover", "f16", "stick_roll", 120.0),
        ("ocm", "f16", "stick_roll", 170.0),
        ("multimodal", "c172", "stick_roll", 56.0),
        ("crossover", "f16", "stick_pitch", 120.0),
        ("ocm", "f16", "stick_pitch", 120.0),
        ("multimodal", "f16", "stick_pitch", 170.0),
    ],
)
def test_flown_away_from_its_trim_speed_the_pilot_keeps_its_crossover_and_margin(
    tmp_path: Path, session: zenoh.Session, model: str, aircraft: str, axis: str, cas_mps: float
) -> None:
    """The pilot ``model`` holds the bank (and the altitude) or the pitch attitude while the autothrottle
    takes the aircraft to ``cas_mps`` (Navion 66 m/s TAS, 1.23 times its trim's; F-16 139 m/s, 0.80
    times, or 196 m/s, 1.14 times; C172 1.18 times), then a sum-of-sines disturbance on that axis's stick
    (0.03 std) is flown from 50 s: the attitude loop identified over one measurement time after a 5 s
    run-in, its crossover the one nearest the trim's (the pitch loops pass 1 below it too). Adapted to the
    speed (gain and lead), its crossover stays within 5 % and its phase margin within 3° of those it has
    flown at the trim's speed; at the trim's gain the crossover moves by more than 15 %. Measured, ωc
    (rad/s) at the trim, adapted and fixed (PM at the trim, adapted, fixed), in the order above: 4.00,
    4.00, 4.81 (21.1°, 21.2°, 13.3°); 4.04, 4.04, 5.64 (20.3°, 20.5°, 11.1°); 4.04, 4.03, 5.41 (19.5°,
    19.8°, 0.5°); 4.05, 4.05, 3.15 (21.6°, 21.8°, 42.0°); 2.72, 2.75, 3.52 (18.7°, 18.5°, 6.9°); 4.03,
    4.00, 5.36 (19.6°, 20.2°, −0.2°); pitch 4.05, 4.08, 3.10 (21.9°, 22.3°, 32.5°); 2.78, 2.80, 2.12
    (31.5°, 33.6°, 30.2°); 4.00, 4.00, 5.11 (21.5°, 21.1°, −3.1°). With the gain alone adapted the
    F-16's pitch at 0.80 times its speed lost 8° (13.6° adapted) and the OCM's 17° (14.5°). Left out
    (:mod:`simulator.speed_schedule` says why): the OCM and the multimodal pilot on the F-16's bank at
    0.80 times its speed and the multimodal pilot at 1.14 times, whose crossovers the schedule does not
    keep; and the C172's pitch, whose gain at crossover moves too little between 1.0 and 1.18 times its
    speed for the test (fixed: 2.79 rad/s against 2.58, 8 %; adapted 2.45)."""
    task, surface = FLOWN_TASKS[axis]
    fd = forcing.disturbance_forcing(seed=1, std=0.03)
    omegas, amplitudes, phases = (
        [float(x) for x in values] for values in (fd.omega_rad_s, fd.amplitudes, fd.phases_rad)
    )

    def open_loop(adapt: bool, cas: float | None) -> identification.FrequencyResponse:
        at_s = 0.0 if cas is None else 50.0
        autothrottle = f'[[autopilot]]\nengage = ["cas_hold"]\ntargets = {{ cas_mps = {cas} }}\n'
        script = (
            f'[[input]]\naxis = "{axis}"\nshape = "sum-of-sines"\namplitude = 1.0\nat_s = {at_s}\n'
            f"duration_s = 100.0\nomegas_rad_s = {omegas}\namplitudes = {amplitudes}\n"
            f"phases_rad = {phases}\n\n"
            f'[pilot]\nmodel = "{model}"\n{task}\n'
            f"adapt_to_speed = {'true' if adapt else 'false'}\n\n{autothrottle if cas else ''}"
        )
        run_in_s = at_s + 5.0
        states = fly_script(
            tmp_path, session, aircraft, script, duration_s=run_in_s + fd.measurement_time_s,
            rate_hz=IDENTIFICATION_RATE_HZ,
        )  # fmt: skip
        window = states[round(run_in_s * IDENTIFICATION_RATE_HZ) :]
        if cas is not None:
            assert window[0].cas_mps == pytest.approx(cas, abs=1.0)
        t = np.array([s.t_ns for s in window]) * 1e-9 - at_s
        angle = np.array([s.euler_rad[AXES[axis]] for s in window])
        deflection = np.array([getattr(s.controls, f"{surface}_rad") for s in window])
        trim_deflection = getattr(states[0].controls, f"{surface}_rad")
        stick = (trim_deflection - deflection) / getattr(load_aircraft(aircraft), f"{surface}_max_rad")
        ident = identification.identify_compensatory(-angle, stick - fd(t), stick, angle, disturbance=fd)
        return ident.open_loop

    loops = {"at the trim": open_loop(True, None), "adapted": open_loop(True, cas_mps)}
    loops["fixed"] = open_loop(False, cas_mps)
    near = identification.crossover(loops["at the trim"]).omega_c_rad_s
    figures = {name: identification.crossover(loop, near) for name, loop in loops.items()}
    for name, f in figures.items():
        print(
            f"{model} {aircraft} {axis} {name}: ωc {f.omega_c_rad_s:.2f} rad/s, PM {f.phase_margin_deg:.1f}°"
        )
    at_trim, adapted, fixed = (figures[name].omega_c_rad_s for name in ("at the trim", "adapted", "fixed"))
    assert adapted == pytest.approx(at_trim, rel=0.05)
    assert abs(fixed / at_trim - 1.0) > 0.15
    margins = [figures[name].phase_margin_deg for name in ("at the trim", "adapted")]
    assert margins[1] == pytest.approx(margins[0], abs=3.0)


@pytest.mark.parametrize("phase_deg", [-20.0, 0.0, 25.0])
def test_the_phase_corrector_steps_its_lead_or_lag_with_unit_gain_at_the_crossover(phase_deg: float) -> None:
    """Driven by a sine at the crossover (4 rad/s, 500 Hz), the stepped corrector's output has the phase
    asked for and unit gain (within 0.01° and 0.01 %), as its continuous
    response has exactly; at 0° it is the identity."""
    omega, dt, phase = 4.0, 0.002, math.radians(phase_deg)
    corrector = PhaseCorrector()
    t = np.arange(round(30.0 / dt)) * dt
    u = np.sin(omega * t)
    y = np.array([corrector.step(x, phase, omega, dt) for x in u])
    late = t >= 10.0  # the low-pass's transient long gone (its time constant under 0.4 s)
    sine, cosine = np.linalg.lstsq(
        np.column_stack([np.sin(omega * t[late]), np.cos(omega * t[late])]), y[late], rcond=None
    )[0]
    response = complex(sine, cosine)  # y = |C| sin(ωt + φ) = |C| (cos φ sin ωt + sin φ cos ωt)
    assert abs(response) == pytest.approx(1.0, rel=1e-4)
    assert math.degrees(np.angle(response)) == pytest.approx(phase_deg, abs=0.01)
    continuous = PhaseCorrector.frequency_response(phase, omega, np.array([omega]))[0]
    assert abs(continuous) == pytest.approx(1.0, rel=1e-12)
    assert np.angle(continuous) == pytest.approx(phase, abs=1e-12)
    if phase_deg == 0.0:
        np.testing.assert_array_equal(y, u)


@pytest.mark.parametrize("adapts", [True, False])
def test_the_outer_loops_gains_follow_the_airspeed(adapts: bool) -> None:
    """A heading-hold pilot fed the State of a level trim at 1.25 times its trim's speed for 30 s (ten
    times ``ADAPTATION_TIME_S``): its heading gain becomes ω_outer·V/g and its altitude gain ω_outer/V at
    that speed (within 0.01 %, what the low-pass leaves after ten time constants), as the multi-loop rule
    asks of a loop that keeps its crossover (ψ/φ ≈ g/(V s), h/θ ≈ V/s); its stick scale the schedule's
    there. At the trim's gain (``adapt_to_speed = false``) both stay the trim's. A reset takes them back."""
    flight = Flight(SimConfig(aircraft="navion", rate_hz=100, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    task = PilotTask(model="crossover", task="heading-hold", target=0.0, at_s=0.0, adapt_to_speed=adapts)
    pilot = SyntheticPilot(task, flight.model, flight.trim, controls_for, flight.dt_s, seed=0)
    trim_speed, omega_outer = pilot.speed_mps, pilot.inner_crossover_rad_s / OUTER_LOOP_SEPARATION
    faster = schedule_trims(flight.model, flight.trim)[SPEED_FACTORS.index(1.25)]
    state = state_message(flight.model, faster.state, faster.controls, 0, flight.dt_ns)
    for tick in range(round(10 * ADAPTATION_TIME_S / flight.dt_s)):
        pilot.stick(tick * flight.dt_s, state)
    speed = state.tas_mps if adapts else trim_speed
    assert pilot.heading_gain == pytest.approx(omega_outer * speed / G0_MPS2, rel=1e-4)
    assert pilot.altitude_gain_rad_per_m == pytest.approx(omega_outer / speed, rel=1e-4)
    qbar = state.qbar_pa if adapts else pilot.speed_schedule.trim_qbar_pa
    assert pilot.adapted_qbar_pa == pytest.approx(qbar, rel=1e-4)
    pilot.reset()
    assert pilot.heading_gain == pytest.approx(omega_outer * trim_speed / G0_MPS2, rel=1e-12)
