"""Trim: level trims of the Navion, every kind of trim on both aircraft checked on the nonlinear equations,
trimmed flight held by the simulation, the F-16 against Stevens & Lewis and across its envelope, errors.

(The Navion's modes against Nelson are in test_modes.py.)"""

from __future__ import annotations

import dataclasses
import math

import pytest

from simulator.aircraft import load_aircraft
from simulator.airframe import derivatives, outputs, step
from simulator.atmosphere import isa
from simulator.gear import leg_loads_n
from simulator.rigid_body import G0_MPS2, quat_to_euler
from simulator.trim import (
    DEFAULT_TRIM,
    FlightCondition,
    TrimError,
    gamma_from_vertical_speed,
    trim,
    trim_on_ground,
    trim_straight_level,
)

NAVION = load_aircraft("navion")
F16 = load_aircraft("f16")
F16_GEAR_UP = dataclasses.replace(F16, gear=None)
"""For trims at h = 0 m, where the wheels of the F-16 (whose gear retracts) would be in the runway."""
F16_H_M = 10_013 * 0.3048  # the DAVE-ML F-16's verification condition: 10,013 ft, Mach 0.52, CG 25 % MAC
F16_TAS_MPS = 0.52 * isa(F16_H_M).speed_of_sound_mps
U0_MPS = 176 * 0.3048  # Nelson's reference condition: sea level, 176 ft/s
SEA_LEVEL_M = 10.0  # Nelson's "sea level", with the wheels clear of the runway (h = 0): ρ 0.1 % below ρ0


@pytest.mark.parametrize(
    ("altitude_m", "tas_mps"),
    [(SEA_LEVEL_M, U0_MPS), (1000.0, 53.6), (SEA_LEVEL_M, 35.0), (2000.0, 45.0), (500.0, 62.0)],
)
def test_trim_residual_is_small(altitude_m: float, tas_mps: float) -> None:
    result = trim_straight_level(NAVION, altitude_m, tas_mps)
    assert result.residual_max < 1e-6
    rates = derivatives(NAVION, result.state, result.controls)
    assert max(abs(v) for v in rates[3:]) < 1e-6
    assert abs(rates[2]) < 1e-6  # level: no climb or sink
    out = outputs(NAVION, result.state, result.controls)
    assert out.tas_mps == pytest.approx(tas_mps)
    assert out.h_m == pytest.approx(altitude_m)
    assert result.theta_rad == pytest.approx(result.alpha_rad)
    assert 0.0 <= result.controls.throttle <= 1.0


def test_defaults() -> None:
    assert DEFAULT_TRIM == (1000.0, 53.6)
    result = trim_straight_level(NAVION)
    assert -result.state[2] == pytest.approx(NAVION.trim_altitude_m)


def test_reference_condition_trims_at_zero_alpha_and_elevator() -> None:
    """At Nelson's reference the lift needed is W/(q̄S) = 0.406 vs CL0 = 0.41: α ≈ −0.001 rad."""
    result = trim_straight_level(NAVION, SEA_LEVEL_M, U0_MPS)
    assert abs(result.alpha_rad) < 0.002
    assert abs(result.controls.elevator_rad) < 0.002


def test_trimmed_flight_holds_for_60_s() -> None:
    result = trim_straight_level(NAVION, 1000.0, 53.6)
    x = result.state
    for _ in range(30_000):  # 60 s at 500 Hz
        x = step(NAVION, x, result.controls, 0.002)
    out = outputs(NAVION, x, result.controls)
    assert abs(out.h_m - 1000.0) < 0.01
    assert abs(out.tas_mps - 53.6) < 1e-3
    assert abs(out.euler_rad[0]) < 1e-9 and abs(out.euler_rad[2]) < 1e-9
    assert x[0] == pytest.approx(53.6 * 60.0, rel=1e-5)


def test_impossible_trims_name_the_limit() -> None:
    with pytest.raises(TrimError, match=r"throttle would exceed 1.*residual u_dot stays"):
        trim_straight_level(NAVION, SEA_LEVEL_M, 80.0)
    with pytest.raises(TrimError, match=r"speed below stall.*alpha"):
        trim_straight_level(NAVION, SEA_LEVEL_M, 22.0)
    with pytest.raises(TrimError, match="positive"):
        trim_straight_level(NAVION, SEA_LEVEL_M, 0.0)
    with pytest.raises(ValueError, match="outside the standard atmosphere"):
        trim_straight_level(NAVION, 90_000.0, 50.0)


# ------------------------------------------------------------------------------------------------
# Every kind of trim, on both aircraft, checked on the nonlinear equations
# ------------------------------------------------------------------------------------------------

CASES = {
    "level": {},
    "climb": {"gamma_rad": 0.03},
    "descent": {"gamma_rad": -0.05},
    "turn rate": {"turn_rate_radps": 0.08},
    "bank": {"bank_rad": -0.5},
    "climbing turn": {"bank_rad": 0.4, "gamma_rad": 0.02},
    "sideslip": {"sideslip_rad": 0.04},
    "pull-up": {"pitch_rate_radps": 0.05},
}
C172 = load_aircraft("c172")
AIRCRAFT = {
    "navion": (NAVION, 1000.0, 53.6),
    "f16": (F16, F16_H_M, F16_TAS_MPS),
    "c172": (C172, 1000.0, 50.0),
}


def euler_rates(x: tuple) -> tuple[float, float, float]:
    phi, theta, _ = quat_to_euler(x[6:10])
    p, q, r = x[10], x[11], x[12]
    s = q * math.sin(phi) + r * math.cos(phi)
    return p + s * math.tan(theta), q * math.cos(phi) - r * math.sin(phi), s / math.cos(theta)


@pytest.mark.parametrize("aircraft", AIRCRAFT)
@pytest.mark.parametrize("case", CASES)
def test_trims_satisfy_the_nonlinear_equations(aircraft: str, case: str) -> None:
    """u̇ v̇ ẇ ṗ q̇ ṙ and the model's own state rates < 1e-6 (SI) through airframe.derivatives, the
    flight path at γ, and each condition's own figure: turn rate, bank, sideslip, pitch rate."""
    model, h, v = AIRCRAFT[aircraft]
    c = FlightCondition(h, v, **CASES[case])
    result = trim(model, c)
    x = result.state
    rates = derivatives(model, x, result.controls)
    assert max(abs(rates[i]) for i in (3, 4, 5, 10, 11, 12)) < 1e-6
    assert max((abs(r) for r in rates[13:]), default=0.0) < 1e-6
    assert -rates[2] == pytest.approx(v * math.sin(c.gamma_rad), abs=1e-6)
    assert result.residual_max < 1e-6
    out = outputs(model, x, result.controls)
    assert out.tas_mps == pytest.approx(v, rel=1e-12)
    assert out.beta_rad == pytest.approx(c.sideslip_rad, abs=1e-9)
    phi_dot, theta_dot, psi_dot = euler_rates(x)
    # a pull-up is wings level but for the bank whose weight balances the side force of the aileron and
    # rudder that trim the lateral moments: the C172's propeller torque, P-factor and CG off the centre
    # line, and the q² roll and yaw moments of its products of inertia ∫xy, ∫yz dm (−0.0016 rad; 4e-7
    # rad from the products alone); its body rate is q alone, so φ̇ = q sin φ tan θ, ψ̇ = q sin φ / cos θ
    phi, theta = out.euler_rad[0], out.euler_rad[1]
    assert c.pitch_rate_radps == 0.0 or abs(phi) < 0.005
    assert phi_dot == pytest.approx(c.pitch_rate_radps * math.sin(phi) * math.tan(theta), abs=1e-9)
    assert theta_dot == pytest.approx(c.pitch_rate_radps * math.cos(phi), abs=1e-9)  # pull-up: θ̇ = q cos φ
    pull_up_yaw = c.pitch_rate_radps * math.sin(phi) / math.cos(theta)
    assert psi_dot == pytest.approx((c.turn_rate_radps or result.turn_rate_radps) + pull_up_yaw, abs=1e-9)
    if c.bank_rad is not None:
        assert out.euler_rad[0] == pytest.approx(c.bank_rad, abs=1e-9)
    if c.pitch_rate_radps:  # ẇ = 0 with p = 0: n = cos θ + q u / g, exactly
        assert result.load_factor == pytest.approx(
            math.cos(result.theta_rad) + c.pitch_rate_radps * x[3] / G0_MPS2, rel=1e-6
        )


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_coordinated_turn_is_flown_by_the_simulation(aircraft: str) -> None:
    """20 s of RK4 flight from a 30° banked turn trim: heading turns at the trim rate, bank, pitch and
    altitude hold (the airframe's RK4 at 100 Hz; the remaining drift is the slow modes excited by the
    integration error, far below what a pilot sees)."""
    model, h, v = AIRCRAFT[aircraft]
    result = trim(model, FlightCondition(h, v, bank_rad=math.radians(30.0)))
    x = result.state
    for _ in range(2000):
        x = step(model, x, result.controls, 0.01)
    phi, theta, psi = quat_to_euler(x[6:10])
    turned = 20.0 * result.turn_rate_radps
    assert math.atan2(math.sin(psi - turned), math.cos(psi - turned)) == pytest.approx(0.0, abs=1e-4)
    assert phi == pytest.approx(math.radians(30.0), abs=1e-4)
    assert theta == pytest.approx(result.theta_rad, abs=1e-4)
    assert -x[2] == pytest.approx(h, abs=0.05)
    # a level turn: tan φ = ω V / g holds for zero lateral specific force; coordination here is β = 0,
    # and the surfaces' and propeller's side forces tilt the resultant a little: measured 1.0 % (Navion),
    # 2.3 % (C172), 0.1 % (F-16); 3 %
    assert math.tan(math.radians(30.0)) == pytest.approx(result.turn_rate_radps * v / G0_MPS2, rel=0.03)
    assert result.load_factor == pytest.approx(1.0 / math.cos(math.radians(30.0)), rel=0.01)


def test_vertical_speed_gives_the_flight_path_angle() -> None:
    gamma = gamma_from_vertical_speed(53.6, -2.5)
    assert math.sin(gamma) * 53.6 == pytest.approx(-2.5)
    result = trim(NAVION, FlightCondition(1000.0, 53.6, gamma_rad=gamma))
    assert -derivatives(NAVION, result.state, result.controls)[2] == pytest.approx(-2.5, abs=1e-6)
    with pytest.raises(TrimError, match="vertical speed"):
        gamma_from_vertical_speed(53.6, 60.0)


def test_bad_conditions_name_the_problem() -> None:
    with pytest.raises(TrimError, match="not both"):
        FlightCondition(1000.0, 50.0, turn_rate_radps=0.1, bank_rad=0.2)
    with pytest.raises(TrimError, match="coordinated"):
        FlightCondition(1000.0, 50.0, bank_rad=0.2, sideslip_rad=0.1)
    with pytest.raises(TrimError, match="symmetric"):
        FlightCondition(1000.0, 50.0, pitch_rate_radps=0.1, bank_rad=0.2)
    with pytest.raises(TrimError, match="gamma_rad must be finite"):
        FlightCondition(1000.0, 50.0, gamma_rad=math.nan)
    with pytest.raises(TrimError, match="bank angle"):
        FlightCondition(1000.0, 50.0, bank_rad=2.0)


def test_impossible_lateral_trims_name_the_surface() -> None:
    with pytest.raises(TrimError, match=r"sideslip at .*rudder at its stop.*residual .+ stays"):
        trim(NAVION, FlightCondition(1000.0, 53.6, sideslip_rad=0.5))
    with pytest.raises(TrimError, match=r"turn at .*(throttle would exceed 1|stall)"):
        trim(NAVION, FlightCondition(1000.0, 53.6, bank_rad=1.3))


# ------------------------------------------------------------------------------------------------
# F-16
# ------------------------------------------------------------------------------------------------


def test_f16_at_stevens_and_lewis_trim() -> None:
    """Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., Table 3.6-3 [recalled; not in
    REFERENCES.md]: sea level, 502 ft/s, CG 35 % MAC: α 2.1104°, δe −0.7588°, thtl 0.1385, i.e. a power
    lever angle of 64.94 × 0.1385 = 8.994 % (their throttle gearing below military power), our throttle
    0.08994. Measured: α 2.1167°, δe −0.7586°, throttle 0.090. Tolerance 0.5 %: the remaining α
    difference (0.3 %) is the atmosphere and g (Stevens & Lewis: their own sea-level density and
    g = 32.17 ft/s²; ours: the 1976 atmosphere and g0 = 9.80665 m/s²)."""
    model = dataclasses.replace(F16_GEAR_UP, cg_percent_mac=35.0)
    result = trim(model, FlightCondition(0.0, 502 * 0.3048))
    assert math.degrees(result.alpha_rad) == pytest.approx(2.1104, rel=0.005)
    assert math.degrees(result.controls.elevator_rad) == pytest.approx(-0.7588, rel=0.005)
    assert result.controls.throttle == pytest.approx(0.6494 * 0.1385, rel=0.005)


def test_f16_at_its_verification_condition() -> None:
    """10,013 ft, Mach 0.52, CG 25 % MAC: measured α 2.735°, δe −3.284°, throttle 0.1377 (PLA 13.8 %).
    No published trim at this CG is in REFERENCES.md; what is checked is the trim itself, and that the
    forward CG (25 % vs 35 %) needs more nose-up elevator and more α at this speed than at 35 %."""
    result = trim(F16, FlightCondition(F16_H_M, F16_TAS_MPS))
    assert result.residual_max < 1e-6
    assert math.degrees(result.alpha_rad) == pytest.approx(2.735, abs=0.01)
    assert math.degrees(result.controls.elevator_rad) == pytest.approx(-3.284, abs=0.01)
    assert 0.13 < result.controls.throttle < 0.15
    aft = trim(dataclasses.replace(F16, cg_percent_mac=35.0), FlightCondition(F16_H_M, F16_TAS_MPS))
    assert aft.controls.elevator_rad > result.controls.elevator_rad


ENVELOPE = [(0.0, 0.2), (0.0, 0.5), (0.0, 0.9), (3000.0, 0.3), (3000.0, 0.7), (6000.0, 0.3),
            (6000.0, 0.8), (9000.0, 0.4), (9000.0, 0.9), (12000.0, 0.6), (12000.0, 0.9)]  # fmt: skip


@pytest.mark.parametrize(("altitude_m", "mach"), ENVELOPE)
def test_f16_trims_across_its_envelope(altitude_m: float, mach: float) -> None:
    model = F16_GEAR_UP if altitude_m == 0.0 else F16
    result = trim(model, FlightCondition(altitude_m, mach * isa(altitude_m).speed_of_sound_mps))
    assert result.residual_max < 1e-6
    assert 0.0 <= result.controls.throttle <= 1.0
    assert -math.radians(5.0) < result.alpha_rad < math.radians(30.0)


@pytest.mark.parametrize(
    ("altitude_m", "mach", "limit"),
    [(6000.0, 0.2, "elevator at its stop"), (9000.0, 0.3, "throttle would exceed 1"),
     (12000.0, 0.5, "throttle would exceed 1")],
)  # fmt: skip
def test_f16_outside_its_envelope_names_the_limit(altitude_m: float, mach: float, limit: str) -> None:
    with pytest.raises(TrimError, match=rf"{limit}.*residual .+ stays"):
        trim(F16, FlightCondition(altitude_m, mach * isa(altitude_m).speed_of_sound_mps))


# ------------------------------------------------------------------------------------------------
# On the ground
# ------------------------------------------------------------------------------------------------


def test_ground_trim_rests_on_the_gear() -> None:
    """At rest on the runway: every rate of the nonlinear equations < 1e-6, all wheels in contact, the
    gear carrying the weight (body-z share cos θ cos φ to 1e-6), and 5 s of simulation stay put."""
    model = C172
    result = trim_on_ground(model)
    x = result.state
    rates = derivatives(model, x, result.controls)
    assert max(abs(v) for v in rates) < 1e-6
    assert result.load_factor == pytest.approx(
        math.cos(result.theta_rad) * math.cos(result.phi_rad), rel=1e-6
    )
    # the pilot in the left seat puts the CG 0.034 m left of the centre line: the left strut carries
    # more and the C172 rests 0.09° left wing down (ṗ = 0 above: the loads balance about the CG)
    loads = leg_loads_n(model.gear, x)
    left, right = (loads[[leg.name for leg in model.gear.legs].index(n)] for n in ("left_main", "right_main"))
    assert left > right > 0.0 and -0.005 < result.phi_rad < 0.0
    assert abs(trim_on_ground(load_aircraft("navion")).phi_rad) < 1e-9  # a symmetric aircraft
    # At the sim's default 500 Hz (low rates: test_gear.test_rests_at_low_loop_rates).
    for _ in range(2500):
        x = step(model, x, result.controls, 0.002)
    assert max(abs(a - b) for a, b in zip(x[:3], result.state[:3], strict=True)) < 1e-6


def test_a_ground_balance_with_a_wheel_off_the_ground_is_refused_by_name() -> None:
    """A balance that leaves a wheel in the air is refused, the wheels named: the ground trim is the rest
    on every leg, and a point that should not touch is a [structure] point, not a leg. Here a fourth leg
    under the tail, 0.3 m short of the runway when the tricycle gear carries the C172: the solver's
    balance is on the main wheels alone, pitched 14.4° up, the nose and tail wheels in the air."""
    gear = C172.gear
    tail = dataclasses.replace(gear.legs[1], name="tail_wheel", position_body_m=(-3.7, 0.034047, 0.45))
    model = dataclasses.replace(C172, gear=dataclasses.replace(gear, legs=(*gear.legs, tail)))
    with pytest.raises(
        TrimError, match=r"cannot trim c172 on the ground: .* nose, tail_wheel are off the ground"
    ):
        trim_on_ground(model)


def test_in_flight_trim_with_the_wheels_in_the_runway_is_refused() -> None:
    with pytest.raises(
        TrimError, match=r"landing gear \(nose, left_main, right_main\) would be in the ground"
    ):
        trim_straight_level(C172, 0.0, 50.0)
    with pytest.raises(TrimError, match="f16_checkcase has no landing gear"):
        trim_on_ground(load_aircraft("f16_checkcase"))


# ------------------------------------------------------------------------------------------------
# Round rotating Earth
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("aircraft", ["navion", "f16"])
def test_round_earth_trim_balances_gravity_curvature_and_coriolis(aircraft: str) -> None:
    """Level flight north at 45° N on WGS-84: the equations' residual < 1e-6; against the flat-Earth
    trim, the load factor scales by (g(lat, h) − V²/(M + h))/g0 (local gravity with the centrifugal
    term, less the curvature of the path over the meridian radius M) to 2e-5 (the thrust and drag
    components along the slightly different θ), and the aircraft banks left by 2 Ω V sin(lat)/g to hold
    the Coriolis force (to the right when flying north), to 1 %."""
    from simulator import earth
    from simulator.trim import trim_round_earth

    model, _, _ = AIRCRAFT[aircraft]
    h, v, lat = model.trim_altitude_m, model.trim_tas_mps, math.radians(45.0)
    result = trim_round_earth(model, lat, 0.2, h, v)
    assert result.residual_max < 1e-6
    flat = trim_straight_level(model)
    g = earth.gravity_ned(lat, 0.2, h)[2]
    s2 = math.sin(lat) ** 2
    meridian_m = earth.A_M * (1.0 - earth.E2) / (1.0 - earth.E2 * s2) ** 1.5
    expected = (g - v * v / (meridian_m + h)) / G0_MPS2
    assert result.load_factor / flat.load_factor == pytest.approx(expected, rel=2e-5)
    assert result.phi_rad == pytest.approx(-2.0 * earth.OMEGA_E_RADPS * v * math.sin(lat) / g, rel=0.01)
    vn, ve, vd = earth.velocity_ned(result.state_ecef[:13])
    assert math.hypot(vn, ve, vd) == pytest.approx(v, rel=1e-12) and abs(vd) < 1e-9
    # heading north (ψ = 0), banked with β = 0: the track is off north by the body w tilted by φ
    assert ve == pytest.approx(-v * math.sin(result.alpha_rad) * math.sin(result.phi_rad), abs=1e-9)


def test_round_earth_trim_climbs_on_any_heading() -> None:
    """A 2° climb heading east at 30° S on WGS-84: the equations' residual < 1e-6, the Earth-relative
    velocity has the trim's speed, heading (to the bank's track offset, 0.1°) and climb angle (1e-9 m/s on
    the vertical speed). It banks right (positive) against two sideways needs, to 1 %: the Coriolis
    force, which points left in the southern hemisphere (2 Ω V |sin lat|), and the turn towards the pole
    that holding a heading of east along a parallel is (the parallel's geodesic curvature, V² |tan lat| /
    (N + h) with N the prime-vertical radius; 6 % of the bank here). A heading or climb angle that is
    not finite is refused by name."""
    from simulator import earth
    from simulator.trim import trim_round_earth

    model = AIRCRAFT["navion"][0]
    h, v, lat, gamma, heading = 1000.0, 55.0, math.radians(-30.0), math.radians(2.0), 0.5 * math.pi
    result = trim_round_earth(model, lat, 0.3, h, v, heading, gamma)
    assert result.residual_max < 1e-6
    vn, ve, vd = earth.velocity_ned(result.state_ecef[:13])
    assert math.hypot(vn, ve, vd) == pytest.approx(v, rel=1e-12)
    assert vd == pytest.approx(-v * math.sin(gamma), abs=1e-9)
    assert math.degrees(math.atan2(ve, vn)) == pytest.approx(90.0, abs=0.1)
    g = earth.gravity_ned(lat, 0.3, h)[2]
    prime_vertical_m = earth.A_M / math.sqrt(1.0 - earth.E2 * math.sin(lat) ** 2)
    sideways = 2.0 * earth.OMEGA_E_RADPS * v * abs(math.sin(lat)) + v * v * abs(math.tan(lat)) / (
        prime_vertical_m + h
    )
    assert result.phi_rad == pytest.approx(sideways / g, rel=0.01)
    flat = trim(model, FlightCondition(h, v, gamma_rad=gamma))
    assert result.controls.throttle == pytest.approx(flat.controls.throttle, rel=0.01)
    with pytest.raises(TrimError, match="heading_rad must be finite"):
        trim_round_earth(model, lat, 0.3, h, v, math.nan)


def test_round_earth_coordinated_turn() -> None:
    """A coordinated turn at 0.05 rad/s (2.9 deg/s) at 40° N on WGS-84: residuals (which include the NED
    velocity turning as ψ̇ × v and the body rates following the turning trajectory) < 1e-6; bank and load
    factor within 0.05° and 0.2 % of the flat-Earth turn (the Earth's rate, 7.3e-5 rad/s, and the local
    gravity are the differences: measured 0.013° and 0.11 %)."""
    from simulator import earth
    from simulator.trim import trim_round_earth

    model, turn_rate = AIRCRAFT["navion"][0], 0.05
    result = trim_round_earth(model, math.radians(40.0), 0.1, 1000.0, 55.0, 0.3, 0.0, turn_rate)
    flat = trim(model, FlightCondition(1000.0, 55.0, turn_rate_radps=turn_rate))
    assert result.residual_max < 1e-6
    assert math.degrees(result.phi_rad) == pytest.approx(math.degrees(flat.phi_rad), abs=0.05)
    assert result.load_factor == pytest.approx(flat.load_factor, rel=2e-3)
    assert abs(earth.velocity_ned(result.state_ecef[:13])[2]) < 1e-9


@pytest.mark.parametrize("aircraft", ["navion", "f16"])
def test_round_earth_sideslip_and_pull_up(aircraft: str) -> None:
    """A steady-heading sideslip (0.05 rad) and a symmetric pull-up (0.05 rad/s) at 40° N, heading 0.3
    rad: residuals < 1e-6 (the pull-up's NED velocity and body rates follow the pitching trajectory);
    against the flat-Earth trims, rudder within 1 %, elevator within 1 %, load factor within 0.3 % and
    bank within 0.1° (the Earth's rate and local gravity; measured: bank 0.08° on the F-16, load factor
    0.13 %)."""
    from simulator.trim import trim_round_earth

    model = AIRCRAFT[aircraft][0]
    h, v, lat = model.trim_altitude_m, model.trim_tas_mps, math.radians(40.0)
    slip = trim_round_earth(model, lat, 0.1, h, v, 0.3, sideslip_rad=0.05)
    flat_slip = trim(model, FlightCondition(h, v, sideslip_rad=0.05))
    assert slip.residual_max < 1e-6
    assert slip.controls.rudder_rad == pytest.approx(flat_slip.controls.rudder_rad, rel=0.01)
    assert math.degrees(slip.phi_rad) == pytest.approx(math.degrees(flat_slip.phi_rad), abs=0.1)
    pull = trim_round_earth(model, lat, 0.1, h, v, 0.3, pitch_rate_radps=0.05)
    flat_pull = trim(model, FlightCondition(h, v, pitch_rate_radps=0.05))
    assert pull.residual_max < 1e-6
    assert pull.load_factor == pytest.approx(flat_pull.load_factor, rel=3e-3)
    assert pull.controls.elevator_rad == pytest.approx(flat_pull.controls.elevator_rad, rel=0.01)
    with pytest.raises(TrimError, match="a pull-up is symmetric"):
        trim_round_earth(model, lat, 0.1, h, v, pitch_rate_radps=0.05, sideslip_rad=0.05)
