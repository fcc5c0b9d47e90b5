"""Landing gear: drop onto the runway, rest, braking, steering, take-off roll, crash rules.

The aircraft run on their own (airframe.step, RK4 at 2 ms) on the flat runway d = 0; the gear data
are the C172's (JSBSim c172p contacts) and the Navion's (assumed, scaled from the C172).
"""

from __future__ import annotations

import itertools
import math
import re
import threading
import time
import uuid
from functools import cache
from importlib import resources
from types import SimpleNamespace

import pytest
import zenoh
from hypothesis import given, settings
from hypothesis import strategies as st

from simulator import airframe, bus, flare, messages
from simulator.aircraft import FixedWingModel, load_aircraft, parse_aircraft
from simulator.atmosphere import isa
from simulator.flaps import configured
from simulator.gear import (
    TYRE_DAMPING_TIME_S,
    V_STRIBECK_MPS,
    LandingGear,
    crash_reason,
    gear_forces,
    gear_reactions,
    leg_loads_n,
    point_height_m,
    rest_deflections,
    touchdown_leg,
    tyre_relaxation,
    tyre_states,
    with_gear_forces,
)
from simulator.messages import Controls
from simulator.rigid_body import (
    G0_MPS2,
    State,
    euler_to_quat,
    quat_to_euler,
    rk4_step,
    rotate_body_to_ned,
    rotate_ned_to_body,
)
from simulator.sim_node import SimConfig, SimNode
from simulator.trim import trim_straight_level

DT_S = 0.002
IDLE = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0)
DROP_M = 0.5


def _wheel_heights(model: FixedWingModel, x: State) -> list[float]:
    return [point_height_m(x, leg.position_body_m) for leg in model.gear.legs]


def _released(model: FixedWingModel) -> State:
    """At rest, level, the lowest wheel DROP_M above the runway."""
    lowest = max(leg.position_body_m[2] for leg in model.gear.legs)
    rigid = (0.0, 0.0, -(lowest + DROP_M), 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return rigid + rest_deflections(model.gear)


def _fly(
    model: FixedWingModel, x: State, controls: Controls, seconds: float, brake: float = 0.0
) -> list[State]:
    states = [x]
    for _ in range(round(seconds / DT_S)):
        x = airframe.step(model, x, controls, DT_S, brake=brake)
        states.append(x)
    return states


@cache
def _at_rest(name: str) -> State:
    model = load_aircraft(name)
    return _fly(model, _released(model), IDLE, 5.0)[-1]


@pytest.mark.parametrize("name", ["c172", "navion"])
def test_released_half_a_metre_above_the_runway_settles_without_bouncing(name: str) -> None:
    """Dropped from 0.5 m (touchdown at √(2 g 0.5) ≈ 3.1 m/s, about the FAR 23 design sink rate):
    after the first touchdown some wheel stays on the ground (no bounce into the air), after the
    deepest compression the CG never comes back up more than 2 cm above where it comes to rest, and
    within 1.5 s of the touchdown it
    is within 5 mm of rest and sinking or rising slower than 1 cm/s. The struts are overdamped
    (ζ ≈ 2 on the mains) as in JSBSim's c172p, so a rebound would be a bug."""
    model = load_aircraft(name)
    states = _fly(model, _released(model), IDLE, 5.0)
    touchdown = next(i for i, x in enumerate(states) if min(_wheel_heights(model, x)) < 0.0)
    rest_h = -states[-1][2]
    after = states[touchdown:]
    assert all(min(_wheel_heights(model, x)) < 0.0 for x in after)
    deepest = min(range(len(after)), key=lambda i: -after[i][2])
    assert max(-x[2] for x in after[deepest:]) - rest_h < 0.02
    settled = after[round(1.5 / DT_S)]
    assert abs(-settled[2] - rest_h) < 0.005
    assert abs(airframe.outputs(model, settled, IDLE).v_ned_mps[2]) < 0.01
    assert crash_reason(model.gear, states[touchdown - 1], states[touchdown], DT_S) == ""


def test_the_touchdown_is_found_once_at_the_step_the_first_wheel_meets_the_runway() -> None:
    """The drop above: ``touchdown_leg`` names a leg at the step its wheel goes below the runway with
    every wheel in the air before, and at no other step (the aircraft stays on its wheels); a wheel
    the flare's State-based height (simulator/flare.py) puts where the airframe's does."""
    model = load_aircraft("c172")
    states = _fly(model, _released(model), IDLE, 2.0)
    found = [
        (i, leg.name)
        for i, (x, x_next) in enumerate(itertools.pairwise(states), start=1)
        if (leg := touchdown_leg(model.gear, x, x_next)) is not None
    ]
    first = next(i for i, x in enumerate(states) if min(_wheel_heights(model, x)) <= 0.0)
    assert [i for i, _ in found] == [first]
    assert found[0][1] in {leg.name for leg in model.gear.legs}
    assert touchdown_leg(None, states[0], states[1]) is None
    tilted = states[0][:6] + euler_to_quat(0.05, 0.12, 0.3) + states[0][10:]
    seen = SimpleNamespace(position_ned_m=tilted[:3], q_body_to_ned=tilted[6:10])
    legs = tuple(leg.position_body_m for leg in model.gear.legs)
    pilot_flare = flare.Flare(5.0, legs, 0.0, 0.0, 36.0)
    assert pilot_flare.wheel_height_m(seen) == pytest.approx(min(_wheel_heights(model, tilted)), abs=1e-12)


@pytest.mark.parametrize("name", ["c172", "navion"])
def test_sits_at_rest_on_level_ground(name: str) -> None:
    """At rest the gear carries the weight (vertical forces sum to m g within 0.1 %), the nose wheel
    its share by the horizontal lever arms at the attitude it sits at (within 0.5 %), and 20 s later
    nothing has moved (1 mm, 1 mm/s)."""
    model = load_aircraft(name)
    x0 = _at_rest(name)
    fx, _fy, fz = gear_forces(model.gear, x0, 0.0, 0.0)[:3]
    theta = quat_to_euler(x0[6:10])[1]
    assert fx * math.sin(theta) - fz * math.cos(theta) == pytest.approx(model.mass_kg * G0_MPS2, rel=1e-3)
    (xn, _, zn), (xm, _, zm) = model.gear.legs[0].position_body_m, model.gear.legs[1].position_body_m
    nose = xn * math.cos(theta) + zn * math.sin(theta)
    main = xm * math.cos(theta) + zm * math.sin(theta)
    loads = leg_loads_n(model.gear, x0)
    assert loads[0] / sum(loads) == pytest.approx(-main / (nose - main), rel=5e-3)
    x1 = _fly(model, x0, IDLE, 20.0)[-1]
    assert math.dist(x0[:3], x1[:3]) < 1e-3
    assert max(abs(v) for v in x1[3:6]) < 1e-3


@pytest.mark.parametrize("name", ["c172", "navion"])
@pytest.mark.parametrize("rate_hz", [50, 100])
def test_rests_at_low_loop_rates(name: str, rate_hz: int) -> None:
    """At 50 and 100 Hz a step near the ground is split into RK4 substeps of at most
    ``GEAR_STEP_MAX_S`` (the struts' heave, up to 117 1/s, is the stiffest motion on the gear): 20 s
    at rest moves nothing (every velocity and rate below 1e-9), and a step in the air is one RK4 step
    still."""
    model, dt_s = load_aircraft(name), 1.0 / rate_hz
    x = _at_rest(name)
    for _ in range(20 * rate_hz):
        x = airframe.step(model, x, IDLE, dt_s)
    assert max(abs(v) for v in (*x[3:6], *x[10:13])) < 1e-9
    assert airframe._gear_substeps(model, x, dt_s) == math.ceil(dt_s / airframe.GEAR_STEP_MAX_S - 1e-9)
    aloft = (
        0.0,
        0.0,
        -100.0,
        50.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        *rest_deflections(model.gear),
    )
    assert airframe._gear_substeps(model, aloft, dt_s) == 1


def _rolling(name: str, speed_mps: float) -> State:
    x = list(_at_rest(name))
    theta = quat_to_euler(tuple(x[6:10]))[1]
    x[3], x[5] = speed_mps * math.cos(theta), speed_mps * math.sin(theta)
    return tuple(x)


def _stopping_distance_m(
    model: FixedWingModel, x: State, brake: float, limit_s: float
) -> tuple[float, float]:
    for tick, state in enumerate(_fly(model, x, IDLE, limit_s, brake=brake)):
        if math.hypot(state[3], state[5]) < 0.1:
            return state[0], tick * DT_S
    return math.inf, math.inf


def test_brakes_stop_the_c172_as_friction_predicts() -> None:
    """From 15 m/s on the runway, idle, full brakes: it stops within 10 % of the distance friction
    predicts, v²/(2 a) with a = g (μ_brake N_main + μ_roll N_nose)/W and the main wheels' load
    N_main = W l_nose/(l_nose + l_main + μ_brake h) (braking below the CG, h above the ground, moves
    load to the nose wheel); the rest is aerodynamic lift and drag (measured 42.0 m). Without brakes it
    is further along when the braked one stops, and 20 s later more than five times as far and still
    rolling."""
    model = load_aircraft("c172")
    legs = model.gear.legs
    x0 = _rolling("c172", 15.0)
    l_nose, l_main = legs[0].position_body_m[0], -legs[1].position_body_m[0]
    h = -x0[2]
    mu_b, mu_r = legs[1].braking_friction_nd, legs[0].rolling_friction_nd
    main_share = l_nose / (l_nose + l_main + mu_b * h)
    decel = G0_MPS2 * (mu_b * main_share + mu_r * (1.0 - main_share))
    v0 = 15.0
    expected = v0 * v0 / (2.0 * decel)
    braked, t_braked = _stopping_distance_m(model, _rolling("c172", v0), 1.0, 20.0)
    assert braked == pytest.approx(expected, rel=0.1)
    free = _fly(model, _rolling("c172", v0), IDLE, 20.0)
    assert free[round(t_braked / DT_S)][0] > braked
    assert free[-1][0] > 5.0 * braked and free[-1][3] > 0.1  # and still rolling


def test_pedals_steer_the_nose_wheel() -> None:
    """Taxiing at 5 m/s, positive rudder (left pedal, trailing edge left) turns the C172 left, and
    the turn radius is near the wheelbase over tan(steer angle) (within 25 %: the tyres slip)."""
    model = load_aircraft("c172")
    left = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=model.rudder_max_rad, throttle=0.25)
    x = _fly(model, _rolling("c172", 5.0), left, 6.0)[-1]
    yaw_rate = x[12]
    assert yaw_rate < 0.0
    speed = math.hypot(*x[3:6])
    wheelbase = model.gear.legs[0].position_body_m[0] - model.gear.legs[1].position_body_m[0]
    radius = speed / abs(yaw_rate)
    assert radius == pytest.approx(wheelbase / math.tan(model.gear.legs[0].steer_max_rad), rel=0.25)


def test_take_off_roll_lifts_off_near_the_expected_speed() -> None:
    """Full throttle from rest; at 26 m/s (50 KIAS) the pilot rotates, holding a 10° pitch
    attitude (elevator = 3 (θ − 10°) + q). The C172 lifts off (all wheels clear) at the speed where
    lift carries the weight, √(2 (W − T sin θ)/(ρ S CL)) at its lift-off α and elevator, in ground
    effect (28.3 m/s; 29.2 m/s without ground effect's lift) (within 3 %:
    the q̂ lift and the α̇ moment are not in that balance), between 27 and 34 m/s (the C172P handbook
    rotates at 55 KIAS = 28 m/s, recalled), never strikes its tail skid, and leaves the ground within
    500 m."""
    model = load_aircraft("c172")
    x = _at_rest("c172")
    tail = dict(model.gear.structure_body_m)["tail_skid"]
    lowest_tail = math.inf
    for _ in range(round(60.0 / DT_S)):
        theta = quat_to_euler(x[6:10])[1]
        rotate = math.hypot(*x[3:6]) > 26.0
        de = min(max(3.0 * (theta - math.radians(10.0)) + x[11], -0.4), 0.4) if rotate else 0.0
        controls = Controls(elevator_rad=de, aileron_rad=0.0, rudder_rad=0.0, throttle=1.0)
        x = airframe.step(model, x, controls, DT_S)
        lowest_tail = min(lowest_tail, point_height_m(x, tail))
        if min(_wheel_heights(model, x)) > 0.0:
            break
    else:
        pytest.fail("no lift-off within 60 s")
    out = airframe.outputs(model, x, controls)
    rho = isa(-x[2]).density_kgm3
    thrust = model.propeller.operating_point(1.0, rho, x[3])[1]
    effect = model.ground_effect  # the lift of α near the runway: JSBSim's kCLge (simulator/ground_effect.py)
    k_cl, _ = effect.factors(point_height_m(x, effect.reference_point_body_m) / model.span_m)
    assert k_cl > 1.05
    cl = k_cl * (model.cl0_nd + model.cl_alpha_per_rad * out.alpha_rad) + model.cl_de_per_rad * de
    theta = out.euler_rad[1]
    expected = math.sqrt(
        2.0 * (model.mass_kg * G0_MPS2 - thrust * math.sin(theta)) / (rho * model.wing_area_m2 * cl)
    )
    assert out.tas_mps == pytest.approx(expected, rel=0.03)
    assert 27.0 < out.tas_mps < 34.0
    assert lowest_tail > 0.0
    assert x[0] < 500.0


def test_crash_rules() -> None:
    """No gear: the CG below the runway is a crash. With gear: a wingtip below it, or a touchdown
    sinking faster than the limit; a touchdown below the limit is not."""
    c172 = load_aircraft("c172")
    gear = c172.gear
    level = (0.0, 0.0, -10.0, 50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert crash_reason(None, level, (*level[:2], 0.1, *level[3:]), DT_S).startswith("ground contact")
    assert crash_reason(gear, level, level, DT_S) == ""
    banked = (0.0, 0.0, -2.0, 50.0, 0.0, 0.0, *euler_to_quat(math.radians(40.0), 0.0, 0.0), 0.0, 0.0, 0.0)
    assert "right_wingtip struck the ground" in crash_reason(gear, banked, banked, DT_S)
    wheels_at = -max(leg.position_body_m[2] for leg in gear.legs)
    above, below = (0.0, 0.0, wheels_at - 0.001, *level[3:]), (0.0, 0.0, wheels_at + 0.001, *level[3:])
    fast_dt = 0.002 / (gear.max_sink_rate_mps * 1.1)  # sink slightly faster than the limit
    assert "touchdown on nose" in crash_reason(gear, above, below, fast_dt)
    assert crash_reason(gear, above, below, 0.002 / (gear.max_sink_rate_mps * 0.9)) == ""


def test_sim_node_freezes_a_crash_with_an_event(session: zenoh.Session) -> None:
    """Through the sim node on a real bus: the C172 trimmed at 30 m and pushed over by full forward
    stick hits the runway far beyond its sink-rate limit; the node freezes it with an Event."""
    run = f"crash-{uuid.uuid4().hex[:8]}"
    events: list[messages.Event] = []
    sub = session.declare_subscriber(
        bus.key(run, "events"), lambda s: events.append(messages.decode(s.payload.to_bytes(), messages.Event))
    )
    config = SimConfig(aircraft="c172", run=run, mode="fast", duration_s=15.0, rate_hz=200.0, altitude_m=30.0)
    node = SimNode(config, session)
    push = messages.PilotInput(t_ns=0, seq=0, stick_pitch=-1.0, source="test")
    session.put(bus.key(run, "pilot"), messages.encode(push))
    deadline = time.monotonic() + 5.0
    while node.inbox.latest is None and time.monotonic() < deadline:
        time.sleep(0.01)
    node.run(threading.Event())
    node.close()
    sub.undeclare()
    frozen = [e for e in events if e.kind == "airframe_frozen"]
    assert len(frozen) == 1
    assert frozen[0].text.startswith("crash:")
    assert "sink rate" in frozen[0].text or "struck the ground" in frozen[0].text


def test_wheel_brakes_from_the_pilot_hold_the_c172_against_power() -> None:
    """The pilot's brakes reach the wheels: on the C172's take-off scenario at 60 % power, through the
    sim's own Flight (controls_from_pilot, Flight.advance), full brakes hold it still: after 5 s for
    the tyres to take the thrust every velocity is below 1e-4 m/s and over the next 30 s it moves
    less than 1 mm (measured 4e-8 m/s and 2e-8 m; the old slip-ramp tyres crept at 2 cm/s). With the
    brakes off it rolls away, more than 5 m in the first 5 s (measured 10.8 m)."""
    from simulator.flight import Flight
    from simulator.scenario import load_scenario
    from simulator.sim_node import controls_from_pilot

    flight = Flight(load_scenario("c172-takeoff").config)

    def fly(x: State, controls: Controls, seconds: float) -> State:
        for tick in range(round(seconds / flight.dt_s)):
            x, frozen = flight.advance(x, controls, flight.air(tick * flight.dt_s, x, 0.0))
            assert not frozen
        return x

    x0 = flight.initial_state()
    for brake in (0.0, 1.0):
        pilot = messages.PilotInput(t_ns=0, seq=0, throttle=0.6, brake=brake)
        controls = controls_from_pilot(flight.model, flight.trim.controls, pilot)
        assert controls.brake == brake
        x5 = fly(x0, controls, 5.0)
        if brake == 0.0:
            assert math.dist(x0[:2], x5[:2]) > 5.0
            continue
        x35 = fly(x5, controls, 30.0)
        assert max(abs(v) for v in (*x5[3:6], *x35[3:6])) < 1e-4
        assert math.dist(x5[:3], x35[:3]) < 1e-3


def _on_a_slope(model: FixedWingModel, x: State, slope_rad: float, seconds: float) -> list[State]:
    """Flown at idle, brakes off, with gravity tilted by ``slope_rad`` about the body-y axis of the
    heading (north): the runway becomes a slope falling to the north, the aircraft facing downhill
    (gravity's part along the runway, g sin s, pulls it north; the part into it is g cos s). Facing
    downhill, so that it rolls forward: the derivative model's aerodynamics are linear in α, which
    makes no sense in the air from behind (α near 180°)."""
    rates = airframe.dynamics(model).rates
    tilt = (G0_MPS2 * math.sin(slope_rad), 0.0, G0_MPS2 * (math.cos(slope_rad) - 1.0))

    def f(s: State) -> State:
        r = rates(s, 0.0, 0.0, 0.0, 0.0)
        du, dv, dw = rotate_ned_to_body(s[6:10], tilt)
        return (*r[:3], r[3] + du, r[4] + dv, r[5] + dw, *r[6:])

    states = [x]
    for _ in range(round(seconds / DT_S)):
        x = rk4_step(f, x, DT_S)
        states.append(x)
    return states


def test_parked_on_a_slope_it_holds_below_the_friction_angle_and_rolls_above() -> None:
    """The C172 parked, brakes off, on a slope (tilted gravity): every wheel's rolling friction holds
    up to the static s μ_roll N (s = static_friction_factor_nd, 1.25 × 0.02) and the legs' loads sum
    to W cos(slope) whatever their shares, so it holds while tan(slope) < s μ_roll (1.43°). At 0.9 of
    that tangent it stands still (after 5 s, velocities below 1e-4 m/s, 1 mm over the next 5 s;
    measured 1e-7 m/s). At 1.1 of it it rolls away downhill, faster than 0.3 m/s after 10 s, and
    accelerates in the last second at g (sin s − μ(v) cos s), μ(v) the friction falling from the
    static to the kinetic value over ``V_STRIBECK_MPS`` (at the second's mean speed, 0.55 m/s, 0.7 %
    above the kinetic μ_roll; within 2 %: the aerodynamic drag is left out). Measured 0.072 m/s²."""
    model = load_aircraft("c172")
    legs = model.gear.legs
    friction = legs[0].static_friction_factor_nd * legs[0].rolling_friction_nd
    assert all(leg.static_friction_factor_nd * leg.rolling_friction_nd == friction for leg in legs)
    hold = _on_a_slope(model, _at_rest("c172"), math.atan(0.9 * friction), 10.0)
    half = len(hold) // 2
    assert max(abs(v) for x in (hold[half], hold[-1]) for v in x[3:6]) < 1e-4
    assert math.dist(hold[half][:3], hold[-1][:3]) < 1e-3
    slope = math.atan(1.1 * friction)
    rolls = _on_a_slope(model, _at_rest("c172"), slope, 10.0)
    v9, v10 = rolls[-1 - round(1.0 / DT_S)][3], rolls[-1][3]
    assert v10 > 0.3
    falls = (legs[0].static_friction_factor_nd - 1.0) / (1.0 + (0.5 * (v9 + v10) / V_STRIBECK_MPS) ** 2)
    mu = legs[0].rolling_friction_nd * (1.0 + falls)
    assert v10 - v9 == pytest.approx(G0_MPS2 * (math.sin(slope) - mu * math.cos(slope)), rel=0.02)


def test_tyre_deflections_relax_in_the_air() -> None:
    """Off the ground the tyres' deflections relax at k_t/c_t (1/``TYRE_DAMPING_TIME_S`` = 10 1/s for
    the C172's): at 100 m with 1 cm on every tyre the rates are −(k_t/c_t) z exactly, and after 1 s
    each is z0 e^(−k_t t/c_t) (within 1e-6, RK4 at 2 ms on a 10 1/s decay is good to 1e-12)."""
    model = load_aircraft("c172")
    gear = model.gear
    x = (0.0, 0.0, -100.0, 50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *(0.01,) * (2 * len(gear.legs)))
    trim = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.5)
    rates = airframe.derivatives(model, x, trim)[13:]
    expected = [-0.01 * leg.tyre_stiffness_npm / leg.tyre_damping_nspm for leg in gear.legs for _ in "xy"]
    assert rates == pytest.approx(expected, rel=1e-12)
    x1 = _fly(model, x, trim, 1.0)[-1]
    for leg, z in zip(gear.legs, tyre_states(gear, x1), strict=True):
        decayed = 0.01 * math.exp(-leg.tyre_stiffness_npm / leg.tyre_damping_nspm)
        assert z == pytest.approx((decayed, decayed), rel=1e-6)


_SMALL = st.floats(-0.2, 0.2)
C172_GEAR = load_aircraft("c172").gear


@settings(max_examples=100, deadline=None)
@given(
    d=st.floats(-1.6, -1.0),
    attitude=st.tuples(_SMALL, _SMALL, st.floats(-math.pi, math.pi)),
    velocity=st.tuples(st.floats(-8.0, 8.0), st.floats(-3.0, 3.0), st.floats(-2.0, 2.0)),
    rates=st.tuples(_SMALL, _SMALL, _SMALL),
    deflection=st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1)),
    steer=st.floats(-1.0, 1.0),
    brake=st.floats(0.0, 1.0),
)
def test_a_tyre_never_pulls_harder_than_its_friction_allows(
    d: float, attitude: tuple, velocity: tuple, rates: tuple, deflection: tuple, steer: float, brake: float
) -> None:
    """Any C172 leg, anywhere near the runway, at any deflection, slip, steering and braking: the
    forces and deflection rates are finite, and the horizontal (friction) force is within the
    static limit s N sqrt(μ_x² + μ_y²) (1e-9 relative), N the leg's vertical force: the tyre holds
    by its deflection but never beyond what friction gives, whatever the deflection is."""
    for leg in C172_GEAR.legs:
        x = (0.0, 0.0, d, *velocity, *euler_to_quat(*attitude), *rates, *deflection)
        out = gear_reactions(LandingGear(legs=(leg,)), x, steer, brake)
        assert all(math.isfinite(v) for v in out)
        f_n, f_e, f_d = rotate_body_to_ned(x[6:10], out[:3])
        mu_x = leg.rolling_friction_nd + brake * (leg.braking_friction_nd - leg.rolling_friction_nd)
        limit = leg.static_friction_factor_nd * -f_d * math.hypot(mu_x, leg.side_friction_nd)
        assert f_d <= 0.0
        assert math.hypot(f_n, f_e) <= limit * (1.0 + 1e-9) + 1e-9


def test_tyre_keys_are_optional_with_documented_defaults() -> None:
    """A [gear.<leg>] table without the tyre keys gets the defaults: the strut's stiffness,
    ``TYRE_DAMPING_TIME_S`` times that, static friction equal to the kinetic (factor 1)."""
    text = resources.files("simulator").joinpath("data", "aircraft", "c172.toml").read_text(encoding="utf-8")
    bare = re.sub(
        r"^(tyre_stiffness_npm|tyre_damping_nspm|static_friction_factor_nd) = .*\n", "", text, flags=re.M
    )
    assert bare != text
    for leg in parse_aircraft(bare, source="bare.toml", key="c172").gear.legs:
        assert leg.tyre_stiffness_npm == leg.stiffness_npm
        assert leg.tyre_damping_nspm == TYRE_DAMPING_TIME_S * leg.stiffness_npm
        assert leg.static_friction_factor_nd == 1.0


def test_far_from_the_ground_the_tyres_only_relax() -> None:
    """with_gear_forces above GEAR_REACH_M: the forces unchanged and the tyres' relaxation rates, the
    state's own zero deflections (the same tuple values) when relaxed."""
    gear = C172_GEAR
    forces = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    relaxed = (0.0, 0.0, -50.0, 50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) + (0.0,) * 6
    deflected = (*relaxed[:13], 0.01, -0.02, 0.0, 0.03, 0.0, 0.0)
    assert with_gear_forces(gear, relaxed, forces, 0.0, 0.0) == (*forces, *(0.0,) * 6)
    rates = with_gear_forces(gear, deflected, forces, 0.0, 0.0)
    assert rates == (*forces, *tyre_relaxation(gear, deflected))
    assert rates[6] == pytest.approx(-0.01 * gear.legs[0].tyre_stiffness_npm / gear.legs[0].tyre_damping_nspm)


def test_the_flare_knows_the_tail_strike_attitude_and_the_angle_of_no_lift() -> None:
    """The C172's tail skid touches at 10.26° with its mains on the runway (struts extended: atan of
    0.597 m over 3.297 m); the angle of attack of no lift from two trims is −2.8° with the flaps up and
    −6.6° at 30° (CL0/CLα alone: −2.7° and −6.5°; the trim elevator's lift adds to it), and at 0.7 of
    the trim speed the weight asks the α that CL ∝ α − α0 gives within 0.3° (measured 0.29° and 0.25°:
    the trim elevator's lift, in the slipstream, does not follow 1/V² exactly)."""
    model = load_aircraft("c172")
    assert math.degrees(flare.tail_strike_pitch_rad(model.gear)) == pytest.approx(10.26, abs=0.01)
    for flaps_deg, expected_deg in ((0.0, -2.8), (30.0, -6.6)):
        flapped = configured(model, flaps_deg)
        start = trim_straight_level(flapped, 100.0, 33.4)
        alpha0 = flare.zero_lift_alpha_rad(flapped, start)
        assert math.degrees(alpha0) == pytest.approx(expected_deg, abs=0.1)
        slow = trim_straight_level(flapped, 100.0, 0.7 * 33.4).alpha_rad
        predicted = alpha0 + (start.alpha_rad - alpha0) / 0.7**2
        assert math.degrees(predicted) == pytest.approx(math.degrees(slow), abs=0.3)
