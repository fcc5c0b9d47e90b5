"""The shipped standard-manoeuvre scripts fly their scenarios as they say: the C172 takes off and climbs
away on the runway heading, flies the ILS to the decision height and goes around, and a synthetic pilot
flies the ILS by hand (real SimNode on a real Zenoh session, the scenario's own start, wind and
turbulence)."""

from __future__ import annotations

import math
import subprocess
from dataclasses import replace
from itertools import accumulate
from pathlib import Path

import numpy as np
import pytest
import zenoh

from simulator.messages import Event, State
from simulator.runway import Runway
from simulator.scenario import load_scenario
from simulator.sim_node import SimConfig
from tests.helpers import FLIGHTLOOP, REPO, fly_and_collect

FT_M = 0.3048


def flown(scenario: str, script: str, duration_s: float, rate_hz: float) -> SimConfig:
    """The scenario's run flown by the script, fast, at ``rate_hz`` (below the scenarios' 500 Hz to keep
    the suite quick: the autopilot is designed for the loop step and the gear substeps at 2.5 ms)."""
    config = replace(load_scenario(scenario).config, run=script, mode="fast", pilot=script)
    return replace(config, duration_s=duration_s, rate_hz=rate_hz)


def fly_config(session: zenoh.Session, config: SimConfig) -> tuple[list, list]:
    """The States and Events of ``config`` flown."""
    summary, got = fly_and_collect(session, config, {"state": State, "events": Event})
    assert config.duration_s is not None and summary.ticks == round(config.duration_s * config.rate_hz)
    return got["state"], got["events"]


def fly(
    session: zenoh.Session, scenario: str, script: str, duration_s: float, rate_hz: float
) -> tuple[list, list]:
    """The scenario flown by the script (:func:`flown`): its States and Events."""
    return fly_config(session, flown(scenario, script, duration_s, rate_hz))


def test_take_off_rotates_at_55_kt_and_climbs_away_on_the_runway_heading(session: zenoh.Session) -> None:
    states, events = fly(session, "c172-takeoff", "take-off", 75.0, 200.0)
    start = -states[0].position_ned_m[2]
    lift_off = next(s for s in states if -s.position_ned_m[2] - start > 1.0)
    # the rotation input fires at 28.3 m/s; the C172 leaves the ground a few knots later (POH: 55 KIAS)
    assert 28.3 < lift_off.tas_mps < 33.0
    ground_roll_m = math.hypot(*lift_off.position_ned_m[:2])
    assert 200.0 < ground_roll_m < 450.0  # POH, sea level, standard day, no flaps: ~ 960 ft (293 m)
    airborne = [s for s in states if s.t_ns >= lift_off.t_ns]
    heights = [-s.position_ned_m[2] - start for s in airborne]
    # no sink after lift-off: the height never falls more than 1 m below its running maximum
    assert all(h > peak - 1.0 for h, peak in zip(heights, accumulate(heights, max), strict=True))
    assert heights[-1] > 120.0
    # wings level within 3° (measured 2.2°, 3.7° without the turn coordination; 0.03° before the
    # propeller's torque and P-factor were in the model: at full power they roll and yaw the C172 left as
    # it lifts off, the heading hold and the turn coordination's rudder take it back)
    assert all(abs(math.degrees(s.euler_rad[0])) < 3.0 for s in airborne)
    assert abs(math.degrees(sum(s.beta_rad for s in states[-2000:]) / 2000)) < 0.2  # ball centred (0.03°)
    assert abs(math.degrees(states[-1].euler_rad[2]) % 360.0 - 340.0) < 1.0  # on the runway heading
    final_climb = [-s.v_ned_mps[2] for s in states[-1000:]]  # the last 5 s
    # 700 ft/min, accelerating at full power (measured 3.37 m/s: the vertical-speed loop follows the
    # accelerating climb's ramp; 3.20 m/s without the turn coordination, whose rudder takes out the 0.6°
    # of sideslip the propeller's torque and P-factor leave: its drag cost 0.17 m/s of climb)
    print(f"take-off: final climb {sum(final_climb) / len(final_climb):.2f} m/s")
    assert abs(sum(final_climb) / len(final_climb) - 3.56) < 0.5
    kinds = [e.kind for e in events]
    # the heading hold and turn coordination from the rotation, vertical speed from 10 m, nothing else
    assert kinds.count("autopilot") == 2 and "crash" not in kinds


def test_approach_flies_the_glide_slope_to_200_ft_and_goes_around(session: zenoh.Session) -> None:
    """The autopilot's ILS with the flaps lowered in stages (10° at 2 s, 30° from 600 ft) and raised in
    stages in the go-around (measured: glide slope within 6.6 m, RMS 2.6 m), the decision height, a go-around
    losing less than 50 ft (lowest 186 ft), flaps up
    and climbing at the end."""
    states, events = fly(session, "c172-turbulent-approach", "approach", 240.0, 100.0)
    flaps_deg = [math.degrees(s.controls.flap_rad) for s in states]
    assert flaps_deg[0] == 0.0 and max(flaps_deg) == pytest.approx(30.0) and flaps_deg[-1] == 0.0
    go_around = next(e for e in events if e.kind == "autopilot" and "pitch_hold" in e.text)
    on_slope = [s for s in states if 10e9 < s.t_ns < go_around.t_ns]
    aim_m, slope = 300.0, math.tan(math.radians(3.0))
    deviations = [-s.position_ned_m[2] - (aim_m - s.position_ned_m[0]) * slope for s in on_slope]
    lowest = min(-s.position_ned_m[2] for s in states)
    rms = math.sqrt(sum(d * d for d in deviations) / len(deviations))
    print(
        f"approach: glide slope max {max(abs(d) for d in deviations):.1f} m, RMS {rms:.1f} m; "
        f"lowest {lowest / FT_M:.0f} ft"
    )
    assert max(abs(d) for d in deviations) < 15.0  # moderate turbulence, a 3 m/s gust at 30 s
    assert rms < 5.0
    at_decision = next(s for s in states if s.t_ns >= go_around.t_ns)
    assert abs(-at_decision.position_ned_m[2] - 200.0 * FT_M) < 1.0
    assert at_decision.controls.flap_rad == math.radians(30.0)
    assert lowest > 150.0 * FT_M  # the go-around loses less than 50 ft
    assert -states[-1].position_ned_m[2] > 200.0 * FT_M + 30.0
    assert "crash" not in [e.kind for e in events]


def ils_deviations(states: list[State], runway: Runway) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, s; height above the glide slope, m; distance right of the centre line, m) of each State."""
    t = np.array([s.t_ns for s in states]) * 1e-9
    above = np.array([runway.height_above_glide_slope_m(s.position_ned_m) for s in states])
    right = np.array([runway.along_across_m(s.position_ned_m)[1] for s in states])
    return t, above, right


def test_a_crossover_pilot_flies_the_ils_by_hand_in_moderate_turbulence(session: zenoh.Session) -> None:
    """Glide slope over pitch, localiser over bank (simulator/synthetic_pilot.py), autothrottle; the
    scenario's moderate Dryden turbulence, log shear and 3 m/s up-gust at 30 s. Bounds those of the
    autopilot's ILS above (max 15 m, RMS 5 m on the slope); measured 11.0 m and 4.6 m on the slope,
    1.5 m at most off the centre line (it flies the ground track, so the turbulence's sideslip does not
    move it off; 1.1 m before the yaw gust turned with the lateral gust in the headwind). (8.9 m and
    3.7 m while the pitch pilot flew the law's gain, with 1.2 dB of gain margin on the C172's pitch
    attitude, and the glide-slope loop was set from the law's crossover, not the pitch loop's own:
    ``synthetic._keep_class_gain_margin``, ``synthetic_pilot.attitude_open_loop``.)"""
    config = flown("c172-turbulent-approach", "ils-hand-flown", 150.0, 100.0)
    states, events = fly_config(session, config)
    t, above, right = ils_deviations(states, config.runway)
    flying = t >= 10.0
    print(
        f"hand-flown ILS: glide slope max {np.max(np.abs(above[flying])):.2f} m, RMS "
        f"{np.sqrt(np.mean(above[flying] ** 2)):.2f} m; centre line max {np.max(np.abs(right)):.2f} m"
    )
    assert np.max(np.abs(above[flying])) < 15.0
    assert np.sqrt(np.mean(above[flying] ** 2)) < 5.0
    assert np.max(np.abs(right)) < 3.0
    assert all(abs(math.degrees(s.euler_rad[0])) < 15.0 for s in states)
    kinds = [e.kind for e in events]
    assert kinds.count("autopilot") == 1 and "crash" not in kinds  # the autothrottle, nothing else


def test_the_hand_flown_ils_captures_from_above_and_right_of_the_path(session: zenoh.Session) -> None:
    """Started 30 m above the glide slope and 150 m right of the centre line, in still air (the
    scenario's shear and gust kept): the pitch loop puts the C172 on the slope within 10 s (its pitch
    command limited to 10° from trim), and the localiser loop turns it onto the centre line at no more
    than the 30° intercept and bank the loops may ask (plus the bank loop's overshoot: 33° at 1 s, rolling
    out past wings level to +7.5°), converging with
    the localiser loop's ≈ 16 s time constant (K_y = ω_outer/(8 V), a sixty-fourth of the bank loop's
    crossover). Measured: on the slope within 1.6 m from 10 to 30 s (1.3 m with the faster glide-slope
    loop of the pitch pilot at the law's gain, ``test_a_crossover_pilot_flies_the_ils_by_hand_...``);
    37 m off the centre line by 30 s, 7.9 m by 60 s, within 1 m from 100 s; bank peak 34.8°."""
    config = flown("c172-turbulent-approach", "ils-hand-flown", 150.0, 100.0)
    start = config.start
    assert start is not None
    north, east, down, *rest = start.state
    config = replace(
        config, turbulence="none", start=replace(start, state=(north, east + 150.0, down - 30.0, *rest))
    )
    states, events = fly_config(session, config)
    t, above, right = ils_deviations(states, config.runway)
    phi = np.degrees([s.euler_rad[0] for s in states])
    print(
        f"capture: slope max {np.max(np.abs(above[(t >= 10) & (t < 30)])):.2f} m over 10-30 s; centre line "
        f"{np.interp([30, 60, 100], t, right).round(1)} m at 30, 60, 100 s; bank {np.min(phi):.1f}°"
    )
    assert np.max(np.abs(above[(t >= 10.0) & (t < 30.0)])) < 3.0
    assert np.max(np.abs(above[t >= 60.0])) < 1.0
    # a left turn onto the line, its bank limited; the roll-out overshoots wings level (bank loop's PM 28°)
    assert np.max(phi) < 12.0 and -42.0 < np.min(phi) < -20.0
    # the roll-in's adverse yaw drifts it 5 mm further right in the first second; then straight to the line
    assert np.max(right) < 150.1 and np.all(np.diff(right[(t >= 2.0) & (t <= 60.0)]) <= 0.0)
    assert abs(np.interp(60.0, t, right)) < 15.0 and np.max(np.abs(right[t >= 100.0])) < 2.0
    assert "crash" not in [e.kind for e in events]


def _touchdowns(events: list) -> list[tuple[float, float, float, float]]:
    """(t, s; sink, m/s; distance past the threshold, m; pitch, deg) of each touchdown Event."""
    found = []
    for e in events:
        if e.kind == "touchdown":
            words = e.text.split()
            sink, past, pitch = float(words[2]), float(words[5]), float(words[words.index("pitch") + 1])
            found.append((e.t_ns / 1e9, sink, past, pitch))
    return found


def _landing(session: zenoh.Session, turbulence: str) -> tuple[list, list]:
    config = replace(flown("c172-landing", "ils-landing", 90.0, 200.0), turbulence=turbulence)
    return fly_config(session, config)


def test_a_crossover_pilot_lands_the_c172_from_the_ils_in_still_air(session: zenoh.Session) -> None:
    """Flaps 30 at 65 KIAS: glide slope to 6 m of wheel height, the flare, the touchdown and a braked
    rollout on the centre line. Measured: 0.34 m/s (the flare asks 0.3) on the left main at 27.3 m/s
    TAS, pitch 4.8°, 347 m past the threshold, stopped at 520 m (with the throttle closed at 7 m rather
    than at touchdown: 0.49 m/s at 26.4 m/s, pitch 5.7°, 321 m, stopped at 478 m). Before the flare knew
    the angle of attack of no lift (the flaps' lift at α = 0) it put the nosewheel down first, pitch 3.2°,
    0.80 m/s."""
    states, events = _landing(session, "none")
    assert not [e for e in events if e.kind == "airframe_frozen"]
    touchdowns = _touchdowns(events)
    print("still air: touchdowns (t, sink, past threshold, pitch)", touchdowns)
    assert len(touchdowns) == 1  # no bounce
    _, sink, past_m, pitch_deg = touchdowns[0]
    assert 0.2 < sink < 1.0
    assert 200.0 < past_m < 450.0  # the glide slope aims at 300 m; the flare floats past it
    assert 3.0 < pitch_deg < 9.0  # nose up on the mains, below the tail skid's 10.3°
    touchdown_state = next(s for s in states if s.t_ns >= touchdowns[0][0] * 1e9)
    assert abs(touchdown_state.position_ned_m[1]) < 1.0
    last = states[-1]
    assert math.hypot(*last.v_ned_mps) < 0.5  # stopped on the brakes
    along_m = last.position_ned_m[0]
    assert past_m < along_m < past_m + 250.0  # POH ground roll ~175 m (flaps 30); ours 161 m
    assert abs(last.position_ned_m[1]) < 1.0  # on the centre line
    assert last.controls.throttle == 0.0 and last.controls.brake == 1.0


def test_the_hand_flown_landing_in_light_turbulence_touches_down_without_a_crash(
    session: zenoh.Session,
) -> None:
    """The scenario's light turbulence (σw 0.77 m/s near the ground, MIL-F-8785C low altitude): touchdowns
    firmer and sometimes bounced, none a crash, the rollout on the runway (seed 11: 0.49 m/s on the left
    main, pitch 6.1°; in bench/bench_landing.py seeds 11-20: 0.34-0.96 m/s, median 0.67, one bounced, a
    wheel touching down twice (seed 17: 0.60 m/s, then 0.11 m/s 0.6 s later); seeds 21-30: 0.26-1.30 m/s,
    median 0.87, one bounced (seed 30). With the pilot's gain alone adapted to the speed: 0.45-0.96,
    median 0.73, one bounced; 0.24-1.38, median 0.89, none. Before it adapted: 0.39-1.08, median 0.69,
    none bounced; 0.33-1.33, median 0.82, one. With the throttle closed at 7 m, not at touchdown, and that
    fixed gain: 0.20-1.60 m/s, median 0.94, one bounced; 0.43-1.54, median 1.08).
    With the flaps down and the roll element taken by rounding its gain slope (1.55: K/s², a 0.70 s
    pure delay) the bank loop limit-cycled, ailerons on their stops, and 5 of 10 struck a wingtip."""
    states, events = _landing(session, "light")
    assert not [e for e in events if e.kind == "airframe_frozen"]
    touchdowns = _touchdowns(events)
    print("light turbulence: touchdowns (t, sink, past threshold, pitch)", touchdowns)
    assert 1 <= len(touchdowns) <= 3
    assert all(0.0 < sink < 2.0 and 200.0 < past < 500.0 for _, sink, past, _ in touchdowns)
    assert all(pitch < 9.5 for *_, pitch in touchdowns)
    last = states[-1]
    assert math.hypot(*last.v_ned_mps[:2]) < 1.0
    assert abs(last.position_ned_m[1]) < 3.0


def test_in_gusts_the_pedals_keep_the_nose_on_the_runway_and_damp_the_yaw(session: zenoh.Session) -> None:
    """Light turbulence, seed 18, the worst of bench/bench_landing.py's seeds 11-20 before the pedals
    damped the yaw rate (flare.STEERING_YAW_RATE_GAIN_S): then its nose swung ±11° in the flare, 11.3°
    right of the runway at touchdown (r 10.3°/s RMS over the last 4 s, 4.8°/s on the rollout). Now:
    nose within 4° (measured 1.7°), r under 6°/s RMS before touchdown (2.8) and 1.5°/s on the rollout
    (0.3)."""
    config = replace(flown("c172-landing", "ils-landing", 90.0, 200.0), turbulence="light", seed=18)
    states, events = fly_config(session, config)
    first = next(e for e in events if e.kind == "touchdown")
    words = first.text.split()
    nose_deg = float(words[words.index("nose") + 1])
    t = np.array([s.t_ns for s in states]) * 1e-9
    r = np.degrees([s.omega_body_radps[2] for s in states])
    touchdown_s = first.t_ns * 1e-9
    in_flare = r[(t > touchdown_s - 4.0) & (t < touchdown_s)]
    rolling = r[t > touchdown_s + 1.0]
    rms = np.sqrt(np.mean(in_flare**2)), np.sqrt(np.mean(rolling**2))
    print(f"seed 18: {first.text}; r {rms[0]:.2f}, {rms[1]:.2f} °/s RMS")
    assert abs(nose_deg) < 4.0
    assert rms[0] < 6.0 and rms[1] < 1.5


def test_the_pedal_law_damps_the_c172s_dutch_roll_in_the_flare() -> None:
    """The flare's pedal law, K_ψ·(e + ∫e/T_I) − K_r·r (simulator/flare.py), closed on the C172's
    linearised lateral motion at c172-landing's trim (flaps 30, 33 m/s), the wings held level by an
    aileron loop standing for the pilot's bank loop (3 rad/s, ζ 0.7 on p and φ): the Dutch roll ζ at
    least 0.35 (measured 0.44), where the heading's PI loop alone (K_r 0, K_ψ 3, as before) took it to
    0.08 from the 0.27 it has with the wings held level and the pedals free."""
    from simulator import flare
    from simulator.flight import Flight
    from simulator.linearise import linearise

    flight = Flight(replace(load_scenario("c172-landing").config, mode="fast", turbulence="none"))
    lin = linearise(flight.model, flight.trim)
    index = [lin.states.index(name) for name in ("v", "p", "r", "phi", "psi")]
    a = lin.a[np.ix_(index, index)]
    aileron, rudder = (lin.b[index, lin.inputs.index(name)] for name in ("aileron", "rudder"))
    wings_level = np.zeros(5)
    wings_level[3], wings_level[1] = 9.0 / aileron[1], 2 * 0.7 * 3.0 / aileron[1]  # φ̈ ≈ −2ζω p − ω² φ
    rudder_rad = flight.model.rudder_max_rad  # right pedal is negative rudder (sim_node.controls_from_pilot)

    def dutch_roll_zeta(k_psi: float, k_r: float, integral_s: float | None) -> float:
        m = np.zeros((6, 6))
        m[:5, :5] = a - np.outer(aileron, wings_level)
        m[:5, 4] += rudder * rudder_rad * k_psi  # e = −ψ: rudder = −δmax·pedal
        m[:5, 2] += rudder * rudder_rad * k_r
        if integral_s is None:
            m[5, 5] = -1.0
        else:
            m[:5, 5] -= rudder * rudder_rad * k_psi
            m[5, 4] = -1.0 / integral_s
        poles = np.linalg.eigvals(m)
        dutch = max((p for p in poles if p.imag > 1e-6), key=abs)
        return -dutch.real / abs(dutch)

    assert dutch_roll_zeta(0.0, 0.0, None) == pytest.approx(0.27, abs=0.02)
    assert dutch_roll_zeta(3.0, 0.0, flare.STEERING_INTEGRAL_TIME_S) < 0.1
    assert (
        dutch_roll_zeta(
            flare.STEERING_HEADING_GAIN, flare.STEERING_YAW_RATE_GAIN_S, flare.STEERING_INTEGRAL_TIME_S
        )
        > 0.35
    )


def test_in_a_crosswind_the_pilot_takes_the_crab_out_and_lands_upwind_wheel_first(
    session: zenoh.Session, tmp_path: Path
) -> None:
    """c172-landing with 10 kt of crosswind from the right (and 6 kt of headwind, at 20 ft) in still air:
    on the glide slope the aircraft crabs into the wind (nose right), in the flare the pedals take
    the crab out and the localiser's bank loop lowers the right wing: the right main touches first, the
    nose within 3° of the runway heading, the wings banked into the wind (measured: 0.36 m/s, nose 0.5°
    left, bank 1.8°; before the pedals damped the yaw rate, nose 2.4° left, bank 0.3°). The bank builds
    slower than the crab goes, so the aircraft drifts downwind in the flare (3.3 m left at touchdown);
    the rollout steers back to the line."""
    text = (REPO / "simulator" / "data" / "scenarios" / "c172-landing.toml").read_text(encoding="utf-8")
    calm = "w20_ned_mps = [-5.14, 0.0, 0.0]"
    assert calm in text
    scenario = tmp_path / "c172-crosswind-landing.toml"
    scenario.write_text(text.replace(calm, "w20_ned_mps = [-3.0, -5.14, 0.0]"), encoding="utf-8")
    config = replace(flown(str(scenario), "ils-landing", 80.0, 200.0), turbulence="none")
    states, events = fly_config(session, config)
    assert not [e for e in events if e.kind == "airframe_frozen"]
    on_slope = [s for s in states if 30e9 < s.t_ns < 50e9]
    crab_deg = [math.degrees(s.euler_rad[2]) for s in on_slope]
    assert 5.0 < min(crab_deg) and max(crab_deg) < 14.0  # into the wind from the right
    first = next(e for e in events if e.kind == "touchdown")
    print("crosswind touchdown:", first.text)
    words = first.text.split()
    nose_deg = float(words[words.index("nose") + 1])
    bank_deg = float(words[words.index("bank") + 1].rstrip(","))
    assert words[0] == "right_main" and abs(nose_deg) < 3.0 and bank_deg > 0.0
    touchdown = next(s for s in states if s.t_ns >= first.t_ns)
    assert abs(touchdown.position_ned_m[1]) < 6.0
    last = states[-1]
    print(f"crosswind: stopped {-last.position_ned_m[1]:.1f} m left of the centre line")
    assert math.hypot(*last.v_ned_mps[:2]) < 1.0 and abs(last.position_ned_m[1]) < 3.0


def test_the_console_reports_the_landing_as_it_happens(endpoint: str) -> None:
    """``flightloop run`` prints the run's Events with their sim time: the autothrottle, its release
    at 7 m and the touchdown with its sink rate and where on the runway (the scenario's 500 Hz)."""
    args = ["run", "c172-landing", "--pilot", "ils-landing", "--fast", "--duration", "75", "--bus", endpoint]
    result = subprocess.run([*FLIGHTLOOP, *args], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    touchdowns = [line for line in lines if " s touchdown: " in line]
    print("\n".join(touchdowns))
    assert touchdowns and "m/s sink" in touchdowns[0] and "past the threshold of 36" in touchdowns[0]
    assert any(line.startswith("flightloop: 0.00 s autopilot: cas_hold engaged") for line in lines)
    assert lines.index(touchdowns[0]) < next(i for i, line in enumerate(lines) if "flew 75 s" in line)
