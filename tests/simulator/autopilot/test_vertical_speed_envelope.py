"""The vertical-speed mode over the normal envelope (1.2 Vs1 to cruise), flaps and gear as they are: engaged
just after lift-off (the C172's real take-off, a real SimNode on a real Zenoh session) and at low speed
and full power (the Navion, on the nonlinear airframe) it loses no height and captures its target once
the power allows; at cruise with the auto-throttle it captures at once. Figures printed for the note."""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import accumulate
from pathlib import Path

import msgspec
import numpy as np
import pytest
import zenoh

from simulator.aircraft import load_aircraft
from simulator.atmosphere import calibrated_airspeed_mps, isa
from simulator.autopilot.design import stall_speed_mps
from simulator.autopilot.flightloop_law import PROTECTION_STALL_FACTOR, FlightloopLaw
from simulator.autopilot.simulate import fly
from simulator.messages import AutopilotRequest, Event, State
from simulator.runway import Runway
from simulator.scenario import load_scenario
from simulator.trim import FlightCondition, trim, trim_straight_level
from tests.helpers import fly_and_collect

CAPTURE_BAND_MPS = 0.4
"""A vertical speed is captured once it stays this close to its target, m/s (80 ft/min): in a climb at
full power the speed keeps rising, α falling and the climb at a given pitch growing, a ramp in pitch
the vertical-speed loop's PI follows behind, the climb 0.25 m/s above its target on the C172, 0.34 on
the Navion (the error is about the pitch rate needed over the loop's integral gain)."""

REACHED_MPS = 0.1
"""The climb has reached its target when this close to it, m/s (20 ft/min)."""

LIFT_OFF_VS_SCRIPT = """
name = "take-off, vertical speed from 10 m"
description = "full power, rotate at 55 kt, vertical speed 3.5 m/s and the runway heading from 10 m"

[[input]]
name = "take-off power"
axis = "throttle"
shape = "step"
amplitude = 1.0
at_s = 1.0

[[input]]
name = "rotate"
axis = "stick_pitch"
shape = "step"
amplitude = 0.15
airspeed_above_mps = 28.3

[[autopilot]]
name = "wings level"
engage = ["heading_hold"]
targets = { heading_deg = 340.0 }
airspeed_above_mps = 28.3

[[input]]
name = "release"
axis = "stick_pitch"
shape = "step"
amplitude = -0.15
altitude_change_above_m = 10.0

[[autopilot]]
name = "climb out"
engage = ["vertical_speed", "heading_hold"]
targets = { vertical_speed_mps = 3.5, heading_deg = 340.0 }
altitude_change_above_m = 10.0
"""


def _height_lost_m(heights: np.ndarray) -> float:
    """The most the height falls below its running maximum, m."""
    return float(max(peak - h for h, peak in zip(heights, accumulate(heights, max), strict=True)))


def _captured_after_s(t_s: np.ndarray, climb_mps: np.ndarray, target_mps: float) -> float:
    """Time from the first sample to the capture, s: the first sample within :data:`REACHED_MPS` of the
    target after which the climb stays within :data:`CAPTURE_BAND_MPS` of it (inf if none is)."""
    error = np.abs(climb_mps - target_mps)
    outside = np.nonzero(error > CAPTURE_BAND_MPS)[0]
    after = outside[-1] + 1 if outside.size else 0
    reached = np.nonzero(error[after:] <= REACHED_MPS)[0]
    return float(t_s[after + reached[0]] - t_s[0]) if reached.size else math.inf


def test_stall_speeds_are_the_slowest_level_trims() -> None:
    """Vs1 of the files at their trim altitude (1000 m) is where the lift at α_stall carries the weight:
    a level trim 0.1 m/s faster flies within 0.004 rad of α_stall (CL ∝ α − α0 ∝ 1/V²: 0.1 m/s is
    2·(α − α0)·0.1/V ≈ 0.0026 rad; the C172 measured 0.0030). The C172's 22.8 m/s CAS is 44 kt, against
    the POH's 48 KCAS flaps up at 2400 lb, 42.5 kt scaled to this 1880 lb by √(W) (the model's CL 1.44 at
    the knee of its table; the elevator there in the slipstream at the power this trim needs)."""
    for aircraft, cas_expected in (("c172", 22.8), ("navion", 27.4)):
        model = load_aircraft(aircraft)
        vs = stall_speed_mps(model)
        assert calibrated_airspeed_mps(vs, isa(model.trim_altitude_m)) == pytest.approx(cas_expected, abs=0.2)
        alpha = trim(model, FlightCondition(model.trim_altitude_m, vs + 0.1)).alpha_rad
        assert alpha == pytest.approx(model.alpha_stall_rad, abs=0.004)


def test_vertical_speed_engaged_just_after_lift_off_loses_no_height(
    session: zenoh.Session, tmp_path: Path
) -> None:
    """The C172's take-off at full power, vertical speed 3.5 m/s engaged at 10 m (30.5 m/s, 1.3 Vs1): it
    cannot climb 3.5 m/s at that speed (its trims at full power: 2.6 m/s at 30 m/s, 3.5 from 34 m/s),
    so the mode trades climb for speed and captures the target when the power allows; the heading hold
    keeps the wings level from the rotation (hands off, the propeller's torque banks the C172 20° left
    by 10 m). Measured at 200 Hz: no height lost, captured after 37.3 s, the CAS never under 30.2 m/s
    (1.2 Vs1: 27.3; 26.8 s and 30.6 m/s before the propeller's torque and P-factor were in the model:
    at full power the C172 now climbs with 0.6° of sideslip, the heading hold has no rudder trim, and
    that sideslip's drag costs it ≈ 0.1 m/s of climb at the speeds it accelerates through), the
    protection announced at once (the rotation is 0.15 of stick: with the elevator in the slipstream
    at full power the 0.25 it was lifted the C172 off steeply and slowed it to 27.8 m/s by 10 m); with
    the protection as it was (from the slowest design point, 38 m/s CAS, at 0.2 1/s) 6.9 m lost and no
    capture in the flight's 47 s (3.72 m/s at the end)."""
    script = tmp_path / "lift-off-vs.toml"
    script.write_text(LIFT_OFF_VS_SCRIPT)
    config = replace(load_scenario("c172-takeoff").config, run="lift-off-vs", mode="fast", pilot=str(script))
    config = replace(config, duration_s=75.0, rate_hz=200.0)
    _, got = fly_and_collect(session, config, {"state": State, "events": Event})
    engaged = next(e for e in got["events"] if e.kind == "autopilot" and "vertical_speed" in e.text)
    after = [s for s in got["state"] if s.t_ns >= engaged.t_ns]
    t = np.array([s.t_ns * 1e-9 for s in after])
    h = np.array([-s.position_ned_m[2] for s in after]) - -got["state"][0].position_ned_m[2]
    climb = np.array([-s.v_ned_mps[2] for s in after])
    cas = np.array([calibrated_airspeed_mps(s.tas_mps, isa(s.h_msl_m)) for s in after])
    lost, captured = _height_lost_m(h), _captured_after_s(t, climb, 3.5)
    print(
        f"lift-off: engaged at {h[0]:.1f} m, {after[0].tas_mps:.1f} m/s; height lost {lost:.2f} m; "
        f"captured after {captured:.1f} s; CAS min {cas.min():.1f} m/s; climb at the end {climb[-1]:.2f}"
    )
    assert 9.5 < h[0] < 11.0 and after[0].tas_mps < 32.0  # just after lift-off
    assert lost < 1.0
    assert captured < 45.0
    model = load_aircraft("c172")
    floor = PROTECTION_STALL_FACTOR * calibrated_airspeed_mps(
        stall_speed_mps(model), isa(model.trim_altitude_m)
    )
    assert cas.min() > floor
    assert all(abs(math.degrees(s.euler_rad[0])) < 3.0 for s in after)  # wings level on the heading (2.2°)
    notices = [e for e in got["events"] if e.kind == "autopilot_capture"]
    assert notices[0].text.startswith("speed protection: climb limited")
    assert notices[0].t_ns == engaged.t_ns  # at once: 3.5 m/s is beyond the power at 30.5 m/s
    assert all(e.text.startswith("speed protection off") for e in notices[1:])


def _vertical_speed_flight(
    aircraft: str,
    start_tas_mps: float,
    altitude_m: float,
    target_mps: float,
    autothrottle: bool,
    end_s: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Fly the law designed at the file's trim from a level trim at ``start_tas_mps`` and ``altitude_m``,
    vertical speed ``target_mps`` engaged at the start: with the auto-throttle holding the CAS, or at full
    throttle. Returns (t s, h m, climb m/s, CAS m/s) and the law's notices."""
    model = load_aircraft(aircraft)
    start = trim(model, FlightCondition(altitude_m, start_tas_mps))
    dt = 0.02
    law = FlightloopLaw(model, trim_straight_level(model), dt, Runway())
    engage = ("vertical_speed", "cas_hold") if autothrottle else ("vertical_speed",)
    pilot = start.controls if autothrottle else msgspec.structs.replace(start.controls, throttle=1.0)

    def event(tick: int, state: State, law_: FlightloopLaw) -> None:
        if tick == 0:
            law_.request(AutopilotRequest(engage=engage, targets={"vertical_speed_mps": target_mps}), state)

    flight = fly(model, start.state, law, pilot, dt, end_s, event)
    climb = flight.tas_mps * np.sin(flight.air_rad[:, 2])  # still air: the ground speed is the TAS
    cas = np.array(
        [calibrated_airspeed_mps(v, isa(h)) for v, h in zip(flight.tas_mps, flight.h_m, strict=True)]
    )
    return flight.t_s, flight.h_m, climb, cas, law.notices


@pytest.mark.parametrize(
    ("aircraft", "target_mps", "captured_s"),
    [("c172", 2.5, 5.0), ("navion", 2.0, 5.0)],
)
def test_vertical_speed_at_cruise_with_the_auto_throttle_captures_at_once(
    aircraft: str, target_mps: float, captured_s: float
) -> None:
    """At the file's trim (cruise), vertical speed with the auto-throttle holding the CAS: the speed
    protection stays out of the way (its climb limit there is 4 times the target), as before it moved.
    Measured at 50 Hz: captured after 1.6 s (C172) and 1.9 s (Navion), the same with the protection as
    it was (3.5 m/s would take the C172's full throttle there: its speed would not be held)."""
    model = load_aircraft(aircraft)
    t, h, climb, cas, notices = _vertical_speed_flight(
        aircraft, model.trim_tas_mps, model.trim_altitude_m, target_mps, True, 60.0
    )
    captured = _captured_after_s(t, climb, target_mps)
    print(
        f"{aircraft} cruise: height lost {_height_lost_m(h):.2f} m, captured after {captured:.1f} s, "
        f"CAS {cas[0]:.1f} -> {cas[-1]:.1f} m/s"
    )
    assert _height_lost_m(h) < 0.5
    assert captured < captured_s
    assert abs(cas[-1] - cas[0]) < 1.0
    assert notices == []  # the protection never acts


NAVION_TARGET = 2.0


def test_navion_vertical_speed_at_low_speed_and_full_power_trades_speed_and_captures() -> None:
    """The Navion level at 1.25 Vs1 (34.4 m/s) 100 m up, full throttle, vertical speed 2.5 m/s engaged
    (law designed at the file's cruise trim, as on a take-off): it can climb only 2.0 m/s at 34 m/s (its
    trims at full power), so it accelerates first, the protection announced on and off. Measured at 50 Hz:
    no height lost, captured after 11.4 s, the CAS never under its start (34.2 m/s); with the protection
    as it was, 6.0 m lost and no capture in 60 s."""
    model = load_aircraft("navion")
    vs1 = stall_speed_mps(model, 100.0)
    t, h, climb, cas, notices = _vertical_speed_flight(
        "navion", 1.25 * vs1, 100.0, NAVION_TARGET, False, 60.0
    )
    captured = _captured_after_s(t, climb, NAVION_TARGET)
    print(
        f"navion low speed: from {1.25 * vs1:.1f} m/s, height lost {_height_lost_m(h):.2f} m, captured "
        f"after {captured:.1f} s, CAS min {cas.min():.1f} m/s, end {cas[-1]:.1f} m/s; {notices}"
    )
    assert _height_lost_m(h) < 1.0
    assert captured < 20.0
    assert cas.min() > PROTECTION_STALL_FACTOR * calibrated_airspeed_mps(vs1, isa(100.0))
    assert [n.split(" at ")[0].split(":")[0] for n in notices] == ["speed protection", "speed protection off"]
