"""Airframe composition: air data, specific force, control clamping, non-finite detection."""

from __future__ import annotations

import math

import pytest

from simulator.aircraft import load_aircraft
from simulator.airframe import derivatives, is_finite, outputs, step
from simulator.gear import rest_deflections
from simulator.messages import Controls
from simulator.rigid_body import euler_to_quat

NAVION = load_aircraft("navion")


def state(u=53.6, v=0.0, w=0.0, h=1000.0, euler=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0)):
    return (0.0, 0.0, -h, u, v, w, *euler_to_quat(*euler), *omega, *rest_deflections(NAVION.gear))


def controls(de=0.0, da=0.0, dr=0.0, throttle=0.5) -> Controls:
    return Controls(elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=throttle)


def test_air_data_outputs() -> None:
    x = state(u=50.0, v=5.0, w=4.0, euler=(0.1, 0.2, 0.3))
    out = outputs(NAVION, x, controls())
    tas = math.sqrt(50.0**2 + 5.0**2 + 4.0**2)
    assert out.tas_mps == pytest.approx(tas)
    assert out.alpha_rad == pytest.approx(math.atan2(4.0, 50.0))
    assert out.beta_rad == pytest.approx(math.asin(5.0 / tas))
    assert out.qbar_pa == pytest.approx(0.5 * 1.1117 * tas**2, rel=5e-5)  # ρ(1000 m) = 1.1117 (US 1976 table)
    assert out.mach == pytest.approx(tas / 336.43, rel=2e-5)  # a(1000 m) = 336.43 m/s
    assert out.euler_rad == pytest.approx((0.1, 0.2, 0.3))
    assert out.h_m == 1000.0
    speed_ned = math.sqrt(sum(c * c for c in out.v_ned_mps))
    assert speed_ned == pytest.approx(tas)


def test_specific_force_plus_gravity_is_acceleration() -> None:
    x = state(u=50.0, w=3.0, euler=(0.2, 0.1, 0.0), omega=(0.1, -0.05, 0.02))
    c = controls(de=0.05, da=0.02, dr=-0.03, throttle=0.7)
    out = outputs(NAVION, x, c)
    d = derivatives(NAVION, x, c)
    # u̇ + (ω × v) − g_body = f_body  (the specific force an accelerometer at the CG would read)
    u, v, w = x[3:6]
    p, q, r = x[10:13]
    qw, qx, qy, qz = x[6:10]
    g = 9.80665
    g_body = (2 * g * (qx * qz - qw * qy), 2 * g * (qy * qz + qw * qx), g * (1 - 2 * (qx * qx + qy * qy)))
    accel = (d[3] + q * w - r * v, d[4] + r * u - p * w, d[5] + p * v - q * u)
    assert out.specific_force_body_mps2 == pytest.approx(
        tuple(a - b for a, b in zip(accel, g_body, strict=True))
    )


def test_controls_are_clamped_to_limits() -> None:
    x = state(omega=(0.1, 0.1, 0.1))
    assert derivatives(NAVION, x, controls(de=5.0, da=-5.0, dr=5.0, throttle=3.0)) == derivatives(
        NAVION, x, controls(de=0.35, da=-0.30, dr=0.30, throttle=1.0)
    )
    assert derivatives(NAVION, x, controls(throttle=-1.0)) == derivatives(NAVION, x, controls(throttle=0.0))


def test_control_signs() -> None:
    x = state()
    base = derivatives(NAVION, x, controls())
    assert derivatives(NAVION, x, controls(de=0.1))[11] < base[11]  # TE down: nose down
    assert derivatives(NAVION, x, controls(da=0.1))[10] < base[10]  # rolls left
    assert derivatives(NAVION, x, controls(dr=0.1))[12] < base[12]  # nose left
    assert derivatives(NAVION, x, controls(throttle=1.0))[3] > base[3]


def test_non_finite_state_is_detectable() -> None:
    x = state()
    assert is_finite(x)
    bad = step(NAVION, (*x[:3], math.nan, *x[4:]), controls(), 0.002)
    assert not is_finite(bad)
    assert not is_finite((*x[:12], math.inf))
    assert not is_finite(derivatives(NAVION, state(h=math.nan), controls()))
    with pytest.raises(ValueError, match="altitude"):
        derivatives(NAVION, state(h=90_000.0), controls())


def test_at_rest_is_finite() -> None:
    """Zero airspeed, 100 m up (clear of the runway, where the landing gear would hold it)."""
    x = (0.0, 0.0, -100.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *rest_deflections(NAVION.gear))
    d = derivatives(NAVION, x, controls(throttle=1.0))
    assert is_finite(d)
    assert d[5] == pytest.approx(9.80665)
    assert d[3] > 0.0  # static thrust is finite and positive
