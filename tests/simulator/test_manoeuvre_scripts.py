"""The shipped standard-manoeuvre scripts fly their scenarios as they say: the C172 takes off and climbs
away on the runway heading, and flies the ILS to the decision height and goes around (real SimNode on a
real Zenoh session, the scenario's own start, wind and turbulence)."""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import accumulate

import zenoh

from simulator.messages import Event, State
from simulator.scenario import load_scenario
from tests.helpers import fly_and_collect

FT_M = 0.3048


def fly(
    session: zenoh.Session, scenario: str, script: str, duration_s: float, rate_hz: float
) -> tuple[list, list]:
    """The scenario flown by the script at ``rate_hz`` (below the scenarios' 500 Hz to keep the suite
    quick: the autopilot is designed for the loop step and the gear substeps at 2.5 ms)."""
    config = replace(load_scenario(scenario).config, run=script, mode="fast", pilot=script)
    config = replace(config, duration_s=duration_s, rate_hz=rate_hz)
    summary, got = fly_and_collect(session, config, {"state": State, "events": Event})
    assert summary.ticks == round(duration_s * config.rate_hz)
    return got["state"], got["events"]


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
    assert all(abs(math.degrees(s.euler_rad[0])) < 2.0 for s in airborne)  # wings level
    assert abs(math.degrees(states[-1].euler_rad[2]) % 360.0 - 340.0) < 1.0  # on the runway heading
    final_climb = [-s.v_ned_mps[2] for s in states[-1000:]]  # the last 5 s
    # 700 ft/min, accelerating at full power (measured 3.78 m/s: the vertical-speed loop follows the
    # accelerating climb's ramp 0.2 m/s behind)
    assert abs(sum(final_climb) / len(final_climb) - 3.56) < 0.4
    kinds = [e.kind for e in events]
    assert kinds.count("autopilot") == 1 and "crash" not in kinds  # vertical speed from 10 m, nothing else


def test_approach_flies_the_glide_slope_to_200_ft_and_goes_around(session: zenoh.Session) -> None:
    states, events = fly(session, "c172-turbulent-approach", "approach", 240.0, 100.0)
    go_around = next(e for e in events if e.kind == "autopilot" and "pitch_hold" in e.text)
    on_slope = [s for s in states if 10e9 < s.t_ns < go_around.t_ns]
    aim_m, slope = 300.0, math.tan(math.radians(3.0))
    deviations = [-s.position_ned_m[2] - (aim_m - s.position_ned_m[0]) * slope for s in on_slope]
    assert max(abs(d) for d in deviations) < 15.0  # moderate turbulence, a 3 m/s gust at 30 s
    assert math.sqrt(sum(d * d for d in deviations) / len(deviations)) < 5.0
    at_decision = next(s for s in states if s.t_ns >= go_around.t_ns)
    assert abs(-at_decision.position_ned_m[2] - 200.0 * FT_M) < 1.0
    lowest = min(-s.position_ned_m[2] for s in states)
    assert lowest > 150.0 * FT_M  # the go-around loses less than 50 ft
    assert -states[-1].position_ned_m[2] > 200.0 * FT_M + 30.0
    assert "crash" not in [e.kind for e in events]
