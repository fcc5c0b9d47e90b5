"""Earth models: WGS-84 ellipsoid, geodetic/ECEF/NED frames, J2 gravity, 6-DOF motion on the rotating Earth.

Constants are WGS-84's defining and derived parameters (NIMA TR8350.2, 3rd ed., 2000: Tables 3.1 and
3.3, and the Somigliana normal-gravity formula, eqs. 4-1 and 4-3). J2 is the WGS-84 ellipsoid's
second zonal harmonic, ``J2 = −√5 C̄20`` with ``C̄20 = −0.484166774985e-3``.

Frames: ECEF (x through the equator at Greenwich, z through the North Pole, rotating with the Earth at
``OMEGA_E_RADPS`` about z); local-level NED at a geodetic latitude and longitude (north, east, down
along the ellipsoid normal). Geodetic latitude and longitude are in radians.

The round-Earth state (13 plain floats, a tuple, like :mod:`simulator.rigid_body`'s flat-Earth one)::

    x = (rx, ry, rz,   vx, vy, vz,   qw, qx, qy, qz,   p, q, r)

``r`` position in ECEF (m); ``v`` velocity relative to the Earth, in ECEF axes (m/s); ``q`` unit
quaternion body→ECEF (scalar first); ``p, q, r`` body angular rates relative to inertial space, in
body axes (rad/s), as verification cases report them. Euler angles relative to local level come from
:func:`attitude_ned` (body→NED quaternion) and :func:`simulator.rigid_body.quat_to_euler`.
"""

from __future__ import annotations

import functools
import math
from typing import Final, Literal

from simulator.rigid_body import (
    MassProperties,
    Matrix3,
    Quat,
    State,
    Vec3,
    assemble_derivatives,
    quat_conjugate,
    quat_multiply,
    rotate_body_to_ned,
)

A_M: Final = 6_378_137.0
"""WGS-84 semi-major axis (equatorial radius), m."""
F: Final = 1.0 / 298.257223563
"""WGS-84 flattening."""
B_M: Final = A_M * (1.0 - F)
"""Semi-minor axis (polar radius), m (≈ 6 356 752.314)."""
E2: Final = F * (2.0 - F)
"""First eccentricity squared."""
EP2: Final = E2 / (1.0 - E2)
"""Second eccentricity squared."""
GM_M3PS2: Final = 3.986004418e14
"""Earth's gravitational constant (atmosphere included), m³/s²."""
OMEGA_E_RADPS: Final = 7.292115e-5
"""Earth's rotation rate relative to inertial space, rad/s."""
J2: Final = 1.08262982131e-3
"""Second zonal harmonic of the WGS-84 ellipsoid's gravity field."""
GAMMA_EQUATOR_MPS2: Final = 9.7803253359
"""WGS-84 normal gravity on the ellipsoid at the equator, m/s²."""
GAMMA_POLE_MPS2: Final = 9.8321849378
"""WGS-84 normal gravity on the ellipsoid at the poles, m/s²."""
_SOMIGLIANA_K: Final = 0.00193185265241
_M_RATIO: Final = 0.00344978650684
"""ω² a² b / GM (TR8350.2 Table 3.3)."""
G0_MPS2: Final = 9.80665
"""Standard gravity, m/s² (the flat-Earth constant)."""
Vec2 = tuple[float, float]


# --------------------------------------------------------------------------------------------------
# Geodetic, ECEF and local NED
# --------------------------------------------------------------------------------------------------


def geodetic_to_ecef(lat_rad: float, lon_rad: float, h_m: float) -> Vec3:
    """ECEF position (m) of geodetic latitude, longitude (rad) and height above the ellipsoid (m)."""
    s, c = math.sin(lat_rad), math.cos(lat_rad)
    n = A_M / math.sqrt(1.0 - E2 * s * s)  # prime-vertical radius of curvature
    return ((n + h_m) * c * math.cos(lon_rad), (n + h_m) * c * math.sin(lon_rad), (n * (1.0 - E2) + h_m) * s)


def ecef_to_geodetic(r_ecef_m: Vec3) -> Vec3:
    """Geodetic (latitude rad, longitude rad, height m) of an ECEF position (m).

    Bowring's formula iterated to convergence (change < 1e-14 rad; two or three passes from the
    surface to geostationary height), then the height from the well-conditioned projection
    ``h = p cos φ + z sin φ − a √(1 − e² sin² φ)``. Sub-millimetre everywhere outside the Earth's
    central 100 km. On the polar axis the longitude is 0.
    """
    x, y, z = r_ecef_m
    p = math.hypot(x, y)
    lon = math.atan2(y, x) if p > 0.0 else 0.0
    beta = math.atan2(z, (1.0 - F) * p)
    lat = beta
    for _ in range(10):
        sb, cb = math.sin(beta), math.cos(beta)
        new_lat = math.atan2(z + EP2 * B_M * sb * sb * sb, p - E2 * A_M * cb * cb * cb)
        beta = math.atan2((1.0 - F) * math.sin(new_lat), math.cos(new_lat))
        converged = abs(new_lat - lat) < 1e-14
        lat = new_lat
        if converged:
            break
    s, c = math.sin(lat), math.cos(lat)
    h = p * c + z * s - A_M * math.sqrt(1.0 - E2 * s * s)
    return (lat, lon, h)


def ned_to_ecef_matrix(lat_rad: float, lon_rad: float) -> Matrix3:
    """Rotation matrix (rows) with ``v_ecef = M v_ned`` at a geodetic latitude and longitude (rad).

    Its columns are the north, east and down unit vectors in ECEF.
    """
    sl, cl = math.sin(lat_rad), math.cos(lat_rad)
    so, co = math.sin(lon_rad), math.cos(lon_rad)
    return ((-sl * co, -so, -cl * co), (-sl * so, co, -cl * so), (cl, 0.0, -sl))


def ned_to_ecef(lat_rad: float, lon_rad: float, v_ned: Vec3) -> Vec3:
    """An NED vector at (lat, lon) expressed in ECEF axes."""
    m = ned_to_ecef_matrix(lat_rad, lon_rad)
    return tuple(m[i][0] * v_ned[0] + m[i][1] * v_ned[1] + m[i][2] * v_ned[2] for i in range(3))


def ecef_to_ned(lat_rad: float, lon_rad: float, v_ecef: Vec3) -> Vec3:
    """An ECEF vector expressed in the NED axes at (lat, lon)."""
    m = ned_to_ecef_matrix(lat_rad, lon_rad)
    return tuple(m[0][j] * v_ecef[0] + m[1][j] * v_ecef[1] + m[2][j] * v_ecef[2] for j in range(3))


def ned_to_ecef_quat(lat_rad: float, lon_rad: float) -> Quat:
    """Unit quaternion NED→ECEF at (lat, lon): a rotation by the longitude about z, then by
    −(latitude + π/2) about the new y axis."""
    half_lon, half_tilt = 0.5 * lon_rad, -0.5 * (lat_rad + 0.5 * math.pi)
    return quat_multiply(
        (math.cos(half_lon), 0.0, 0.0, math.sin(half_lon)),
        (math.cos(half_tilt), 0.0, math.sin(half_tilt), 0.0),
    )


def local_ned_m(r_ecef_m: Vec3, origin_geodetic: Vec3) -> Vec3:
    """Position (m) in the local NED frame of an origin (lat rad, lon rad, h m) of an ECEF point."""
    lat0, lon0, _ = origin_geodetic
    o = geodetic_to_ecef(*origin_geodetic)
    return ecef_to_ned(lat0, lon0, (r_ecef_m[0] - o[0], r_ecef_m[1] - o[1], r_ecef_m[2] - o[2]))


def ecef_from_local_ned_m(r_ned_m: Vec3, origin_geodetic: Vec3) -> Vec3:
    """ECEF position (m) of a point given in the local NED frame of an origin (lat rad, lon rad, h m)."""
    lat0, lon0, _ = origin_geodetic
    o = geodetic_to_ecef(*origin_geodetic)
    d = ned_to_ecef(lat0, lon0, r_ned_m)
    return (o[0] + d[0], o[1] + d[1], o[2] + d[2])


def radii_of_curvature_m(lat_rad: float) -> tuple[float, float]:
    """WGS-84 radii of curvature (m) at a geodetic latitude: meridian M and prime vertical N."""
    w = 1.0 - E2 * math.sin(lat_rad) ** 2
    return A_M * (1.0 - E2) / w**1.5, A_M / math.sqrt(w)


def earth_rate_ned_radps(lat_rad: float) -> Vec3:
    """The Earth's rotation relative to inertial space, in the local NED axes at a geodetic latitude
    (rad/s): ``Ω (cos lat, 0, −sin lat)``."""
    return (OMEGA_E_RADPS * math.cos(lat_rad), 0.0, -OMEGA_E_RADPS * math.sin(lat_rad))


@functools.lru_cache(maxsize=16)
def flat_earth_deg_per_m(origin_lat_deg: float) -> tuple[float, float]:
    """Degrees of latitude per metre north and of longitude per metre east at the flat-Earth origin's
    latitude: ``1/M`` and ``1/(N cos lat)`` (rad/m) in degrees, the radii at the origin on the
    ellipsoid. Raises ValueError at or beyond the poles (|lat| ≥ 89.9°: no east scale there)."""
    if not abs(origin_lat_deg) < 89.9:
        raise ValueError(f"flat-Earth origin latitude {origin_lat_deg!r} deg must be within ±89.9")
    lat = math.radians(origin_lat_deg)
    m, n = radii_of_curvature_m(lat)
    return math.degrees(1.0 / m), math.degrees(1.0 / (n * math.cos(lat)))


def flat_earth_geodetic_deg(north_m: float, east_m: float, origin_lat_lon_deg: tuple[float, float]) -> Vec2:
    """(latitude, longitude) in degrees of a point ``north_m``, ``east_m`` from the flat-Earth origin.

    The flat-Earth mapping (as MATLAB's ``flat2lla``): the local north and east distances are arcs
    along the meridian and the parallel of the origin, ``Δlat = n/M``, ``Δlon = e/(N cos lat0)``; the
    height is the flat Earth's own (−d). Longitude wrapped to [−180, 180). A local approximation, for a
    flight area of tens of kilometres around the origin (the scale factors are the origin's).
    """
    k_north, k_east = flat_earth_deg_per_m(origin_lat_lon_deg[0])
    lon = origin_lat_lon_deg[1] + east_m * k_east
    return origin_lat_lon_deg[0] + north_m * k_north, (lon + 180.0) % 360.0 - 180.0


def flat_earth_ned_m(lat_deg: float, lon_deg: float, origin_lat_lon_deg: tuple[float, float]) -> Vec2:
    """(north, east) in metres of a latitude and longitude (deg) from the flat-Earth origin: the
    inverse of :func:`flat_earth_geodetic_deg` (the longitude difference taken the short way round)."""
    k_north, k_east = flat_earth_deg_per_m(origin_lat_lon_deg[0])
    dlon = (lon_deg - origin_lat_lon_deg[1] + 180.0) % 360.0 - 180.0
    return (lat_deg - origin_lat_lon_deg[0]) / k_north, dlon / k_east


# --------------------------------------------------------------------------------------------------
# Gravity
# --------------------------------------------------------------------------------------------------


def gravitation_ecef(r_ecef_m: Vec3) -> Vec3:
    """Gravitational acceleration (mass attraction only, m/s²) of the J2 field at an ECEF position."""
    x, y, z = r_ecef_m
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    k = 1.5 * J2 * A_M * A_M / r2
    zr2 = 5.0 * z * z / r2
    mu_r3 = GM_M3PS2 / (r2 * r)
    return (
        -mu_r3 * x * (1.0 + k * (1.0 - zr2)),
        -mu_r3 * y * (1.0 + k * (1.0 - zr2)),
        -mu_r3 * z * (1.0 + k * (3.0 - zr2)),
    )


def gravitational_potential(r_ecef_m: Vec3) -> float:
    """Potential energy per unit mass (J/kg) of the J2 field: ``−GM/r (1 − J2 (a/r)² P2(z/r))``."""
    x, y, z = r_ecef_m
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    return -GM_M3PS2 / r * (1.0 - J2 * A_M * A_M / r2 * 0.5 * (3.0 * z * z / r2 - 1.0))


def gravity_ecef(r_ecef_m: Vec3) -> Vec3:
    """Gravity (J2 attraction plus the centrifugal term of the Earth's rotation), m/s², in ECEF:
    what a plumb line at rest on the Earth measures."""
    gx, gy, gz = gravitation_ecef(r_ecef_m)
    w2 = OMEGA_E_RADPS * OMEGA_E_RADPS
    return (gx + w2 * r_ecef_m[0], gy + w2 * r_ecef_m[1], gz)


def gravity_ned(lat_rad: float, lon_rad: float, h_m: float) -> Vec3:
    """Gravity (J2 plus centrifugal), m/s², in the local NED axes at a geodetic position."""
    return ecef_to_ned(lat_rad, lon_rad, gravity_ecef(geodetic_to_ecef(lat_rad, lon_rad, h_m)))


def normal_gravity_mps2(lat_rad: float, h_m: float = 0.0) -> float:
    """WGS-84 normal gravity (m/s²): Somigliana on the ellipsoid (TR8350.2 eq. 4-1) and its
    second-order expansion in height (eq. 4-3), valid for heights of a few tens of km."""
    s2 = math.sin(lat_rad) ** 2
    gamma = GAMMA_EQUATOR_MPS2 * (1.0 + _SOMIGLIANA_K * s2) / math.sqrt(1.0 - E2 * s2)
    return gamma * (1.0 - 2.0 / A_M * (1.0 + F + _M_RATIO - 2.0 * F * s2) * h_m + 3.0 * h_m * h_m / A_M**2)


def flat_gravity_ned(h_m: float = 0.0, model: Literal["constant", "inverse_square"] = "constant") -> Vec3:
    """Flat-Earth gravity (m/s², NED, along +d): the constant g0, or g0 (R/(R+h))² with the mean radius
    R = 6 371 008.8 m (IUGG mean of WGS-84) for an altitude ``h_m`` above mean sea level."""
    if model == "constant":
        return (0.0, 0.0, G0_MPS2)
    if model == "inverse_square":
        ratio = 6_371_008.8 / (6_371_008.8 + h_m)
        return (0.0, 0.0, G0_MPS2 * ratio * ratio)
    raise ValueError(f"flat-Earth gravity model must be 'constant' or 'inverse_square', got {model!r}")


# --------------------------------------------------------------------------------------------------
# Rigid body on the rotating Earth
# --------------------------------------------------------------------------------------------------


def initial_state(
    lat_rad: float,
    lon_rad: float,
    h_m: float,
    v_ned_mps: Vec3,
    q_body_to_ned: Quat,
    omega_body_radps: Vec3,
) -> State:
    """Round-Earth state from geodetic position, Earth-relative NED velocity, attitude relative to
    local level and body rates relative to inertial space (rad/s, body axes)."""
    r = geodetic_to_ecef(lat_rad, lon_rad, h_m)
    v = ned_to_ecef(lat_rad, lon_rad, v_ned_mps)
    q = quat_multiply(ned_to_ecef_quat(lat_rad, lon_rad), q_body_to_ned)
    return (*r, *v, *q, *omega_body_radps)


def attitude_ned(x: State) -> Quat:
    """Body→NED quaternion (attitude relative to local level at the body position) of a round-Earth state."""
    lat, lon, _ = ecef_to_geodetic(x[0:3])
    return quat_multiply(quat_conjugate(ned_to_ecef_quat(lat, lon)), x[6:10])


def velocity_ned(x: State) -> Vec3:
    """Earth-relative velocity (m/s) in the local NED axes of a round-Earth state."""
    lat, lon, _ = ecef_to_geodetic(x[0:3])
    return ecef_to_ned(lat, lon, x[3:6])


def derivatives_ecef(props: MassProperties, x: State, force_body_n: Vec3, moment_body_nm: Vec3) -> State:
    """The 13 state rates of a rigid body on the rotating WGS-84 Earth with J2 gravity.

    Forces (N, excluding gravity) and moments (N·m) in body axes about the CG, as for
    :func:`simulator.rigid_body.derivatives`. In the rotating frame::

        ṙ = v
        v̇ = R_eb F/m + g_J2(r) − 2 Ω × v − Ω × (Ω × r)
        q̇ = ½ q ⊗ (0, ω_ib − R_ebᵀ Ω)         (body rates relative to the Earth)
        I ω̇_ib = M − ω_ib × I ω_ib              (Euler's equations in inertial rates)
    """
    rx, ry, rz, vx, vy, vz, qw, qx, qy, qz = x[0:10]
    fx, fy, fz = rotate_body_to_ned(x[6:10], force_body_n)  # body → ECEF (the same rotation formula)
    inv_m = 1.0 / props.mass_kg
    gx, gy, gz = gravitation_ecef((rx, ry, rz))
    w = OMEGA_E_RADPS
    ax = fx * inv_m + gx + 2.0 * w * vy + w * w * rx
    ay = fy * inv_m + gy - 2.0 * w * vx + w * w * ry
    az = fz * inv_m + gz
    # assemble_derivatives gives Euler's equations for ω_ib and ½ q ⊗ (0, ω_ib); the Earth-rate part
    # ½ q ⊗ (0, R_ebᵀ Ω) = ½ (0, Ω) ⊗ q is subtracted here, and ṙ = v replaces its flat-Earth ṙ.
    rates = assemble_derivatives(props, x, ax, ay, az, *moment_body_nm)
    hw = 0.5 * w
    return (
        vx,
        vy,
        vz,
        ax,
        ay,
        az,
        rates[6] + hw * qz,
        rates[7] + hw * qy,
        rates[8] - hw * qx,
        rates[9] - hw * qw,
        rates[10],
        rates[11],
        rates[12],
    )
