"""Synthetic pilots in the loop: a crossover-model pilot flies the sim node (in this process, on a real bus
session; ``fly --pilot`` itself is tested in test_pilot_script) and holds pitch, bank and altitude.

Figures asserted, and why these bounds: after a 5 deg pitch step the crossover model's loop (phase margin
about 90 - ωc·τe·57.3 = 28 deg for K/s, 19 deg for K/s², by its own rules) overshoots and rings, and the
pilot retrims with a 5 s time constant; "holds" is taken as the handling-qualities practice of staying
within ±1 deg of the target (a Cooper-Harper "adequate" tracking band for attitude tasks is of that
order). Settling time is the last time the error leaves that band.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh

from pilot_models import forcing, identification
from simulator import bus, messages
from simulator.aircraft import load_aircraft
from simulator.sim_node import SimConfig, SimNode
from tests.pilot_models.test_identification_and_crossover import RANGES

RATE_HZ = 500
STEP_AT_S = 2.0


def fly_script(
    tmp_path: Path,
    session: zenoh.Session,
    aircraft: str,
    script: str,
    duration_s: float = 30.0,
    rate_hz: float = RATE_HZ,
    **config: object,
) -> list[messages.State]:
    """Fly ``script`` for ``duration_s`` (sim s), fast, in this process; the States a bus subscriber got."""
    path = tmp_path / "script.toml"
    path.write_text(script)
    got: list[messages.State] = []
    subscriber = session.declare_subscriber(
        bus.key("pilot-test", "state"),
        lambda sample: got.append(messages.decode(sample.payload.to_bytes(), messages.State)),
    )
    sim = SimConfig(
        aircraft=aircraft,
        rate_hz=rate_hz,
        mode="fast",
        duration_s=duration_s,
        run="pilot-test",
        pilot=str(path),
        **config,
    )
    node = SimNode(sim, session)
    summary = node.run(threading.Event())
    node.close()
    deadline = time.monotonic() + 10.0
    while len(got) < summary.ticks and time.monotonic() < deadline:
        time.sleep(0.01)
    subscriber.undeclare()
    assert [s.seq for s in got] == list(range(summary.ticks))
    return got


def figures(t_s: np.ndarray, error: np.ndarray, band: float) -> tuple[float, float, float]:
    """Settling time after the step (s), mean and RMS error over 15-30 s."""
    outside = np.flatnonzero(np.abs(error) > band)
    settling = t_s[outside[-1]] - STEP_AT_S if len(outside) else 0.0
    late = t_s >= 15.0
    return float(settling), float(np.mean(error[late])), float(np.sqrt(np.mean(error[late] ** 2)))


def pitch_hold(wings_level: bool) -> str:
    return (
        f'[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\ntarget_deg = 5.0\nat_s = {STEP_AT_S}\n'
        f"wings_level = {str(wings_level).lower()}\n"
    )


@pytest.mark.parametrize(("aircraft", "max_mean_error_deg"), [("navion", 0.5), ("f16", 0.5), ("c172", 0.75)])
def test_crossover_pilot_holds_pitch_after_a_5_degree_step(
    tmp_path: Path, session: zenoh.Session, aircraft: str, max_mean_error_deg: float
) -> None:
    """The three pitch attitudes are taken as K/s near crossover (the F-16's slope there 1.69, through its
    short period, the C172's 0.46), the Navion's and the F-16's with McRuer's lead; within ±1° of the
    step in 4 s. (When a wrapped phase took the F-16's as K/s², with a 0.66 s delay and 19° of margin, it
    rang at ~3 rad/s: settled within ±1.5° in 11.5 s, RMS 0.63° late; now ±1° in 1.8 s, RMS 0.11°.)
    The C172's gain falls slowly above crossover while its phase falls fast: at the law's gain the loop
    had 1.2 dB of gain margin and rang at 5 rad/s, within ±1° only 6.9 s after the step; keeping the
    law's 3.25 dB on K/s (``synthetic._keep_class_gain_margin``) it crosses over at 2.5 rad/s
    and is within ±1° in 1.7 s, with a larger late error (−0.49°: the retrim against the speed the climb
    bleeds, at the lower gain)."""
    states = fly_script(tmp_path, session, aircraft, pitch_hold(False))
    t = np.array([s.t_ns for s in states]) * 1e-9
    theta = np.degrees([s.euler_rad[1] for s in states])
    error = theta - (theta[0] + 5.0)
    settling, mean, rms = figures(t, error, 1.0)
    print(f"{aircraft} calm: settling (±1 deg) {settling:.2f} s,", end=" ")
    print(f"mean error {mean:+.3f} deg, rms {rms:.3f} deg")
    assert settling < 4.0
    assert abs(mean) < max_mean_error_deg
    # trim held before the step, to round-off (the C172 trimmed with aileron and rudder against its
    # propeller's torque moves 4e-16° in it; the symmetric Navion and F-16 not at all)
    assert np.all(np.abs(theta[t < STEP_AT_S] - theta[0]) < 1e-12)


@pytest.mark.parametrize("aircraft", ["navion", "f16", "c172"])
def test_crossover_pilot_holds_pitch_in_moderate_turbulence(
    tmp_path: Path, session: zenoh.Session, aircraft: str
) -> None:
    states = fly_script(tmp_path, session, aircraft, pitch_hold(True), turbulence="moderate", seed=7)
    t = np.array([s.t_ns for s in states]) * 1e-9
    theta = np.degrees([s.euler_rad[1] for s in states])
    phi = np.degrees([s.euler_rad[0] for s in states])
    _, mean, rms = figures(t, theta - (theta[0] + 5.0), 1.0)
    _, _, rms_phi = figures(t, phi, 1.0)
    print(f"{aircraft} moderate turbulence: pitch error mean {mean:+.3f} deg, rms {rms:.3f} deg;", end=" ")
    print(f"bank rms {rms_phi:.2f} deg")
    assert rms < 1.5
    assert abs(mean) < 0.75
    assert rms_phi < 15.0


def test_crossover_pilot_holds_bank_angle(tmp_path: Path, session: zenoh.Session) -> None:
    script = f'[pilot]\nmodel = "crossover"\ntask = "bank-hold"\ntarget_deg = 20.0\nat_s = {STEP_AT_S}\n'
    states = fly_script(tmp_path, session, "navion", script)
    t = np.array([s.t_ns for s in states]) * 1e-9
    phi = np.degrees([s.euler_rad[0] for s in states])
    settling, mean, rms = figures(t, phi - 20.0, 1.0)
    print(f"navion bank 20 deg: settling {settling:.2f} s, mean error {mean:+.3f} deg, rms {rms:.3f} deg")
    assert settling < 5.0 and abs(mean) < 0.5


def test_a_bank_held_with_hold_altitude_is_a_level_turn(tmp_path: Path, session: zenoh.Session) -> None:
    """``hold_altitude``: a second loop of the same model holds the trim altitude on the pitch axis while
    the bank loop holds 20°. Measured (Navion, 60 s, calm air): within 1.7 m of the trim altitude, the
    bank's settling and mean error as without it; without it the phugoid is left free and the Navion
    loses 45 m by 55 s (the lift's vertical share, cos 20° = 0.94, no longer holds the weight)."""
    base = f'[pilot]\nmodel = "crossover"\ntask = "bank-hold"\ntarget_deg = 20.0\nat_s = {STEP_AT_S}\n'
    for hold, lost_m in ((True, (0.0, 3.0)), (False, (30.0, 80.0))):
        script = base + f"hold_altitude = {str(hold).lower()}\n"
        states = fly_script(tmp_path, session, "navion", script, 60.0)
        t = np.array([s.t_ns for s in states]) * 1e-9
        phi = np.degrees([s.euler_rad[0] for s in states])
        settling, mean, _ = figures(t, phi - 20.0, 1.0)
        h = np.array([s.h_msl_m for s in states])
        print(
            f"hold_altitude {hold}: bank settling {settling:.2f} s, mean error {mean:+.3f} deg, "
            f"altitude lost at worst {h[0] - h.min():.1f} m"
        )
        assert settling < 5.0 and abs(mean) < 0.5
        assert lost_m[0] <= h[0] - h.min() <= lost_m[1]


def test_altitude_over_pitch_climbs_30_m_and_holds_it(tmp_path: Path, session: zenoh.Session) -> None:
    """Throttle fixed, the climb's energy comes out of the airspeed (ΔV ≈ g Δh / V = 5.5 m/s), which the
    Navion (thrust independent of speed, navion.toml) regains only at its slow speed-mode rate; the pitch
    attitude level flight needs meanwhile is not the trim's. Without the altitude loop's retrim
    (``synthetic_pilot.ALTITUDE_TRIM_SEPARATION``) the last 10 % of the height came at ~0.02 m/s (27.0 m
    at 15 s, 27.7 m at 30 s, 28.6 m at 80 s; within 3 m 13.0 s after the step); with it within 3 m
    5.1 s after the step, mean error −0.17 m over 15–30 s."""
    script = f'[pilot]\nmodel = "crossover"\ntask = "altitude-hold"\ntarget_m = 30.0\nat_s = {STEP_AT_S}\n'
    states = fly_script(tmp_path, session, "navion", script)
    t = np.array([s.t_ns for s in states]) * 1e-9
    h = np.array([s.h_msl_m for s in states])
    settling, mean, rms = figures(t, h - (h[0] + 30.0), 3.0)
    print(
        f"navion altitude +30 m: settling (±3 m) {settling:.2f} s, mean error {mean:+.2f} m, rms {rms:.2f} m"
    )
    assert settling < 8.0 and abs(mean) < 1.0


def test_heading_over_bank_turns_30_degrees_and_holds_it(tmp_path: Path, session: zenoh.Session) -> None:
    """The heading loop over the bank loop (McRuer's multi-loop rule, outer crossover an eighth of the
    inner) with altitude held on the pitch axis: a 30° heading change rolls the Navion into a turn no
    steeper than the 30° the loop may ask (plus the bank loop's overshoot), then rolls out onto the new
    heading and holds it wings level, within a few metres of the trim altitude. Measured: within 2°
    5.4 s after the step; bank peak 39.1° (the bank loop, phase margin 28°, overshoots the 30° the
    heading loop asks at once by 30 %); altitude within 3.8 m."""
    script = f'[pilot]\nmodel = "crossover"\ntask = "heading-hold"\ntarget_deg = 30.0\nat_s = {STEP_AT_S}\n'
    states = fly_script(tmp_path, session, "navion", script)
    t = np.array([s.t_ns for s in states]) * 1e-9
    psi = np.degrees(np.unwrap([s.euler_rad[2] for s in states]))
    phi = np.degrees([s.euler_rad[0] for s in states])
    settling, mean, _ = figures(t, psi - (psi[0] + 30.0), 2.0)
    late = t > 20.0
    print(
        f"navion heading +30 deg: settling (±2 deg) {settling:.2f} s, mean error {mean:+.2f} deg, "
        f"max bank {np.max(np.abs(phi)):.1f} deg, late bank {np.mean(phi[late]):+.2f} deg"
    )
    assert settling < 10.0 and abs(mean) < 0.5
    assert 25.0 < np.max(phi) < 42.0 and np.min(phi) > -3.0  # a right turn, its bank limited
    assert abs(np.mean(phi[late])) < 0.5
    h = np.array([s.h_msl_m for s in states])
    print(f"altitude change at worst {np.max(np.abs(h - h[0])):.2f} m")
    assert np.max(np.abs(h - h[0])) < 6.0


@pytest.mark.parametrize(
    ("aircraft", "model", "turbulence", "bound_degps"),
    [("navion", "crossover", "moderate", 12.0), ("f16", "precision", "none", 3.0),
     ("f16", "precision", "moderate", 18.0)],
)  # fmt: skip
def test_the_heading_loop_turns_and_holds_without_chasing_gusts_or_the_dutch_roll(
    tmp_path: Path, session: zenoh.Session, aircraft: str, model: str, turbulence: str, bound_degps: float
) -> None:
    """The heading loop closes on the track with the heading's offset from it low-passed
    (``synthetic_pilot._held_heading_rad``): after a 30° turn the roll rate over 20-40 s stays that of
    the bank loop in the same air, where the loop closed on ψ + β drove the roll (measured with this
    test on the code before): 18.3°/s RMS on the Navion in moderate turbulence (now 6.9), and on the
    F-16 (precision model) a 111°/s RMS roll oscillation in calm air and 116 in moderate turbulence (now
    0.4 and 11.5); the bank-hold task alone in moderate turbulence, with a remnant of 0.002, 6.6°/s
    (Navion) and 9.9°/s (F-16). The heading is held: mean error within 1° over 20-40 s (measured
    −0.65°, −0.55°, −0.66°: the offset filter's lag after the turn)."""
    script = f'[pilot]\nmodel = "{model}"\ntask = "heading-hold"\ntarget_deg = 30.0\nat_s = 2.0\n'
    states = fly_script(tmp_path, session, aircraft, script, 40.0, turbulence=turbulence, seed=4)
    t = np.array([s.t_ns for s in states]) * 1e-9
    late = t > 20.0
    psi = np.degrees(np.unwrap([s.euler_rad[2] for s in states]))
    p = np.degrees([s.omega_body_radps[0] for s in states])
    rms = np.sqrt(np.mean(p[late] ** 2))
    print(f"{aircraft} {model} {turbulence}: roll rate rms {rms:.2f} deg/s, heading error "
          f"{np.mean(psi[late] - psi[0] - 30.0):+.2f} deg")  # fmt: skip
    assert rms < bound_degps
    assert abs(np.mean(psi[late] - psi[0] - 30.0)) < 1.0


MEASUREMENT_RUN_IN_S = 5.0
IDENTIFICATION_RATE_HZ = 100  # the rate the forcing functions are designed for (8192 samples in 81.92 s)


BETWEEN_K_S_AND_K_S2 = ((RANGES[2][0][0], RANGES[1][0][1]), (RANGES[1][1][0], RANGES[2][1][1]))
"""ωc and τe ranges spanning K/s² and K/s: where an element between the classes may cross over."""


@pytest.mark.parametrize(
    ("aircraft", "model", "ranges"),
    [
        ("navion", "crossover", RANGES[1]),
        ("navion", "ocm", RANGES[1]),
        ("f16", "crossover", RANGES[1]),
        ("f16", "ocm", BETWEEN_K_S_AND_K_S2),
    ],
)
def test_in_the_loop_pilot_meets_the_crossover_law_by_identification(
    tmp_path: Path, session: zenoh.Session, aircraft: str, model: str, ranges: tuple
) -> None:  # fmt: skip
    """A sum-of-sines disturbance on the stick (TU Delft multiples, 0.03 stick std) while the pilot holds the
    trim attitude; Hp and the open loop identified at the forcing frequencies over one measurement time
    after a 5 s run-in. The crossover model and the OCM (noise off, as the crossover model flies without
    remnant). Ranges: REFERENCES.md for K/s, the class both pitch attitudes are taken as near crossover
    (ωc 3.5-5 rad/s, τe 0.2-0.35 s), except the OCM's on the F-16: it knows the element, not its class,
    and on the F-16's θ/stick (a gain slope of 1.69 over 2-5 rad/s, through its short period) it crosses
    over between the K/s² and K/s ranges. Measured: Navion 3.99 and 3.91 rad/s, PM 22.0° and 21.6°,
    τe 0.281 and 0.272 s; F-16 4.05 and 2.78 rad/s, PM 21.9° and 31.5°, τe 0.275 and 0.357 s.

    (When a wrapped phase took the F-16's as K/s², the rule's lead, a zero at 0.275 rad/s, flattened its
    loop so that |Yp·Yc| touched 1 only near 2.8 rad/s: no crossover to identify.)"""
    fd = forcing.disturbance_forcing(seed=1, std=0.03)
    omegas, amplitudes, phases = (
        [float(x) for x in values] for values in (fd.omega_rad_s, fd.amplitudes, fd.phases_rad)
    )
    script = (
        '[[input]]\naxis = "stick_pitch"\nshape = "sum-of-sines"\namplitude = 1.0\nduration_s = 100.0\n'
        f"omegas_rad_s = {omegas}\namplitudes = {amplitudes}\nphases_rad = {phases}\n\n"
        f'[pilot]\nmodel = "{model}"\ntask = "pitch-hold"\ntarget_deg = 0.0\n'
    )
    duration = MEASUREMENT_RUN_IN_S + fd.measurement_time_s
    states = fly_script(
        tmp_path, session, aircraft, script, duration_s=duration, rate_hz=IDENTIFICATION_RATE_HZ
    )
    limit = load_aircraft(aircraft).elevator_max_rad
    k0 = round(MEASUREMENT_RUN_IN_S * IDENTIFICATION_RATE_HZ)
    window = states[k0:]
    assert len(window) == round(fd.measurement_time_s * IDENTIFICATION_RATE_HZ)
    t = np.array([s.t_ns for s in window]) * 1e-9
    theta = np.array([s.euler_rad[1] for s in window]) - states[0].euler_rad[1]
    stick = (states[0].controls.elevator_rad - np.array([s.controls.elevator_rad for s in window])) / limit
    ident = identification.identify_compensatory(-theta, stick - fd(t), stick, theta, disturbance=fd)
    figures = identification.crossover(ident.open_loop)
    print(
        f"{aircraft} {model} in the loop: ωc {figures.omega_c_rad_s:.2f} rad/s,",
        f"PM {figures.phase_margin_deg:.1f} deg, τe {figures.tau_e_s:.3f} s",
    )
    (w_lo, w_hi), (t_lo, t_hi) = ranges
    assert w_lo <= figures.omega_c_rad_s <= w_hi
    assert t_lo <= figures.tau_e_s <= t_hi
