"""WGS-84 frames, J2 gravity and the rigid body on the rotating Earth.

Known points: the equator and pole from the ellipsoid's definition; the EPSG Guidance Note 7-2
(IOGP 373-7-2, §2.2.1) worked example, 53°48'33.82"N 2°07'46.38"E 73.0 m → X 3771793.968,
Y 140253.342, Z 5124304.349 m (printed to the millimetre, hence ±1 mm).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from simulator.earth import (
    A_M,
    B_M,
    GAMMA_EQUATOR_MPS2,
    GAMMA_POLE_MPS2,
    OMEGA_E_RADPS,
    attitude_ned,
    derivatives_ecef,
    ecef_from_local_ned_m,
    ecef_to_geodetic,
    ecef_to_ned,
    flat_gravity_ned,
    geodetic_to_ecef,
    gravitation_ecef,
    gravitational_potential,
    gravity_ecef,
    gravity_ned,
    initial_state,
    local_ned_m,
    ned_to_ecef,
    ned_to_ecef_matrix,
    ned_to_ecef_quat,
    normal_gravity_mps2,
    velocity_ned,
)
from simulator.rigid_body import (
    MassProperties,
    derivatives,
    euler_to_quat,
    inertia_tensor,
    quat_to_dcm,
    quat_to_euler,
    rk4_step,
    rotate_ned_to_body,
)

DEG = math.pi / 180.0
SPHERE = MassProperties(5.0, inertia_tensor(0.1, 0.1, 0.1))
ZERO = (0.0, 0.0, 0.0)
lats = st.floats(-math.pi / 2, math.pi / 2)
lons = st.floats(-math.pi, math.pi)


def dist(a, b) -> float:
    return math.dist(a, b)


def test_known_points() -> None:
    assert dist(geodetic_to_ecef(0.0, 0.0, 0.0), (A_M, 0.0, 0.0)) < 1e-9
    assert dist(geodetic_to_ecef(math.pi / 2, 0.3, 0.0), (0.0, 0.0, B_M)) < 1e-9
    assert dist(geodetic_to_ecef(-math.pi / 2, 0.0, 100.0), (0.0, 0.0, -B_M - 100.0)) < 1e-9
    assert B_M == pytest.approx(6_356_752.3142, abs=1e-4)  # TR8350.2 Table 3.3
    lat = (53 + 48 / 60 + 33.82 / 3600) * DEG
    lon = (2 + 7 / 60 + 46.38 / 3600) * DEG
    assert dist(geodetic_to_ecef(lat, lon, 73.0), (3771793.968, 140253.342, 5124304.349)) < 1e-3
    back = ecef_to_geodetic((3771793.968, 140253.342, 5124304.349))
    assert back[0] == pytest.approx(lat, abs=2e-10)  # 1 mm on the ground is 1.6e-10 rad
    assert back[1] == pytest.approx(lon, abs=2e-10)
    assert back[2] == pytest.approx(73.0, abs=1e-3)
    assert ecef_to_geodetic((0.0, 0.0, B_M + 5.0)) == pytest.approx((math.pi / 2, 0.0, 5.0), abs=1e-9)


@given(lats, lons, st.floats(-10_000.0, 1_000_000.0))
def test_geodetic_ecef_round_trip_below_a_millimetre(lat: float, lon: float, h: float) -> None:
    r = geodetic_to_ecef(lat, lon, h)
    lat2, lon2, h2 = ecef_to_geodetic(r)
    assert dist(geodetic_to_ecef(lat2, lon2, h2), r) < 1e-3
    assert h2 == pytest.approx(h, abs=1e-3)
    assert lat2 == pytest.approx(lat, abs=1e-9)
    if abs(lat) < math.pi / 2 - 1e-6:  # longitude is undefined on the polar axis
        assert math.remainder(lon2 - lon, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


@given(lats, lons)
def test_ned_rotation_is_a_proper_rotation(lat: float, lon: float) -> None:
    m = ned_to_ecef_matrix(lat, lon)
    for i in range(3):
        for j in range(3):
            col_dot = sum(m[k][i] * m[k][j] for k in range(3))
            assert col_dot == pytest.approx(1.0 if i == j else 0.0, abs=1e-15)
    det = (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )
    assert det == pytest.approx(1.0, abs=1e-15)
    q = quat_to_dcm(ned_to_ecef_quat(lat, lon))
    assert max(abs(q[i][j] - m[i][j]) for i in range(3) for j in range(3)) < 1e-15
    v = (1.0, -2.0, 3.0)
    assert ecef_to_ned(lat, lon, ned_to_ecef(lat, lon, v)) == pytest.approx(v, abs=1e-14)
    # Down is the ellipsoid normal: moving 1 m "down" lowers the geodetic height by 1 m.
    r = geodetic_to_ecef(lat, lon, 1000.0)
    d = ned_to_ecef(lat, lon, (0.0, 0.0, 1.0))
    assert ecef_to_geodetic((r[0] + d[0], r[1] + d[1], r[2] + d[2]))[2] == pytest.approx(999.0, abs=1e-6)


def test_local_ned_round_trip() -> None:
    origin = (47.0 * DEG, 8.5 * DEG, 400.0)
    r = ecef_from_local_ned_m((1200.0, -300.0, -50.0), origin)
    assert local_ned_m(r, origin) == pytest.approx((1200.0, -300.0, -50.0), abs=1e-8)
    assert ecef_to_geodetic(ecef_from_local_ned_m(ZERO, origin)) == pytest.approx(origin, abs=1e-9)


def test_j2_gravity_matches_normal_gravity_at_equator_and_pole() -> None:
    """WGS-84 normal gravity 9.7803253 (equator) / 9.8321849 m/s² (poles). J2 plus the centrifugal
    term gives 9.780282 / 9.832067: the J2-only field omits J4 and higher zonals of the normal field
    (|J4| ≈ 2.4e-6), worth ≈ 4e-5 at the equator and 1.2e-4 m/s² at the poles. Tolerance 2e-4 m/s²
    (2e-5 relative); a missing centrifugal term (0.034 m/s² at the equator) or J2 term (0.016 at the
    equator) fails it by two orders of magnitude."""
    eq = gravity_ned(0.0, 0.0, 0.0)
    pole = gravity_ned(math.pi / 2, 0.0, 0.0)
    assert eq[2] == pytest.approx(GAMMA_EQUATOR_MPS2, abs=2e-4)
    assert pole[2] == pytest.approx(GAMMA_POLE_MPS2, abs=2e-4)
    assert normal_gravity_mps2(0.0) == GAMMA_EQUATOR_MPS2
    assert normal_gravity_mps2(math.pi / 2) == pytest.approx(GAMMA_POLE_MPS2, abs=1e-9)
    for lat in (15.0, 30.0, 45.0, 60.0, 75.0):
        g = gravity_ned(lat * DEG, 1.0, 0.0)
        assert g[2] == pytest.approx(normal_gravity_mps2(lat * DEG), abs=2e-4)
        # Gravity is along the ellipsoid normal to within 1e-5 of g (2 arc seconds).
        assert abs(g[0]) < 1e-4 and g[1] == pytest.approx(0.0, abs=1e-12)
    # Gravity at rest = attraction + centrifugal; the attraction alone is stronger at the equator.
    assert math.hypot(*gravitation_ecef((A_M, 0.0, 0.0))) - eq[2] == pytest.approx(
        OMEGA_E_RADPS**2 * A_M, rel=1e-12
    )


def test_flat_gravity_options() -> None:
    assert flat_gravity_ned() == (0.0, 0.0, 9.80665)
    assert flat_gravity_ned(10_000.0, "inverse_square")[2] == pytest.approx(9.80665 * 0.99686, rel=1e-5)
    with pytest.raises(ValueError, match="flat-Earth gravity model"):
        flat_gravity_ned(0.0, "round")  # type: ignore[arg-type]


def fly(x, seconds: float, dt: float, force_body=lambda x: ZERO):
    for _ in range(round(seconds / dt)):
        x = rk4_step(lambda s: derivatives_ecef(SPHERE, s, force_body(s), ZERO), x, dt)
    return x


def resting_state(lat: float, lon: float, h: float, q_nb):
    """At rest relative to the Earth: body rates relative to inertial space are the Earth's rate."""
    omega_e_ned = ecef_to_ned(lat, lon, (0.0, 0.0, OMEGA_E_RADPS))
    omega_body = rotate_ned_to_body(q_nb, omega_e_ned)
    return initial_state(lat, lon, h, ZERO, q_nb, omega_body)


def support(x):
    """The ground's reaction: minus the weight (gravity incl. centrifugal), as a body-axis force."""
    g = gravity_ecef(x[0:3])
    return rotate_ned_to_body(x[6:10], tuple(-SPHERE.mass_kg * v for v in g))  # q body→ECEF: ECEF→body


@pytest.mark.parametrize("lat_deg", [0.0, 45.0, -60.0, 89.0])
def test_body_at_rest_on_the_rotating_earth_stays_put(lat_deg: float) -> None:
    """Supported against gravity and turning with the Earth, a body keeps its place and its attitude
    relative to local level for 100 s. Without the Coriolis and centrifugal terms it would drift by
    ≈ ½ 0.034 m/s² t² = 170 m; the tolerance (1 mm, 1e-9 rad) is integration rounding with margin."""
    lat, lon = lat_deg * DEG, 10.0 * DEG
    q_nb = euler_to_quat(0.1, 0.2, 1.0)
    x0 = resting_state(lat, lon, 500.0, q_nb)
    x1 = fly(x0, 100.0, 0.05, support)
    assert dist(x1[0:3], x0[0:3]) < 1e-3
    assert dist(velocity_ned(x1), ZERO) < 1e-5
    assert quat_to_euler(attitude_ned(x1)) == pytest.approx(quat_to_euler(q_nb), abs=1e-9)


def test_dropped_sphere_flat_earth_half_g_t_squared() -> None:
    x = (0.0, 0.0, -1000.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for _ in range(1000):
        x = rk4_step(lambda s: derivatives(SPHERE, s, ZERO, ZERO), x, 0.01)
    assert x[2] == pytest.approx(-1000.0 + 0.5 * flat_gravity_ned()[2] * 10.0**2, abs=1e-9)


def inertial_fall(r0_ecef, v0_ecef, seconds: float, dt: float):
    """An independent check: the same fall integrated in the inertial frame (no fictitious forces),
    returned in ECEF at the end. ECI = ECEF at t = 0."""
    w = OMEGA_E_RADPS
    y = (*r0_ecef, v0_ecef[0] - w * r0_ecef[1], v0_ecef[1] + w * r0_ecef[0], v0_ecef[2])

    def f(s):
        return (s[3], s[4], s[5], *gravitation_ecef(s[0:3]))  # J2 axis = rotation axis: same field

    for _ in range(round(seconds / dt)):
        k1 = f(y)
        k2 = f([a + 0.5 * dt * b for a, b in zip(y, k1, strict=True)])
        k3 = f([a + 0.5 * dt * b for a, b in zip(y, k2, strict=True)])
        k4 = f([a + dt * b for a, b in zip(y, k3, strict=True)])
        y = [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)]
    c, s = math.cos(w * seconds), math.sin(w * seconds)
    return (c * y[0] + s * y[1], -s * y[0] + c * y[1], y[2])


def test_dropped_sphere_round_earth() -> None:
    """10 s fall from 1000 m at 45° N, released at rest relative to the Earth, no drag.

    * Against the same J2 field integrated in inertial space: < 1 mm (the two formulations are exact
      rewrites of each other; the difference is RK4 error at dt = 10 ms, ≈ 1e-6 m).
    * Fall height against ½ γ t² (1 + γ' t²/12) with WGS-84 normal gravity γ and its vertical
      gradient γ' at the release height: 2e-5 relative (the J2-only field differs from normal
      gravity by 5e-6 relative at 45°, see the test above).
    * Eastward (Coriolis) deflection against ⅓ Ω g t³ cos φ = 0.168 m: 1 % (second-order terms).
    """
    lat, lon, h = 45.0 * DEG, 0.0, 1000.0
    x0 = resting_state(lat, lon, h, (1.0, 0.0, 0.0, 0.0))
    x1 = fly(x0, 10.0, 0.01)
    assert dist(x1[0:3], inertial_fall(x0[0:3], x0[3:6], 10.0, 0.01)) < 1e-3
    origin = (lat, lon, h)
    north, east, down = local_ned_m(x1[0:3], origin)
    gamma = normal_gravity_mps2(lat, h)
    gradient = (normal_gravity_mps2(lat, h - 1.0) - normal_gravity_mps2(lat, h + 1.0)) / 2.0 / gamma
    t = 10.0
    assert down == pytest.approx(0.5 * gamma * t * t * (1.0 + gradient * gamma * t * t / 12.0), rel=2e-5)
    assert east == pytest.approx(OMEGA_E_RADPS * gamma * t**3 * math.cos(lat) / 3.0, rel=0.01)
    assert abs(north) < 0.01


def test_jacobi_integral_conserved_in_free_flight() -> None:
    """In the rotating frame the energy ½|v|² + U(r) − ½|Ω × r|² is conserved for free motion (the
    Coriolis force does no work). A 300 s ballistic arc at 1.5 km/s, RK4 dt = 20 ms: drift measured
    ≈ 1e-13 relative; a wrong sign of Coriolis or centrifugal changes it by > 1e-4."""
    x = initial_state(30.0 * DEG, 40.0 * DEG, 2000.0, (900.0, 700.0, -900.0), (1.0, 0.0, 0.0, 0.0), ZERO)

    def jacobi(s):
        v2 = s[3] ** 2 + s[4] ** 2 + s[5] ** 2
        return 0.5 * v2 + gravitational_potential(s[0:3]) - 0.5 * OMEGA_E_RADPS**2 * (s[0] ** 2 + s[1] ** 2)

    e0 = jacobi(x)
    x1 = fly(x, 300.0, 0.02)
    assert dist(x1[0:3], x[0:3]) > 300_000.0
    assert jacobi(x1) == pytest.approx(e0, rel=1e-10)


def test_potential_and_field_agree() -> None:
    """The field is minus the gradient of the potential (central differences, 1 m steps)."""
    r = geodetic_to_ecef(35.0 * DEG, -100.0 * DEG, 8000.0)
    grad = []
    for i in range(3):
        hi, lo = list(r), list(r)
        hi[i] += 1.0
        lo[i] -= 1.0
        grad.append(-(gravitational_potential(hi) - gravitational_potential(lo)) / 2.0)
    assert grad == pytest.approx(gravitation_ecef(r), abs=1e-8)


def test_torque_free_tumbling_conserves_inertial_angular_momentum() -> None:
    """A tumbling body: its angular momentum in inertial axes, R_ie(t) R_eb I ω_ib, is constant."""
    body = MassProperties(3.0, inertia_tensor(2.0, 3.5, 5.0, ixz=0.6))
    x = initial_state(
        20.0 * DEG, 0.0, 10_000.0, (200.0, 0.0, 0.0), euler_to_quat(0.3, -0.2, 1.0), (1.5, -0.7, 2.2)
    )

    def momentum_inertial(s, t):
        inertia = body.inertia_kgm2
        h_body = tuple(sum(inertia[i][j] * s[10 + j] for j in range(3)) for i in range(3))
        m = quat_to_dcm(s[6:10])
        h_ecef = tuple(sum(m[i][j] * h_body[j] for j in range(3)) for i in range(3))
        c, sn = math.cos(OMEGA_E_RADPS * t), math.sin(OMEGA_E_RADPS * t)
        return (c * h_ecef[0] - sn * h_ecef[1], sn * h_ecef[0] + c * h_ecef[1], h_ecef[2])

    h0 = momentum_inertial(x, 0.0)
    for _ in range(2000):
        x = rk4_step(lambda s: derivatives_ecef(body, s, ZERO, ZERO), x, 0.005)
    assert momentum_inertial(x, 10.0) == pytest.approx(h0, abs=1e-9 * math.hypot(*h0))
