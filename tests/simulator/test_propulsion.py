"""The propeller's operating point as source lines (FixedPitchPropeller.operating_point_source): written
into another function under other names it gives operating_point's numbers, bit for bit; and the
C172's generated rates carry its thrust and its moments, JSBSim's torque and P-factor."""

from __future__ import annotations

import math
import random
from dataclasses import replace

import numpy as np
import pytest

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.atmosphere import RHO0_KGPM3, isa
from simulator.codegen import compile_function, indented
from simulator.messages import Controls
from simulator.propulsion import gagg_ferrar_lapse

C172 = load_aircraft("c172")
PROP = C172.propeller


def test_the_source_written_in_elsewhere_is_operating_point() -> None:
    lines, namespace = PROP.operating_point_source("zz_", "t", "density", "speed")
    shared = {"math", "bisect_left", "bisect_right", "RHO0_KGPM3", "GAGG_FERRAR_OFFSET"}
    assert {name for name in namespace if not name.startswith("zz_")} == shared
    host = compile_function(
        "host",
        ["def host(t, density, speed):", *indented(lines), "    return zz_n, zz_thrust"],
        namespace,
    )
    rng = random.Random(11)
    cases = [(0.0, 1.2, 40.0), (-0.1, 1.2, 40.0), (1.0, 1.2, 0.0), (1.0, 1.2, -3.0), (1.0, 1.2, 1e-7)]
    cases += [(1.0, 0.1, 30.0), (1.0, 1.2, 200.0), (0.5, 1.0, 84.0)]  # no power for the speed: J held
    for _ in range(20000):
        cases.append((rng.uniform(-0.2, 1.2), rng.uniform(0.05, 1.4), rng.uniform(-10.0, 120.0)))
    for case in cases:
        assert host(*case) == PROP.operating_point(*case), case
    for case in ((math.nan, 1.2, 40.0), (1.0, math.nan, 40.0), (1.0, 1.2, math.nan)):
        for a, b in zip(host(*case), PROP.operating_point(*case), strict=True):
            assert a == b or (math.isnan(a) and math.isnan(b)), case


def _jsbsim_propeller_moments(prop, throttle: float, rho: float, u: float, v: float, w: float):
    """JSBSim's FGPropeller moments, written out again (its Calculate: torque −Sense·P/ω of the engine's
    power; P-factor, the thrust acting shifted by Sense·p_factor·angle/√(v²+w²) times w across and v
    up, the angle atan2(√(v²+w²), u + v_i)), in our body axes (z down) about our CG."""
    n, thrust = prop.operating_point(throttle, rho, u)
    engine_w = throttle * prop.rated_power_w * gagg_ferrar_lapse(rho / RHO0_KGPM3) * n / prop.rated_rps
    induced = 0.5 * (-u + math.sqrt(u * abs(u) + 2.0 * thrust / (rho * math.pi * prop.diameter_m**2 / 4)))
    across = math.hypot(v, w)
    factor = prop.sense * prop.p_factor_m_per_rad * math.atan2(across, u + induced) / across
    y, z = prop.thrust_offset_y_m + factor * w, prop.thrust_offset_z_m - factor * v
    return thrust, (-prop.sense * engine_w / (2.0 * math.pi * n), z * thrust, -y * thrust)


@pytest.mark.parametrize("rotation", [1.0, -1.0])
def test_the_c172_rates_carry_the_propellers_thrust_torque_and_p_factor(rotation: float) -> None:
    """The C172's forces (thrust written in) minus the same forces at zero throttle: the operating
    point's thrust along body x, and its moments about the CG, JSBSim's (:func:`_jsbsim_propeller_moments`)
    to round-off: the shaft's torque, the thrust line's offsets and the P-factor. A clockwise propeller
    (seen from behind) rolls the aircraft left and, at positive α, yaws it left; an anticlockwise one
    the other way."""
    model = replace(C172, propeller=replace(PROP, sense=rotation))
    x = (0.0, 0.0, -1000.0, 50.0, 1.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) + (0.0,) * 6
    forces = airframe.dynamics(model).forces
    powered, idle = forces(x, 0.0, 0.0, 0.0, 0.7), forces(x, 0.0, 0.0, 0.0, 0.0)
    thrust, moments = _jsbsim_propeller_moments(
        model.propeller, 0.7, isa(1000.0).density_kgm3, 50.0, 1.0, 3.0
    )
    assert thrust > 500.0
    assert powered[0] - idle[0] == thrust  # nothing else in fx depends on the throttle
    np.testing.assert_allclose(np.subtract(powered[3:6], idle[3:6]), moments, rtol=1e-9)
    roll, _, yaw = moments
    p_factor_yaw = yaw + PROP.thrust_offset_y_m * thrust
    assert np.sign(roll) == np.sign(p_factor_yaw) == -rotation
    outputs = airframe.outputs(model, x, Controls(0.0, 0.0, 0.0, 0.7))
    assert outputs.force_propulsion_body_n == (thrust, 0.0, 0.0)
    np.testing.assert_allclose(outputs.moment_propulsion_body_nm, moments, rtol=1e-12)


@pytest.mark.parametrize(("throttle", "v_mps"), [(0.3, 30.0), (0.7, 50.0), (1.0, 0.0), (1.0, 60.0)])
def test_the_shafts_torque_is_the_power_the_propeller_absorbs_over_its_speed(
    throttle: float, v_mps: float
) -> None:
    """Along the shaft at the operating point the torque on the airframe is CP ρ n³ D⁵ / (2π n), the
    air's torque on the blades (the engine's, which it balances), and the P-factor is nothing."""
    rho = isa(1000.0).density_kgm3
    n, _ = PROP.operating_point(throttle, rho, v_mps)
    absorbed_w = np.interp(v_mps / (n * PROP.diameter_m), PROP.advance_ratio_nd, PROP.power_coefficient_nd)
    absorbed_w *= rho * n**3 * PROP.diameter_m**5
    x = (0.0, 0.0, -1000.0, max(v_mps, 1e-9), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) + (0.0,) * 6
    outputs = airframe.outputs(C172, x, Controls(0.0, 0.0, 0.0, throttle))
    roll, pitch, yaw = outputs.moment_propulsion_body_nm
    assert roll == pytest.approx(-absorbed_w / (2.0 * math.pi * n), rel=1e-9)
    thrust = outputs.force_propulsion_body_n[0]
    assert (pitch, yaw) == pytest.approx(
        (PROP.thrust_offset_z_m * thrust, -PROP.thrust_offset_y_m * thrust), rel=1e-12
    )


def test_the_propellers_gyroscopic_moment_is_minus_omega_cross_h() -> None:
    """The C172's rates with its propeller's polar inertia against the same without: I·Δω̇ = −ω × H with
    H = I_p·2πn along x (to round-off), ω the body's rates (a rotary gust, which changes only the air's
    rates, changes nothing of it); the moment is in the outputs' propulsion moment. Clockwise seen from
    behind, pitching the nose down yaws the aircraft left, yawing it right pitches the nose down."""
    spinless = replace(C172, propeller=replace(PROP, polar_inertia_kgm2=0.0))
    x = (0.0, 0.0, -1000.0, 50.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.1, -0.2, 0.15) + (0.0,) * 6
    controls = Controls(0.0, 0.0, 0.0, 0.7)
    gust = airframe.AirMotion((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.3, -0.2, 0.1))
    n, _ = PROP.operating_point(0.7, isa(1000.0).density_kgm3, 50.0)
    spin = PROP.polar_inertia_kgm2 * 2.0 * math.pi * n
    assert spin > 400.0
    q, r = x[11], x[12]
    expected = np.array([0.0, -r * spin, q * spin])  # −(p, q, r) × (H, 0, 0)
    for air in (None, gust):
        with_spin = airframe.derivatives(C172, x, controls, air)
        without = airframe.derivatives(spinless, x, controls, air)
        inertia = np.array(C172.mass_properties.inertia_kgm2)
        change = inertia @ np.subtract(with_spin[10:13], without[10:13])
        np.testing.assert_allclose(change, expected, rtol=1e-9, atol=1e-9 * spin)
        assert np.all(np.subtract(with_spin[:10], without[:10]) == 0.0)
    assert expected[2] < 0.0  # q < 0, nose going down: yaws left
    ours = airframe.outputs(C172, x, controls).moment_propulsion_body_nm
    theirs = airframe.outputs(spinless, x, controls).moment_propulsion_body_nm
    np.testing.assert_allclose(np.subtract(ours, theirs), expected, rtol=1e-12, atol=1e-12 * spin)
