"""Landing gear: spring-damper wheel contacts with elastic (bristle) tyres on a flat, level runway
(ground plane d = 0, NED).

Each leg is a point fixed in body axes (where the tyre meets the ground with the strut extended).
When the point is below the ground by δ (m), with compression rate δ̇ = its NED down velocity::

    N = max(0, k δ + c δ̇)                                   normal force, up (−d)

Along the wheel's rolling direction (x) and across it (y) the tyre's contact patch is held to the
ground by an elastic deflection z (m, one per direction and leg: state of the airframe, the last
``2 × legs`` values of the state tuple, see :func:`tyre_states`), with stiffness k_t (N/m) and damping
c_t (N·s/m). With v the contact point's horizontal ground velocity along that direction (the slip)::

    F* = k_t z + c_t v                          the force that would hold the patch (sticking)
    L  = N μ (1 + (s − 1) / (1 + (v / V_STRIBECK)²))    what friction can give: static s μ at rest,
                                                 the kinetic μ once sliding (s = static_friction_factor)
    sticking, |F*| ≤ L:  ż = v,                F = F*
    sliding,  |F*| > L:  ż = (±L − k_t z)/c_t,  F = ±L  (the sign of F*)
    tyre force on the aircraft: −F along that direction

μ_x = μ_roll + brake (μ_brake − μ_roll) (brake 0..1, legs with μ_brake > μ_roll), μ_y = μ_side. The
two branches meet where |F*| = L, so the rates are continuous in the state (piecewise smooth, what
RK4 needs). Under a tangential load below the static limit the deflection takes the load and the
contact point comes to rest: an aircraft held on its brakes, or parked on a slope below the friction
angle, stands still (no creep). Above the limit it slides with the kinetic friction. A wheel off the
ground (N = 0, so L = 0) relaxes its deflection at k_t/c_t; far from the ground (CG higher than
``GEAR_REACH_M``) the deflections relax the same way without the legs being evaluated.

The wheel's heading is the body x axis turned by the steering angle ``steer_max_rad · rudder/rudder_max``
(the pedals steer the nosewheel; positive rudder, nose left, steers left); the deflections are in
the wheel's axes. The forces act at the contact point; their moments about the CG are r × F. Struts
do not bend (the contact point stays fixed in the body), which is the JSBSim "BOGEY" model.

Structure points (wingtips, tail skid, propeller) are not springs: one below the ground is a crash,
as is a touchdown faster than ``max_sink_rate_mps`` (the sim node freezes the aircraft, see
:func:`crash_reason`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Final

from simulator.codegen import compile_function
from simulator.rigid_body import State, Vec3

V_STRIBECK_MPS = 0.1
"""Slip speed (m/s) over which the friction falls from the static to the kinetic value (the Stribeck
curve as a rational function: half-way at this speed). ASSUMED: only below it does the friction
exceed the kinetic value by much (1 % of the difference at 1 m/s), so the braked-stop distance
hardly depends on it, and 0.1 m/s keeps the fall smooth for the integrator at the loop rates."""

TYRE_DAMPING_TIME_S = 0.1
"""Default tyre damping over stiffness c_t/k_t, s. With the default stiffness (the strut's) the
motions of the C172 and the F-16 braked at rest on their tyres are damped at 0.37–0.8 of critical
(roots of the Jacobian of the full rates: fore-aft/pitch 3.9 and 4.7 rad/s, ζ 0.75 and 0.57; yaw 8.5
and 7.0 rad/s, ζ 0.43 and 0.37; roll/sideways 9.7 and 5.4 rad/s, ζ 0.79 and 0.52), and a deflection
relaxes in 0.1 s once the wheel slides or leaves the ground."""

STATES_PER_LEG = 2
"""Tyre deflection states per leg: along the wheel (x) and across it (y), m."""

GEAR_REACH_M = 20.0
"""Above this height of the CG (m) the airframes do not evaluate the gear (no aircraft's wheels hang
lower below its CG)."""


@dataclass(frozen=True)
class GearLeg:
    """One wheel: contact point in body axes about the CG (m), strut stiffness (N/m) and damping
    (N·s/m), rolling, braking and side friction coefficients (kinetic, the sliding values), steering
    authority (rad, 0 = fixed), the tyre's stiffness (N/m) and damping (N·s/m) along and across the
    wheel (None: the strut's stiffness, and ``TYRE_DAMPING_TIME_S`` times the tyre's stiffness), and
    the static friction over the kinetic (≥ 1)."""

    name: str
    position_body_m: Vec3
    stiffness_npm: float
    damping_nspm: float
    rolling_friction_nd: float
    braking_friction_nd: float
    side_friction_nd: float
    steer_max_rad: float = 0.0
    tyre_stiffness_npm: float | None = None
    tyre_damping_nspm: float | None = None
    static_friction_factor_nd: float = 1.0

    def __post_init__(self) -> None:
        if self.tyre_stiffness_npm is None:
            object.__setattr__(self, "tyre_stiffness_npm", self.stiffness_npm)
        if self.tyre_damping_nspm is None and isinstance(self.tyre_stiffness_npm, float | int):
            object.__setattr__(self, "tyre_damping_nspm", TYRE_DAMPING_TIME_S * self.tyre_stiffness_npm)
        for key in ("stiffness_npm", "damping_nspm", "rolling_friction_nd", "braking_friction_nd",
                    "side_friction_nd", "steer_max_rad", "tyre_stiffness_npm", "tyre_damping_nspm",
                    "static_friction_factor_nd"):  # fmt: skip
            value = getattr(self, key)
            if not (isinstance(value, float | int) and value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"gear leg {self.name!r}: {key} must be finite and ≥ 0, got {value!r}")
        for key in ("stiffness_npm", "tyre_stiffness_npm", "tyre_damping_nspm"):
            if not getattr(self, key) > 0.0:
                raise ValueError(f"gear leg {self.name!r}: {key} must be positive")
        if not self.static_friction_factor_nd >= 1.0:
            raise ValueError(
                f"gear leg {self.name!r}: static_friction_factor_nd must be ≥ 1 (static friction is not "
                f"below the kinetic), got {self.static_friction_factor_nd!r}"
            )


@dataclass(frozen=True)
class LandingGear:
    """The wheels, the structure points that must not touch the ground (body m), the crash limit."""

    legs: tuple[GearLeg, ...]
    structure_body_m: tuple[tuple[str, Vec3], ...] = ()
    max_sink_rate_mps: float = 3.0
    """Touchdown sink rate beyond which the landing is a crash (m/s), FAR 23.473-like ≈ 3 m/s."""


def n_tyre_states(gear: LandingGear | None) -> int:
    """How many tyre deflection states the gear adds at the end of the airframe's state (0 without)."""
    return 0 if gear is None else STATES_PER_LEG * len(gear.legs)


def rest_deflections(gear: LandingGear | None) -> tuple[float, ...]:
    """The tyre deflections of an unloaded tyre (all zero, m): the state tail of a start or a trim."""
    return (0.0,) * n_tyre_states(gear)


def tyre_states(gear: LandingGear, x: State) -> tuple[tuple[float, float], ...]:
    """Each leg's tyre deflection (along, across the wheel; m) in the state ``x`` (its last values)."""
    first = len(x) - n_tyre_states(gear)
    return tuple((x[first + 2 * i], x[first + 2 * i + 1]) for i in range(len(gear.legs)))


def tyre_state_names(gear: LandingGear | None) -> tuple[str, ...]:
    """Names of the tyre states in state order: ``tyre_<leg>_x`` (along the wheel), ``tyre_<leg>_y``."""
    if gear is None:
        return ()
    return tuple(f"tyre_{leg.name}_{axis}" for leg in gear.legs for axis in ("x", "y"))


def point_height_m(x: State, r_body_m: Vec3) -> float:
    """Height above the ground plane (m, positive up) of a point fixed in the body at ``r_body_m``."""
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    rx, ry, rz = r_body_m
    d = x[2] + 2.0 * (qx * qz - qw * qy) * rx + 2.0 * (qy * qz + qw * qx) * ry
    return -(d + (1.0 - 2.0 * (qx * qx + qy * qy)) * rz)


def _packed(gear: LandingGear) -> tuple[tuple[float, ...], ...]:
    """Each leg's numbers in a flat tuple for the hot path (cached on the gear instance): position,
    strut k and c, tyre k_t and c_t, rolling friction, braking minus rolling (≥ 0), side friction,
    steering authority, static factor − 1."""
    cached = gear.__dict__.get("_packed")
    if cached is None:
        cached = tuple(
            (
                *leg.position_body_m,
                leg.stiffness_npm,
                leg.damping_nspm,
                leg.tyre_stiffness_npm,
                leg.tyre_damping_nspm,
                leg.rolling_friction_nd,
                max(leg.braking_friction_nd - leg.rolling_friction_nd, 0.0),
                leg.side_friction_nd,
                leg.steer_max_rad,
                leg.static_friction_factor_nd - 1.0,
            )
            for leg in gear.legs
        )
        object.__setattr__(gear, "_packed", cached)  # derived data, not part of the gear's value
    return cached


def _tyre(
    z: float, v: float, k: float, c: float, kinetic_n: float, static_excess: float
) -> tuple[float, float]:
    """(F N, ż m/s) of one tyre direction: deflection ``z`` m, slip ``v`` m/s, stiffness ``k`` N/m,
    damping ``c`` N·s/m, kinetic friction limit ``kinetic_n`` N, static over kinetic friction minus 1
    ``static_excess`` (see the module docstring). The force on the aircraft is −F."""
    limit = kinetic_n
    if static_excess:
        s = v / V_STRIBECK_MPS
        limit *= 1.0 + static_excess / (1.0 + s * s)
    force = k * z + c * v
    if force > limit:
        return limit, (limit - k * z) / c
    if force < -limit:
        return -limit, (-limit - k * z) / c
    return force, v


def gear_reactions(gear: LandingGear, x: State, steer_fraction: float, brake: float) -> tuple[float, ...]:
    """(fx, fy, fz N, mx, my, mz N·m) in body axes about the CG from every leg in contact, then the
    rates of the tyre deflections (m/s, in state order: each leg's along and across the wheel).

    ``steer_fraction`` −1..1 of each leg's steering authority (positive steers left), ``brake`` 0..1.
    """
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    # body→NED rotation matrix rows
    r00, r01, r02 = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy)
    r10, r11, r12 = 2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz - qw * qx)
    r20, r21, r22 = 2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy)
    u, v, w, p, q, r = x[3], x[4], x[5], x[10], x[11], x[12]
    fx = fy = fz = mx = my = mz = 0.0
    rates: list[float] = []
    i = len(x) - STATES_PER_LEG * len(gear.legs)
    for rx, ry, rz, k, c, kt, ct, mu_roll, mu_brake, mu_side, steer_max, static_excess in _packed(gear):
        zx, zy = x[i], x[i + 1]
        i += STATES_PER_LEG
        depth = x[2] + r20 * rx + r21 * ry + r22 * rz
        normal = 0.0
        if depth > 0.0:
            # velocity of the point: body v + ω × r, then in NED
            vbx, vby, vbz = u + q * rz - r * ry, v + r * rx - p * rz, w + p * ry - q * rx
            vd = r20 * vbx + r21 * vby + r22 * vbz
            normal = k * depth + c * vd
        if normal > 0.0:
            # wheel heading: body x turned by the steering angle about body z (left steer = negative yaw)
            if steer_max:
                steer = -steer_max * steer_fraction
                cs, ss = math.cos(steer), math.sin(steer)
                tn, te = r00 * cs + r01 * ss, r10 * cs + r11 * ss
            else:
                tn, te = r00, r10
            norm = math.hypot(tn, te)
            if norm < 1e-9:  # wheel axis vertical: no rolling direction (an attitude that is a crash anyway)
                normal = 0.0
        if normal <= 0.0:  # off the ground: the deflections relax
            rates += (-kt * zx / ct, -kt * zy / ct)
            continue
        tn, te = tn / norm, te / norm
        vn = r00 * vbx + r01 * vby + r02 * vbz
        ve = r10 * vbx + r11 * vby + r12 * vbz
        f_roll, dzx = _tyre(
            zx, vn * tn + ve * te, kt, ct, (mu_roll + brake * mu_brake) * normal, static_excess
        )
        f_side, dzy = _tyre(zy, ve * tn - vn * te, kt, ct, mu_side * normal, static_excess)
        rates += (dzx, dzy)
        f_n = -f_roll * tn + f_side * te
        f_e = -f_roll * te - f_side * tn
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
    return (fx, fy, fz, mx, my, mz, *rates)


def gear_forces(gear: LandingGear, x: State, steer_fraction: float, brake: float) -> tuple[float, ...]:
    """(fx, fy, fz N, mx, my, mz N·m) in body axes about the CG from every leg in contact (the forces
    of :func:`gear_reactions`), with the tyre deflections of the state ``x``."""
    return gear_reactions(gear, x, steer_fraction, brake)[:6]


def leg_loads_n(gear: LandingGear, x: State) -> tuple[float, ...]:
    """Each leg's strut force N (N, ≥ 0, pushing the aircraft up, along NED −d) at the state ``x``."""
    loads = []
    for leg in gear.legs:
        depth = -point_height_m(x, leg.position_body_m)
        if depth <= 0.0:
            loads.append(0.0)
            continue
        rx, ry, rz = leg.position_body_m
        qw, qx, qy, qz = x[6], x[7], x[8], x[9]
        u, v, w, p, q, r = x[3], x[4], x[5], x[10], x[11], x[12]
        vbx, vby, vbz = u + q * rz - r * ry, v + r * rx - p * rz, w + p * ry - q * rx
        vd = 2.0 * (qx * qz - qw * qy) * vbx + 2.0 * (qy * qz + qw * qx) * vby
        vd += (1.0 - 2.0 * (qx * qx + qy * qy)) * vbz
        loads.append(max(0.0, leg.stiffness_npm * depth + leg.damping_nspm * vd))
    return tuple(loads)


def tyre_relaxation(gear: LandingGear, x: State) -> tuple[float, ...]:
    """The tyre deflection rates (m/s) with every wheel off the ground: each relaxes at k_t/c_t."""
    n = STATES_PER_LEG * len(gear.legs)
    tail = x[len(x) - n :]
    if not any(tail):  # relaxed (the usual case in flight)
        return tail
    rates = gear.__dict__.get("_relaxation")
    if rates is None:
        rates = tuple(-leg.tyre_stiffness_npm / leg.tyre_damping_nspm for leg in gear.legs for _ in "xy")
        object.__setattr__(gear, "_relaxation", rates)  # derived data, not part of the gear's value
    return tuple(a * z for a, z in zip(rates, tail, strict=True))


WITH_GEAR_FORCES_SOURCE: Final = (
    "if gear is None:",
    "    tail = ()",
    "elif x[2] > -GEAR_REACH_M:",
    "    g = gear_reactions(gear, x, steer_fraction, brake)",
    "    fx, fy, fz, mx, my, mz = fx + g[0], fy + g[1], fz + g[2], mx + g[3], my + g[4], mz + g[5]",
    "    tail = g[6:]",
    "else:",
    "    tail = x[tyre_start:]",
    "    if any(tail):  # not relaxed yet (relaxed, the deflections are all zero, as are their rates)",
    "        tail = tyre_relaxation(gear, x)",
)
"""Source lines adding the wheels' forces to the locals ``fx, fy, fz, mx, my, mz`` (body, about the CG)
when the CG is within ``GEAR_REACH_M`` of the ground, and setting ``tail``, the tyre deflection rates
(higher up relaxing; none without gear), from the locals ``gear``, ``x``, ``steer_fraction``,
``brake`` and ``tyre_start`` (the index of the first tyre state in ``x``); the names of
:data:`GEAR_SOURCE_NAMESPACE` bound. The one copy behind
:func:`with_gear_forces` and the aircraft's generated rates."""

GEAR_SOURCE_NAMESPACE: Final = {
    "GEAR_REACH_M": GEAR_REACH_M,
    "gear_reactions": gear_reactions,
    "tyre_relaxation": tyre_relaxation,
}


with_gear_forces: Callable[
    [LandingGear | None, State, tuple[float, ...], float, float], tuple[float, ...]
] = compile_function(
    "with_gear_forces",
    [
        "def with_gear_forces(gear, x, forces, steer_fraction, brake):",
        "    fx, fy, fz, mx, my, mz = forces",
        "    tyre_start = len(x) - n_tyre_states(gear)",
        *(f"    {line}" for line in WITH_GEAR_FORCES_SOURCE),
        "    return (fx, fy, fz, mx, my, mz, *tail)",
    ],
    {**GEAR_SOURCE_NAMESPACE, "n_tyre_states": n_tyre_states},
)
with_gear_forces.__doc__ = """with_gear_forces(gear, x, forces, steer_fraction, brake)

``forces`` (a tuple: fx, fy, fz N, mx, my, mz N·m, body axes about the CG) plus the wheels' (see
:func:`gear_reactions`) when the CG is within ``GEAR_REACH_M`` of the ground, followed by the tyre
deflection rates (m/s; higher up relaxing, :func:`tyre_relaxation`: flight far from the ground does not
look at the wheels); the six forces alone without gear (:data:`WITH_GEAR_FORCES_SOURCE`)."""


def touchdown_leg(gear: LandingGear | None, x: State, x_next: State) -> GearLeg | None:
    """The leg that touches the ground in the step from ``x`` to ``x_next`` with every wheel in the air
    before it (a touchdown, or a bounce's next one), or None. Of two touching in the same step, the
    deeper."""
    if gear is None or -x_next[2] > GEAR_REACH_M:
        return None
    if any(point_height_m(x, leg.position_body_m) <= 0.0 for leg in gear.legs):
        return None
    first = min(gear.legs, key=lambda leg: point_height_m(x_next, leg.position_body_m))
    return first if point_height_m(x_next, first.position_body_m) <= 0.0 else None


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
