"""Trim, trimmed flight, and the Navion's modes against Nelson's published eigenvalues."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.aircraft import load_aircraft
from simulator.airframe import derivatives, outputs, step
from simulator.rigid_body import euler_to_quat
from simulator.trim import DEFAULT_TRIM, TrimError, trim_straight_level

NAVION = load_aircraft("navion")
U0_MPS = 176 * 0.3048  # Nelson's reference condition: sea level, 176 ft/s


@pytest.mark.parametrize(
    ("altitude_m", "tas_mps"), [(0.0, U0_MPS), (1000.0, 53.6), (0.0, 35.0), (2000.0, 45.0), (500.0, 62.0)]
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
    result = trim_straight_level(NAVION, 0.0, U0_MPS)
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
        trim_straight_level(NAVION, 0.0, 80.0)
    with pytest.raises(TrimError, match=r"speed below stall.*alpha"):
        trim_straight_level(NAVION, 0.0, 22.0)
    with pytest.raises(TrimError, match="positive"):
        trim_straight_level(NAVION, 0.0, 0.0)
    with pytest.raises(ValueError, match="outside the standard atmosphere"):
        trim_straight_level(NAVION, 90_000.0, 50.0)


# ------------------------------------------------------------------------------------------------
# Modes: numerical linearisation about the reference trim
# ------------------------------------------------------------------------------------------------


def linearise(result, altitude_m: float) -> np.ndarray:
    """A (9 x 9) for z = (u, v, w, p, q, r, φ, θ, ψ), altitude held, by central differences."""

    def f(z: np.ndarray) -> np.ndarray:
        u, v, w, p, q, r, phi, theta, psi = (float(c) for c in z)
        x = (0.0, 0.0, -altitude_m, u, v, w, *euler_to_quat(phi, theta, psi), p, q, r)
        d = derivatives(NAVION, x, result.controls)
        s = q * math.sin(phi) + r * math.cos(phi)
        euler_rates = (p + s * math.tan(theta), q * math.cos(phi) - r * math.sin(phi), s / math.cos(theta))
        return np.array([d[3], d[4], d[5], d[10], d[11], d[12], *euler_rates])

    x0 = result.state
    z0 = np.array([x0[3], x0[4], x0[5], 0.0, 0.0, 0.0, 0.0, result.theta_rad, 0.0])
    a = np.zeros((9, 9))
    for j in range(9):
        h = 1e-5 * max(1.0, abs(z0[j]))
        e = np.zeros(9)
        e[j] = h
        a[:, j] = (f(z0 + e) - f(z0 - e)) / (2.0 * h)
    return a


LON = [0, 2, 4, 7]  # u, w, q, θ
LAT = [1, 3, 5, 6]  # v, p, r, φ (ψ only integrates r: a zero eigenvalue)


@pytest.fixture(scope="module")
def reference_jacobian() -> np.ndarray:
    return linearise(trim_straight_level(NAVION, 0.0, U0_MPS), 0.0)


def pair(eigenvalues, fast: bool):
    complex_ones = sorted((v for v in eigenvalues if v.imag > 1e-9), key=abs)
    value = complex_ones[-1] if fast else complex_ones[0]
    return abs(value), -value.real / abs(value)


def test_longitudinal_modes(reference_jacobian: np.ndarray) -> None:
    """Nelson: short period −2.49 ± 2.60j (ωn 3.60, ζ 0.69); phugoid −0.017 ± 0.213j (ωn 0.214, ζ 0.080).

    Measured here: short period ωn 3.573, ζ 0.699; phugoid ωn 0.2146, ζ 0.128. The short period and
    the phugoid frequency are within 1 % of Nelson. The phugoid damping is not: Nelson's linear model
    takes Xu = −2 CD0 q̄S/(m u0) = −0.045 1/s (thrust independent of speed), whereas our propeller
    delivers constant power, T ∝ 1/sqrt(V² + Vs²), which adds −T0 u0/((u0² + Vs²) m) ≈ −0.021 1/s to
    Xu. That is checked directly below, and with Nelson's Xu put back into our Jacobian the phugoid
    damping comes back to Nelson's within 10 %.
    """
    a = reference_jacobian[np.ix_(LON, LON)]
    wn, zeta = pair(np.linalg.eigvals(a), fast=True)
    assert wn == pytest.approx(3.60, rel=0.10) and zeta == pytest.approx(0.69, rel=0.10)
    assert wn == pytest.approx(3.60, rel=0.02) and zeta == pytest.approx(0.69, rel=0.02)  # what we get
    wn, zeta = pair(np.linalg.eigvals(a), fast=False)
    assert wn == pytest.approx(0.214, rel=0.02)
    assert 0.10 < zeta < 0.15  # Nelson 0.080; the difference is the thrust-speed term, see below

    rho0 = 1.225
    qs = 0.5 * rho0 * U0_MPS**2 * NAVION.wing_area_m2
    cd = NAVION.cd_p_nd + NAVION.cd_k_nd * NAVION.cl0_nd**2
    xu_nelson = -2.0 * cd * qs / (NAVION.mass_kg * U0_MPS)
    t0 = cd * qs  # thrust = drag in trim
    xu_thrust = -t0 * U0_MPS / ((U0_MPS**2 + NAVION.static_speed_mps**2) * NAVION.mass_kg)
    assert a[0, 0] == pytest.approx(xu_nelson + xu_thrust, rel=0.03)
    assert xu_nelson == pytest.approx(-0.045, rel=0.02)
    a_nelson_xu = a.copy()
    a_nelson_xu[0, 0] = xu_nelson
    wn, zeta = pair(np.linalg.eigvals(a_nelson_xu), fast=False)
    assert wn == pytest.approx(0.214, rel=0.05) and zeta == pytest.approx(0.080, rel=0.10)


def test_lateral_modes(reference_jacobian: np.ndarray) -> None:
    """Nelson: roll −8.43; Dutch roll −0.49 ± 2.34j (ωn 2.39, ζ 0.21); spiral −0.0088 (1/s).

    Measured here: roll −8.433; Dutch roll ωn 2.400, ζ 0.207; spiral −0.00832. The spiral root is the
    small difference of two products (Lβ Nr − Lr Nβ against gravity); 10 % is the honest tolerance.
    """
    eigenvalues = np.linalg.eigvals(reference_jacobian[np.ix_(LAT, LAT)])
    real = sorted(v.real for v in eigenvalues if abs(v.imag) < 1e-9)
    assert len(real) == 2
    roll, spiral = real
    assert roll == pytest.approx(-8.43, rel=0.10)
    assert roll == pytest.approx(-8.43, rel=0.01)  # what we get
    assert spiral == pytest.approx(-0.0088, rel=0.10)
    assert spiral < 0.0  # stable spiral, as Nelson's
    wn, zeta = pair(eigenvalues, fast=True)
    assert wn == pytest.approx(2.39, rel=0.10) and zeta == pytest.approx(0.21, rel=0.10)
    assert wn == pytest.approx(2.39, rel=0.02) and zeta == pytest.approx(0.21, rel=0.03)  # what we get
