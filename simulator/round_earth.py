"""Flying on the round, rotating Earth (WGS-84 ellipsoid, J2 gravity): the airframe on an ECEF state.

The loop's state is the round-Earth state of :mod:`simulator.earth` (ECEF position, Earth-relative
velocity in ECEF axes, body→ECEF quaternion, body rates relative to inertial space) followed by the
model's own states. Everything that is not the equations of motion (the aerodynamics, the engine, the
gear, the air's motion, the State's air data) sees its *local* state (:func:`local_state`): the
flat-Earth 13-state at the aircraft's own position, with the local NED north and east of the
flat-Earth origin (:func:`simulator.earth.flat_earth_ned_m`), the geodetic height, the Earth-relative
velocity in body axes, the attitude relative to local level and the body rates relative to the Earth
(what the air, fixed to the Earth, sees). :func:`ecef_state` is the inverse, so a scenario's start (a
local state) becomes the loop's.

The state rates: the flat airframe's rates of the local state give the body force and moment exactly
(the rigid-body equations solved back for them: F = m (v̇ − R_nbᵀ g0 + ω × v), M = I ω̇ + ω × I ω, so
aero, thrust, gear and the Cmα̇ term are all in, each written once in :mod:`simulator.airframe`), and
:func:`simulator.earth.derivatives_ecef` moves the body with them on the rotating Earth. The model's
own states (actuators, engine) keep their flat rates.
"""

from __future__ import annotations

import math

import msgspec

from simulator import airframe, earth
from simulator.aircraft import AircraftModel
from simulator.messages import Controls, State
from simulator.rigid_body import State as Vector
from simulator.rigid_body import (
    quat_conjugate,
    quat_multiply,
    rk4_step,
    rotate_body_to_ned,
    rotate_ned_to_body,
    translational_acceleration,
)


def local_state(x: Vector, origin_lat_lon_deg: tuple[float, float]) -> Vector:
    """The local flat-Earth state (13 + the model's own) of round-Earth state ``x`` (module docstring)."""
    lat, lon, h = earth.ecef_to_geodetic((x[0], x[1], x[2]))
    q_bn = quat_multiply(quat_conjugate(earth.ned_to_ecef_quat(lat, lon)), (x[6], x[7], x[8], x[9]))
    v_body = rotate_ned_to_body(q_bn, earth.ecef_to_ned(lat, lon, (x[3], x[4], x[5])))
    w_ie = rotate_ned_to_body(q_bn, earth.earth_rate_ned_radps(lat))
    north, east = earth.flat_earth_ned_m(math.degrees(lat), math.degrees(lon), origin_lat_lon_deg)
    return (
        north, east, -h, *v_body, *q_bn, x[10] - w_ie[0], x[11] - w_ie[1], x[12] - w_ie[2], *x[13:],
    )  # fmt: skip


def ecef_state(x_local: Vector, origin_lat_lon_deg: tuple[float, float]) -> Vector:
    """The round-Earth state of a local state (the inverse of :func:`local_state`)."""
    lat_deg, lon_deg = earth.flat_earth_geodetic_deg(x_local[0], x_local[1], origin_lat_lon_deg)
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    q_bn = (x_local[6], x_local[7], x_local[8], x_local[9])
    v_ned = rotate_body_to_ned(q_bn, (x_local[3], x_local[4], x_local[5]))
    w_ie = rotate_ned_to_body(q_bn, earth.earth_rate_ned_radps(lat))
    omega_ib = (x_local[10] + w_ie[0], x_local[11] + w_ie[1], x_local[12] + w_ie[2])
    return earth.initial_state(lat, lon, -x_local[2], v_ned, q_bn, omega_ib) + tuple(x_local[13:])


def derivatives(
    model: AircraftModel,
    x: Vector,
    controls: Controls,
    origin_lat_lon_deg: tuple[float, float],
    air: airframe.AirMotion | None = None,
    brake: float = 0.0,
) -> Vector:
    """The rates of round-Earth state ``x`` (module docstring) under ``controls``, in the air's
    motion ``air`` (local NED wind, body gusts), wheel brakes ``brake`` 0..1."""
    local = local_state(x, origin_lat_lon_deg)
    rates = airframe.derivatives(model, local, controls, air, brake)
    props = model.mass_properties
    kinematic = translational_acceleration(1.0 / props.mass_kg, local, 0.0, 0.0, 0.0)
    force = tuple(props.mass_kg * (rates[3 + i] - kinematic[i]) for i in range(3))
    p, q, r = local[10], local[11], local[12]
    inertia = props.inertia_kgm2
    h_body = [sum(inertia[i][j] * (p, q, r)[j] for j in range(3)) for i in range(3)]
    moment = (
        sum(inertia[0][j] * rates[10 + j] for j in range(3)) + q * h_body[2] - r * h_body[1],
        sum(inertia[1][j] * rates[10 + j] for j in range(3)) + r * h_body[0] - p * h_body[2],
        sum(inertia[2][j] * rates[10 + j] for j in range(3)) + p * h_body[1] - q * h_body[0],
    )
    return (*earth.derivatives_ecef(props, x[:13], force, moment), *rates[13:])


def step(
    model: AircraftModel,
    x: Vector,
    controls: Controls,
    dt_s: float,
    origin_lat_lon_deg: tuple[float, float],
    air: airframe.AirMotion | None = None,
    brake: float = 0.0,
) -> Vector:
    """The round-Earth state after ``dt_s`` s under constant ``controls`` and air (one RK4 step)."""
    return rk4_step(lambda s: derivatives(model, s, controls, origin_lat_lon_deg, air, brake), x, dt_s)


def step_local(
    model: AircraftModel,
    x_local: Vector,
    controls: Controls,
    dt_s: float,
    air: airframe.AirMotion | None = None,
    brake: float = 0.0,
    *,
    origin_lat_lon_deg: tuple[float, float],
) -> Vector:
    """:func:`step` on the round-Earth state of the local state ``x_local``, as a local state again
    (the two are each other's inverse to rounding, so the sim loop keeps the local one); the
    signature of :func:`simulator.airframe.step` plus the origin."""
    x = step(model, ecef_state(x_local, origin_lat_lon_deg), controls, dt_s, origin_lat_lon_deg, air, brake)
    return local_state(x, origin_lat_lon_deg)


def state_message(
    model: AircraftModel,
    x_local: Vector,
    controls: Controls,
    tick: int,
    dt_ns: int,
    air: airframe.AirMotion | None = None,
    origin_lat_lon_deg: tuple[float, float] = (0.0, 0.0),
) -> State:
    """:func:`simulator.sim_node.state_message` of a local state on the round Earth: the same, but the
    body rates relative to inertial space (the local state's are relative to the Earth)."""
    from simulator.sim_node import state_message as local_message

    state = local_message(model, x_local, controls, tick, dt_ns, air, origin_lat_lon_deg)
    lat_rad = math.radians(state.lat_deg)
    w_ie = rotate_ned_to_body(
        (x_local[6], x_local[7], x_local[8], x_local[9]), earth.earth_rate_ned_radps(lat_rad)
    )
    omega_ib = (x_local[10] + w_ie[0], x_local[11] + w_ie[1], x_local[12] + w_ie[2])
    return msgspec.structs.replace(state, omega_body_radps=omega_ib)
