"""The DAVE-ML F-16 on its landing gear (JSBSim's f16 contacts about our CG, f16.toml): drop onto the
runway, rest, braking, steering, a take-off roll at military power, a heavy touchdown; its ground trim
and the f16-takeoff scenario.

The airframe runs on its own (airframe.step, RK4 at 2 ms unless a test says otherwise) on the flat
runway d = 0. The F-16's idle thrust (1060 lbf at PLA 0) is more than its rolling friction, static
or kinetic, so at idle it rolls unless braked; braked, its tyres deflect until they carry the thrust
and it stands still.
"""

from __future__ import annotations

import math
from functools import cache
from importlib import resources

import pytest
from scipy.optimize import brentq, fsolve

from simulator import airframe, cli
from simulator.aircraft import load_aircraft, parse_aircraft
from simulator.atmosphere import isa
from simulator.gear import crash_reason, gear_forces, leg_loads_n, point_height_m, tyre_states
from simulator.messages import Controls
from simulator.rigid_body import G0_MPS2, State, euler_to_quat, quat_to_euler
from simulator.scenario import load_scenario
from simulator.trim import trim_on_ground

F16 = load_aircraft("f16")
GEAR = F16.gear
W_N = F16.mass_kg * G0_MPS2
DT_S = 0.002
IDLE = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0)
MILITARY = 0.5
"""Throttle for military power: PLA 50 % (F16_control.dml's gearing, f16.toml)."""
DROP_M = 0.5
NOSE, LEFT, RIGHT = GEAR.legs


def _fly(x: State, controls: Controls, seconds: float, brake: float = 0.0, dt_s: float = DT_S) -> list[State]:
    states = [x]
    for _ in range(round(seconds / dt_s)):
        x = airframe.step(F16, x, controls, dt_s, brake=brake)
        states.append(x)
    return states


def _wheel_heights(x: State) -> list[float]:
    return [point_height_m(x, leg.position_body_m) for leg in GEAR.legs]


def _leg_load_n(leg_index: int, x: State) -> float:
    """Strut force on one wheel (N, up positive)."""
    return leg_loads_n(GEAR, x)[leg_index]


def _idle_thrust_n(x: State) -> float:
    return F16.propulsion_forces(x, math.hypot(*x[3:6]) / isa(-x[2]).speed_of_sound_mps)[0]


@cache
def _rest() -> State:
    return trim_on_ground(F16).state


def _rolling(speed_mps: float) -> State:
    x = list(_rest())
    theta = quat_to_euler(tuple(x[6:10]))[1]
    x[3], x[5] = speed_mps * math.cos(theta), speed_mps * math.sin(theta)
    return tuple(x)


def test_ground_trim_rests_on_the_struts() -> None:
    """``flightloop trim f16 --ground``: the struts carry the weight (load factor cos θ to 1e-4, the
    rest the idle thrust's share along body z), every rate but u̇ below 1e-6, and u̇ = T_idle/m (the
    thrust the tyres cannot oppose at rest, 0.51 m/s², under the 3.4 m/s² full brakes hold); the
    specific force (outputs, with the gear's force) is the struts' push and the thrust."""
    result = trim_on_ground(F16)
    x = result.state
    rates = airframe.derivatives(F16, x, IDLE)
    assert max(abs(v) for i, v in enumerate(rates) if i != 3) < 1e-6
    assert rates[3] == pytest.approx(_idle_thrust_n(x) / F16.mass_kg, rel=1e-6)
    assert result.load_factor == pytest.approx(math.cos(result.theta_rad), abs=1e-4)
    assert all(h < 0.0 for h in _wheel_heights(x))
    assert abs(result.phi_rad) < 1e-9
    # the accelerometer at rest: the struts' push up and the idle thrust forward
    sfx, _sfy, sfz = airframe.outputs(F16, x, IDLE).specific_force_body_mps2
    assert sfz == pytest.approx(-result.load_factor * G0_MPS2, rel=1e-9)
    assert sfx == pytest.approx(rates[3] + G0_MPS2 * math.sin(result.theta_rad), rel=1e-6)


def test_trim_command_on_the_ground(capsys: pytest.CaptureFixture) -> None:
    assert cli.main(["trim", "f16", "--ground"]) == 0
    out = capsys.readouterr().out
    assert "at rest on the ground" in out and "height_cg" in out


def test_released_half_a_metre_above_the_runway_settles_without_bouncing() -> None:
    """Dropped level from 0.5 m (touchdown at √(2 g 0.5) = 3.1 m/s, below the 4 m/s crash limit),
    brakes on: after the first touchdown some wheel stays on the ground, after the deepest compression
    the CG never rises more than 2 cm above where it comes to rest, within 1.5 s of the touchdown it is
    within 5 mm of rest and sinking or rising slower than 1 cm/s, and it comes to rest near the ground
    trim's height and pitch (3 mm, 0.3°; measured 1.9 mm lower, 0.21° more nose down: the braked tyres
    hold the idle thrust h = 1.85 m below the CG, which moves T h / wheelbase = 2.4 kN onto the nose
    wheel, whose strut then gives 10 mm: 1.6 mm and 0.19° by that estimate). JSBSim's struts are just
    over critically damped (ζ 1.13 nose, 1.32 mains per leg), so a rebound would be a bug."""
    lowest = max(leg.position_body_m[2] for leg in GEAR.legs)
    released = (0.0, 0.0, -(lowest + DROP_M), 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    states = _fly(released + F16.equilibrium_extra(0.0, 0.0, 0.0, 0.0), IDLE, 5.0, brake=1.0)
    touchdown = next(i for i, x in enumerate(states) if min(_wheel_heights(x)) < 0.0)
    rest_h = -states[-1][2]
    after = states[touchdown:]
    assert all(min(_wheel_heights(x)) < 0.0 for x in after)
    deepest = min(range(len(after)), key=lambda i: -after[i][2])
    assert max(-x[2] for x in after[deepest:]) - rest_h < 0.02
    settled = after[round(1.5 / DT_S)]
    assert abs(-settled[2] - rest_h) < 0.005
    assert abs(airframe.outputs(F16, settled, IDLE).v_ned_mps[2]) < 0.01
    assert crash_reason(GEAR, states[touchdown - 1], states[touchdown], DT_S) == ""
    pitch = quat_to_euler(states[-1][6:10])[1]
    assert rest_h == pytest.approx(-_rest()[2], abs=3e-3)
    assert math.degrees(pitch) == pytest.approx(math.degrees(quat_to_euler(_rest()[6:10])[1]), abs=0.3)


@pytest.mark.parametrize("rate_hz", [100, 500])
def test_sits_at_rest_braked(rate_hz: int) -> None:
    """At the ground trim the gear carries the weight (vertical forces sum to W within 0.1 %) and the
    nose wheel its share by the horizontal lever arms at the attitude it sits at (within 0.5 %).
    Braked at idle, after 5 s for the tyres to take the idle thrust, 30 s more at 100 Hz (RK4
    substeps near the ground) and at 500 Hz: it stands still, every velocity below 1e-4 m/s and the
    rates below 1e-6 rad/s (measured 5e-8 m/s after 5 s, 4e-14 after 35 s), nothing moves more than
    1 mm (measured 2e-8 m), and the tyres' deflections along the wheels carry the thrust's horizontal
    part, Σ k_t z_x = T_idle cos θ (within 1e-6: what is left is the settling), well inside the
    static friction: the thrust is 15 % of what the brakes hold."""
    x0 = _rest()
    fx, _fy, fz = gear_forces(GEAR, x0, 0.0, 0.0)[:3]
    theta = quat_to_euler(x0[6:10])[1]
    assert fx * math.sin(theta) - fz * math.cos(theta) == pytest.approx(W_N, rel=1e-3)
    (xn, _, zn), (xm, _, zm) = NOSE.position_body_m, LEFT.position_body_m
    nose = xn * math.cos(theta) + zn * math.sin(theta)
    main = xm * math.cos(theta) + zm * math.sin(theta)
    assert _leg_load_n(0, x0) / -fz == pytest.approx(-main / (nose - main), rel=5e-3)
    dt_s = 1.0 / rate_hz
    x1 = _fly(x0, IDLE, 5.0, brake=1.0, dt_s=dt_s)[-1]
    x2 = _fly(x1, IDLE, 30.0, brake=1.0, dt_s=dt_s)[-1]
    for x in (x1, x2):
        assert max(abs(v) for v in x[3:6]) < 1e-4
        assert max(abs(v) for v in x[10:13]) < 1e-6
    assert math.dist(x1[:3], x2[:3]) < 1e-3
    held = sum(leg.tyre_stiffness_npm * z[0] for leg, z in zip(GEAR.legs, tyre_states(GEAR, x2), strict=True))
    theta = quat_to_euler(x2[6:10])[1]
    assert held == pytest.approx(_idle_thrust_n(x2) * math.cos(theta), rel=1e-6)
    brakes = (
        LEFT.static_friction_factor_nd * LEFT.braking_friction_nd * (_leg_load_n(1, x2) + _leg_load_n(2, x2))
    )
    assert _idle_thrust_n(x2) < 0.2 * brakes


def test_released_from_the_brakes_it_rolls_away() -> None:
    """Held on the brakes at idle for 5 s, then released: the idle thrust is more than the static
    rolling friction (1.25 × 0.02 × W, 2.3 kN against 4.7 kN), so it rolls away, and from 1 s after
    the release (the tyres' deflections let go within 0.2 s) accelerates at (T cos θ − μ_roll W)/m,
    the kinetic rolling friction's (within 5 %: the nose-down pitch of the thrust's moment and the
    aerodynamic drag are left out). Measured 0.307 m/s² against 0.306."""
    held = _fly(_rest(), IDLE, 5.0, brake=1.0)[-1]
    states = _fly(held, IDLE, 5.0)
    assert math.dist(held[:3], states[-1][:3]) > 2.0
    one_s = round(1.0 / DT_S)
    accel = (states[-1][3] - states[one_s][3]) / 4.0
    theta = quat_to_euler(states[-1][6:10])[1]
    expected = (_idle_thrust_n(states[-1]) * math.cos(theta) - NOSE.rolling_friction_nd * W_N) / F16.mass_kg
    assert accel == pytest.approx(expected, rel=0.05)


def _stopping_distance_m(x: State, brake: float, limit_s: float) -> float:
    for state in _fly(x, IDLE, limit_s, brake=brake):
        if math.hypot(state[3], state[5]) < 0.1:
            return state[0]
    return math.inf


def test_brakes_stop_it_as_friction_predicts() -> None:
    """From 30 m/s on the runway, idle, full brakes: it stops within 5 % of the distance friction
    predicts, v²/(2 a), a = (μ_brake N_mains + μ_roll N_nose − T_idle)/m, the loads from the pitch
    balance about the CG with the friction acting h below it (braking moves load to the nose wheel):
    N_nose l_nose − N_mains l_mains = h F, N_nose + N_mains = W. The rest is aerodynamic lift and drag
    (measured 200.7 m against 193.7 m). Without brakes the idle thrust, more than the rolling
    friction, speeds it up."""
    v0 = 30.0
    x0 = _rolling(v0)
    l_nose, l_main, h = NOSE.position_body_m[0], -LEFT.position_body_m[0], -x0[2]
    mu_b, mu_r = LEFT.braking_friction_nd, NOSE.rolling_friction_nd
    # N_n l_n − (W − N_n) l_m = h (μ_b (W − N_n) + μ_r N_n)
    n_nose = W_N * (l_main + h * mu_b) / (l_nose + l_main + h * (mu_b - mu_r))
    friction = mu_b * (W_N - n_nose) + mu_r * n_nose
    decel = (friction - _idle_thrust_n(x0)) / F16.mass_kg
    expected = v0 * v0 / (2.0 * decel)
    braked = _stopping_distance_m(x0, 1.0, 30.0)
    assert braked == pytest.approx(expected, rel=0.05)
    free = _fly(x0, IDLE, 10.0)[-1]
    assert free[3] > v0


def test_pedals_steer_the_nose_wheel() -> None:
    """Taxiing at 5 m/s, half left pedal (positive rudder, nose wheel 16° left): it turns left, and
    the turn radius is near the wheelbase over tan(16°), 12.5 m (within 5 %, measured 0.9 % more:
    the tyres slip); the
    right pedal turns it right as much."""
    half = 0.5 * F16.rudder_max_rad
    wheelbase = NOSE.position_body_m[0] - LEFT.position_body_m[0]
    for sign in (1.0, -1.0):
        controls = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=sign * half, throttle=0.0)
        x = _fly(_rolling(5.0), controls, 6.0, brake=0.1)[-1]
        yaw_rate = x[12]
        assert yaw_rate * sign < 0.0
        radius = math.hypot(*x[3:6]) / abs(yaw_rate)
        assert radius == pytest.approx(wheelbase / math.tan(0.5 * NOSE.steer_max_rad), rel=0.05)


ROTATE_MPS = 80.0
PITCH_TARGET_RAD = math.radians(10.0)


def _nose_lift_speed_mps() -> float:
    """The speed at which full aft elevator at military power takes the last of the weight off the
    nose wheel: the pitch acceleration is zero with the nose wheel just touching (height 0) and no
    vertical acceleration, the mains carrying the rest (quasi-static, from the airframe's own rates)."""
    de = -F16.elevator_max_rad
    controls = Controls(elevator_rad=de, aileron_rad=0.0, rudder_rad=0.0, throttle=MILITARY)
    extra = F16.equilibrium_extra(de, 0.0, 0.0, MILITARY)

    def on_the_mains(speed: float) -> State:
        def state(d: float, theta: float) -> State:
            v = (speed * math.cos(theta), 0.0, speed * math.sin(theta))
            return (0.0, 0.0, d, *v, *euler_to_quat(0.0, theta, 0.0), 0.0, 0.0, 0.0, *extra)

        def equations(z: list[float]) -> list[float]:
            x = state(*z)
            rates = airframe.derivatives(F16, x, controls)
            theta = z[1]
            return [
                point_height_m(x, NOSE.position_body_m),
                -math.sin(theta) * rates[3] + math.cos(theta) * rates[5],
            ]

        return state(*fsolve(equations, [_rest()[2], 0.0], xtol=1e-12))

    return brentq(lambda v: airframe.derivatives(F16, on_the_mains(v), controls)[11], 70.0, 120.0)


def test_take_off_roll_at_military_power_lifts_off_near_the_expected_speed() -> None:
    """Military power (PLA 50 %) from rest, brakes off; from 80 m/s the pilot pulls to hold 10° pitch
    (elevator = 3 (θ − 10°) + 1.5 q, clipped to full travel, which it is until the nose wheel lifts:
    at our CG, 25 % MAC, the weight's moment about the mains is 105 kN·m).

    The nose wheel leaves the runway where full aft elevator balances the weight about the mains
    (:func:`_nose_lift_speed_mps`, 95.0 m/s; within 3 %, measured 96.2: the pitch inertia and the
    nose strut's extension take a few tenths of a second while the speed grows at 5 m/s²). The
    aircraft leaves the ground (all wheels clear) at the speed where the aero data's lift at the
    lift-off α and elevator, with the thrust's share, carries the weight:
    √(2 (W − T sin α)/(ρ S CL)), CL from the DAVE-ML tables at zero body rates (within 3 %, measured
    0.9 %: the pitch rate's lift and the upward acceleration at lift-off are not in that balance).
    Measured: lift-off at 103.9 m/s, α 6.4°, after 1016 m and 21.3 s. No structure point touches the
    runway, and the roll is shorter than the 3000 m runway of the f16-takeoff scenario. In the air the
    tyres' deflections relax: 1.5 s after lift-off each is below 1e-6 m (37 µm along the mains at
    lift-off, the struts unloading them first; k_t/c_t = 10 1/s, e^-15 of a centimetre is 3e-9 m)."""
    x = _rest()
    structure = dict(GEAR.structure_body_m)
    lowest = math.inf
    controls = IDLE
    nose_lift_mps = math.nan
    for _ in range(round(60.0 / DT_S)):
        theta = quat_to_euler(x[6:10])[1]
        speed = math.hypot(*x[3:6])
        de = 0.0
        if speed > ROTATE_MPS:
            de = min(
                max(3.0 * (theta - PITCH_TARGET_RAD) + 1.5 * x[11], -F16.elevator_max_rad),
                F16.elevator_max_rad,
            )
        controls = Controls(elevator_rad=de, aileron_rad=0.0, rudder_rad=0.0, throttle=MILITARY)
        x = airframe.step(F16, x, controls, DT_S)
        lowest = min(lowest, *(point_height_m(x, p) for p in structure.values()))
        if math.isnan(nose_lift_mps) and point_height_m(x, NOSE.position_body_m) > 0.0:
            nose_lift_mps = speed
        if min(_wheel_heights(x)) > 0.0:
            break
    else:
        pytest.fail("no lift-off within 60 s")
    assert nose_lift_mps == pytest.approx(_nose_lift_speed_mps(), rel=0.03)
    out = airframe.outputs(F16, x, controls)
    static = (*x[:10], 0.0, 0.0, 0.0, *x[13:])
    fx, _fy, fz = airframe.outputs(F16, static, controls).force_aero_body_n
    alpha = out.alpha_rad
    cl = (fx * math.sin(alpha) - fz * math.cos(alpha)) / (out.qbar_pa * F16.wing_area_m2)
    rho = isa(-x[2]).density_kgm3
    thrust = out.force_propulsion_body_n[0]
    expected = math.sqrt(2.0 * (W_N - thrust * math.sin(alpha)) / (rho * F16.wing_area_m2 * cl))
    assert out.tas_mps == pytest.approx(expected, rel=0.03)
    assert lowest > 0.0
    assert x[0] < 3000.0
    aloft = _fly(x, controls, 1.5)[-1]
    assert max(abs(z) for leg in tyre_states(GEAR, aloft) for z in leg) < 1e-6


def test_a_heavy_touchdown_is_a_crash_and_a_firm_one_is_not() -> None:
    """Descending at 80 m/s, 6° nose up, onto the runway: at 5 m/s sink the touchdown is a crash named
    on a main wheel (limit 4 m/s); at 2 m/s it is not, the aircraft stays on its wheels for 2 s with
    no structure point touching."""

    def approach(sink_mps: float) -> State:
        theta = math.radians(6.0)
        q = euler_to_quat(0.0, theta, 0.0)
        # NED velocity (80, 0, sink) in body axes at pitch θ, wings level
        u = 80.0 * math.cos(theta) - sink_mps * math.sin(theta)
        w = 80.0 * math.sin(theta) + sink_mps * math.cos(theta)
        x = (0.0, 0.0, 0.0, u, 0.0, w, *q, 0.0, 0.0, 0.0, *F16.equilibrium_extra(0.0, 0.0, 0.0, 0.1))
        lowest = min(_wheel_heights(x))
        return (0.0, 0.0, lowest - 0.2, *x[3:])  # the lowest wheel 0.2 m up

    def touchdown(sink_mps: float) -> tuple[str, list[State]]:
        x = approach(sink_mps)
        states = [x]
        controls = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.1)
        for _ in range(round(2.0 / DT_S)):
            x_next = airframe.step(F16, x, controls, DT_S)
            reason = crash_reason(GEAR, x, x_next, DT_S)
            if reason:
                return reason, states
            x = x_next
            states.append(x)
        return "", states

    reason, _ = touchdown(5.0)
    assert "crash: touchdown on" in reason and "main" in reason and "limit 4 m/s" in reason
    reason, states = touchdown(2.0)
    assert reason == ""
    first = next(i for i, x in enumerate(states) if min(_wheel_heights(x)) < 0.0)
    assert all(min(_wheel_heights(x)) < 0.05 for x in states[first:])


def test_the_takeoff_scenario_starts_at_rest_on_the_gear() -> None:
    """f16-takeoff: on the runway at the ground trim, heading 050, idle: the airframe flies it (10 s,
    the idle thrust rolling it forward along the heading at about T/m − μ_roll g)."""
    scenario = load_scenario("f16-takeoff")
    start = scenario.config.start
    assert start.state[2] == pytest.approx(_rest()[2], abs=1e-9)
    assert math.degrees(quat_to_euler(start.state[6:10])[2]) == pytest.approx(50.0, abs=1e-9)
    states = _fly(start.state, start.controls, 10.0)
    end = states[-1]
    assert all(max(_wheel_heights(x)) < 0.0 for x in states)
    along = math.hypot(end[0], end[1])
    assert math.degrees(math.atan2(end[1], end[0])) == pytest.approx(50.0, abs=0.1)
    accel = 2.0 * along / 100.0
    assert accel == pytest.approx(
        (_idle_thrust_n(end) - NOSE.rolling_friction_nd * W_N) / F16.mass_kg, rel=0.1
    )


F16_TOML = resources.files("simulator").joinpath("data", "aircraft", "f16.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ("stiffness_npm = 251744.83", "stiffness_npm = -1.0"),
            r"\[gear.nose\] gear leg 'nose': stiffness_npm",
        ),
        (
            ("damping_nspm = 62024.09", "damping_nspm = 'soft'"),
            r"key gear.nose.damping_nspm must be a finite",
        ),
        (("[structure.radome]\nx_m", "[structure.radome]\nw_m"), r"unknown key\(s\) structure.radome.w_m"),
        (
            ("static_friction_factor_nd = 1.25", "static_friction_factor_nd = 0.8"),
            r"\[gear.nose\] gear leg 'nose': static_friction_factor_nd must be ≥ 1",
        ),
        (
            ("tyre_damping_nspm = 25174.483", "tyre_damping_nspm = 0.0"),
            r"\[gear.nose\] gear leg 'nose': tyre_damping_nspm must be positive",
        ),
        (
            ("max_sink_rate_mps = 4.0", "max_sink_rate_mps = 0.0"),
            r"ground.max_sink_rate_mps must be positive",
        ),
    ],
)
def test_a_malformed_gear_table_in_a_daveml_file_names_the_file_and_key(
    edit: tuple[str, str], message: str
) -> None:
    assert edit[0] in F16_TOML
    with pytest.raises(ValueError, match=r"aircraft file 'f16-bad.toml'.*" + message):
        parse_aircraft(F16_TOML.replace(*edit, 1), source="f16-bad.toml", key="f16")


def test_structure_without_gear_is_refused_in_a_daveml_file() -> None:
    legs = F16_TOML[F16_TOML.index("[gear.nose]") : F16_TOML.index("[structure.left_wingtip]")]
    with pytest.raises(ValueError, match=r"'f16-bad.toml': \[structure\] and \[ground\] need \[gear\]"):
        parse_aircraft(F16_TOML.replace(legs, ""), source="f16-bad.toml", key="f16")
