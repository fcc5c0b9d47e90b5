"""Landing gear: spring-damper wheel contacts on a flat, level runway (ground plane d = 0, NED).

Each leg is a point fixed in body axes (where the tyre meets the ground with the strut extended).
When the point is below the ground by δ (m), with compression rate δ̇ = its NED down velocity::

    N = max(0, k δ + c δ̇)                                   normal force, up (−d)
    F_roll = −μ_x N sat(v_roll / V_SLIP)                     along the wheel's rolling direction
    F_side = −μ_y N sat(v_side / V_SLIP)                     across it (tyre cornering, to the limit)
    μ_x = μ_roll + brake (μ_brake − μ_roll)                  brake 0..1 (legs with μ_brake > μ_roll)

v_roll and v_side are the point's horizontal ground velocity along and across the wheel, whose
heading is the body x axis turned by the steering angle ``steer_max_rad · rudder/rudder_max`` (the
pedals steer the nosewheel; positive rudder, nose left, steers left). ``sat`` is a linear ramp
clipped to ±1: friction opposes slip fully above V_SLIP and proportionally below, so an aircraft at
rest is held (no stick-slip chatter) and the forces stay smooth for the RK4 integrator. The forces
act at the contact point; their moments about the CG are r × F. Struts do not bend (the contact
point stays fixed in the body), which is the JSBSim "BOGEY" model.

Structure points (wingtips, tail skid, propeller) are not springs: one below the ground is a crash,
as is a touchdown faster than ``max_sink_rate_mps`` (the sim node freezes the aircraft, see
:func:`crash_reason`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from simulator.rigid_body import State, Vec3

V_SLIP_MPS = 0.05
"""Slip speed at which friction reaches its full value (m/s)."""

GEAR_REACH_M = 20.0
"""Above this height of the CG (m) the airframes do not evaluate the gear (no aircraft's wheels hang
lower below its CG)."""


@dataclass(frozen=True)
class GearLeg:
    """One wheel: contact point in body axes about the CG (m), strut stiffness (N/m) and damping
    (N·s/m), rolling, braking and side friction coefficients, steering authority (rad, 0 = fixed)."""

    name: str
    position_body_m: Vec3
    stiffness_npm: float
    damping_nspm: float
    rolling_friction_nd: float
    braking_friction_nd: float
    side_friction_nd: float
    steer_max_rad: float = 0.0

    def __post_init__(self) -> None:
        for key in ("stiffness_npm", "damping_nspm", "rolling_friction_nd", "braking_friction_nd",
                    "side_friction_nd", "steer_max_rad"):  # fmt: skip
            value = getattr(self, key)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"gear leg {self.name!r}: {key} must be finite and ≥ 0, got {value!r}")
        if not self.stiffness_npm > 0.0:
            raise ValueError(f"gear leg {self.name!r}: stiffness_npm must be positive")


@dataclass(frozen=True)
class LandingGear:
    """The wheels, the structure points that must not touch the ground (body m), the crash limit."""

    legs: tuple[GearLeg, ...]
    structure_body_m: tuple[tuple[str, Vec3], ...] = ()
    max_sink_rate_mps: float = 3.0
    """Touchdown sink rate beyond which the landing is a crash (m/s), FAR 23.473-like ≈ 3 m/s."""


def _sat(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def point_height_m(x: State, r_body_m: Vec3) -> float:
    """Height above the ground plane (m, positive up) of a point fixed in the body at ``r_body_m``."""
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    rx, ry, rz = r_body_m
    d = x[2] + 2.0 * (qx * qz - qw * qy) * rx + 2.0 * (qy * qz + qw * qx) * ry
    return -(d + (1.0 - 2.0 * (qx * qx + qy * qy)) * rz)


def gear_forces(gear: LandingGear, x: State, steer_fraction: float, brake: float) -> tuple[float, ...]:
    """(fx, fy, fz N, mx, my, mz N·m) in body axes about the CG from every leg in contact.

    ``steer_fraction`` −1..1 of each leg's steering authority (positive steers left), ``brake`` 0..1.
    """
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    # body→NED rotation matrix rows
    r00, r01, r02 = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy)
    r10, r11, r12 = 2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz - qw * qx)
    r20, r21, r22 = 2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy)
    u, v, w, p, q, r = x[3], x[4], x[5], x[10], x[11], x[12]
    fx = fy = fz = mx = my = mz = 0.0
    for leg in gear.legs:
        rx, ry, rz = leg.position_body_m
        depth = x[2] + r20 * rx + r21 * ry + r22 * rz
        if depth <= 0.0:
            continue
        # velocity of the point: body v + ω × r, then in NED
        vbx, vby, vbz = u + q * rz - r * ry, v + r * rx - p * rz, w + p * ry - q * rx
        vn = r00 * vbx + r01 * vby + r02 * vbz
        ve = r10 * vbx + r11 * vby + r12 * vbz
        vd = r20 * vbx + r21 * vby + r22 * vbz
        normal = leg.stiffness_npm * depth + leg.damping_nspm * vd
        if normal <= 0.0:
            continue
        # wheel heading: body x turned by the steering angle about body z (left steer = negative yaw)
        steer = -leg.steer_max_rad * steer_fraction
        cs, ss = math.cos(steer), math.sin(steer)
        tn, te = r00 * cs + r01 * ss, r10 * cs + r11 * ss
        norm = math.hypot(tn, te)
        if norm < 1e-9:  # wheel axis vertical: no rolling direction (an attitude that is a crash anyway)
            continue
        tn, te = tn / norm, te / norm
        v_roll = vn * tn + ve * te
        v_side = -vn * te + ve * tn
        mu_x = leg.rolling_friction_nd + brake * max(leg.braking_friction_nd - leg.rolling_friction_nd, 0.0)
        f_roll = -mu_x * normal * _sat(v_roll / V_SLIP_MPS)
        f_side = -leg.side_friction_nd * normal * _sat(v_side / V_SLIP_MPS)
        f_n = f_roll * tn - f_side * te
        f_e = f_roll * te + f_side * tn
        f_d = -normal
        # NED → body (transpose)
        bx = r00 * f_n + r10 * f_e + r20 * f_d
        by = r01 * f_n + r11 * f_e + r21 * f_d
        bz = r02 * f_n + r12 * f_e + r22 * f_d
        fx += bx
        fy += by
        fz += bz
        mx += ry * bz - rz * by
        my += rz * bx - rx * bz
        mz += rx * by - ry * bx
    return fx, fy, fz, mx, my, mz


def with_gear_forces(
    gear: LandingGear | None, x: State, forces: tuple[float, ...], steer_fraction: float, brake: float
) -> tuple[float, ...]:
    """``forces`` (fx, fy, fz N, mx, my, mz N·m, body axes about the CG) plus the wheels' (see
    :func:`gear_forces`) when the CG is within ``GEAR_REACH_M`` of the ground; as they are without gear
    or higher up (so flight far from the ground does not look at the wheels)."""
    if gear is None or not x[2] > -GEAR_REACH_M:
        return forces
    fx, fy, fz, mx, my, mz = forces
    gx, gy, gz, gl, gm, gn = gear_forces(gear, x, steer_fraction, brake)
    return fx + gx, fy + gy, fz + gz, mx + gl, my + gm, mz + gn


def crash_reason(gear: LandingGear | None, x: State, x_next: State, dt_s: float) -> str:
    """Why the step from ``x`` to ``x_next`` is a crash, or "" if it is not.

    Without gear any ground contact (CG below the ground) is a crash. With gear: a structure point
    below the ground, or a wheel touching down while the CG sinks faster than the limit.
    """
    if gear is None:
        return "ground contact (no landing gear); holding the aircraft" if x_next[2] > 0.0 else ""
    for name, point in gear.structure_body_m:
        if point_height_m(x_next, point) < 0.0:
            return f"crash: {name} struck the ground; holding the aircraft"
    sink_mps = (x_next[2] - x[2]) / dt_s
    if sink_mps > gear.max_sink_rate_mps:
        for leg in gear.legs:
            if point_height_m(x_next, leg.position_body_m) < 0.0 <= point_height_m(x, leg.position_body_m):
                return (
                    f"crash: touchdown on {leg.name} at {sink_mps:.2f} m/s sink rate "
                    f"(limit {gear.max_sink_rate_mps:g} m/s); holding the aircraft"
                )
    if x_next[2] > 0.0:
        return "crash: the fuselage went below the ground; holding the aircraft"
    return ""
