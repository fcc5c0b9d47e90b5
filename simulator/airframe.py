"""The airframe: atmosphere + aircraft model + rigid body, as pure functions of (model, state, controls).

State: the 13-tuple of :mod:`simulator.rigid_body` (NED position m, body velocity m/s, quaternion
body→NED, body rates rad/s), followed by the model's own states, if any (``n_states(model)`` in all:
13 for a derivative model, whose surfaces and engine follow their commands at once; 17 for a DAVE-ML
aircraft: + elevator, aileron, rudder positions, rad, + engine power state, %, see
:mod:`simulator.daveml.aircraft`), and last, for an aircraft with landing gear, two tyre deflections
per leg (m, :func:`simulator.gear.tyre_states`; zero at rest unloaded, ``gear.rest_deflections``).
Controls: :class:`simulator.messages.Controls`, clamped here to the
model's limits (surfaces ± their limit, throttle 0..1); with actuators they are the commands.

Every kind of model gives two functions of (state, δe, δa, δr, throttle): the state rates, and the
forces and air data (see :func:`dynamics`); everything here is written once over those.

Forces of the derivative model (about the reference condition, see ``data/aircraft/*.toml``)::

    V = |(u, v, w)|, α = atan2(w, u), β = asin(v / V), q̄ = ½ ρ V², ρ from the 1976 atmosphere at h = −d
    CL = CL0 + CLα α + CLq q̂ + CLδe δe            lift  q̄ S CL along (sin α, 0, −cos α)  (⊥ V, x-z plane)
    CD = CDp + CDf + K CL² + CDβ|β| + CDδe|δe|     drag  q̄ S CD along −(u, v, w)/V
    (with ``[ground_effect]``, near the ground: CL0 + CLα α times k_CL(h/b), CDf + K CL² times k_CD(h/b),
    the CL there without ground effect: :mod:`simulator.ground_effect`; at the flaps' position, CL0 and
    Cm0 carry their increments and CDf is their drag, :mod:`simulator.flaps`; 0 without)
    CY = CYβ β + CYp p̂ + CYr r̂ + CYδa δa + CYδr δr  side  q̄ S CY along body y
    (CYp, CYr, Clp, Clr, Cnp, Cnr plus their tables in α where the file gives them,
    :mod:`simulator.alpha_tables`)
    T  = η_p P / sqrt(V² + V_s²), P = throttle P_max (σ − 0.117)/0.883    along body x, through the CG
         (constant power; or, with ``max_thrust_n``, constant thrust T = throttle T_max (σ − 0.117)/0.883)
    Cm = Cm0 + Cmα α + Cmq q̂ + Cmα̇ α̇̂ + Cmδe δe     M = q̄ S c̄ Cm
    Cl = Clβ β + Clp p̂ + Clr r̂ + Clδa δa + Clδr δr  L = q̄ S b Cl   (Cn likewise, N = q̄ S b Cn)
    (moments about the model's moment reference point r, 0 by default; the aerodynamic force F acts
    there and adds r × F about the CG, in body axes: JSBSim's aerodynamic reference point)

with q̂ = q c̄/(2V), p̂ = p b/(2V), r̂ = r b/(2V), α̇̂ = α̇ c̄/(2V). An aircraft with a ``[propeller]``
takes its thrust from :class:`simulator.propulsion.FixedPitchPropeller` instead (V along the body x
axis, plus the moment of a thrust line below the CG). An aircraft with landing gear adds the wheel
forces of :func:`simulator.gear.gear_reactions` (steering from the rudder, brakes from ``brake``) to the
rates and to the specific force, when within :data:`simulator.gear.GEAR_REACH_M` of the ground, and
the rates of its tyre deflections to the state rates.

**The air's motion** (:class:`AirMotion`, optional everywhere, still air by default): the forces and
air data are those of the state relative to the air (:func:`air_relative_state`: velocity minus
wind and gust, rates minus gust rates); the kinematics and the gear use the state itself. The sim
node computes the AirMotion once per tick (wind then turbulence) and holds it over the RK4 stages.

The model has no CLα̇, so α̇ enters only the pitching moment: the translational accelerations are
computed first, α̇ = (u ẇ − w u̇)/(u² + w²) follows exactly from them (with the air-relative u, w),
then the moments (no algebraic loop, no lag). The derivative evaluation is written with plain floats
and :mod:`math` for speed, and each model's rates are one generated function: the equations are kept
once, as source lines (the forces, thrust and Cmα̇ here, the gear's hook in :mod:`simulator.gear`, the
rigid body's in :mod:`simulator.rigid_body`, the propeller's in :mod:`simulator.propulsion`), from
which both the rates and the separate functions (the model's forces and thrust,
:func:`simulator.rigid_body.translational_acceleration`, ...) are compiled, and each model's AB2 step
(:func:`step_ab2`) is one generated function with its rates written in.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from functools import partial
from typing import Final, NamedTuple

from simulator.aircraft import AircraftModel, FixedWingModel
from simulator.alpha_tables import SOURCE_NAMES
from simulator.atmosphere import (
    ISA_NAMESPACE,
    ISA_SOURCE,
    RHO0_KGPM3,
    Atmosphere,
    calibrated_airspeed_mps,
    isa,
)
from simulator.codegen import FunctionSource, compile_function, indented
from simulator.daveml.aircraft import DaveMLAircraft
from simulator.flaps import flaps_of
from simulator.gear import (
    GEAR_REACH_M,
    GEAR_SOURCE_NAMESPACE,
    WITH_GEAR_FORCES_SOURCE,
    LandingGear,
    gear_forces,
    n_tyre_states,
    point_height_m,
)
from simulator.ground_effect import GROUND_EFFECT_SOURCE, ground_effect_namespace
from simulator.integrators import AB2_RESTART_CONDITION, Ab2History, ab2_step, ab2_update_source
from simulator.messages import Controls
from simulator.messages import State as StateMessage
from simulator.rigid_body import (
    AIR_RELATIVE_LOCALS,
    AIR_RELATIVE_OF_STATE_SOURCE,
    ATTITUDE_TERMS_SOURCE,
    RIGID_BODY_LOCALS,
    RIGID_BODY_NAMESPACE,
    TRANSLATIONAL_ACCELERATION_SOURCE,
    State,
    Vec3,
    quat_to_euler,
    rigid_body_rates_source,
    rk4_step,
    rotate_body_to_ned,
    translational_acceleration,
)

_V_MIN_MPS = 1e-3
"""Airspeed floor for the nondimensional rates and the drag direction (avoids 0/0 at rest), m/s."""

_NAN_ATMOSPHERE = Atmosphere(math.nan, math.nan, math.nan, math.nan)


class AirMotion(NamedTuple):
    """The air's motion at the aircraft during one tick (held constant over the tick's RK4 stages).

    ``wind_ned_mps``: the mean wind, the air's velocity over the ground in NED (m/s), e.g. from
    :meth:`simulator.wind.WindField.velocity_ned_mps`; ``gust_body_mps`` and ``gust_body_radps``: the
    turbulence's gust velocity (m/s) and angular velocity (rad/s) in body axes, e.g. a
    :class:`simulator.turbulence.Gust`. The aerodynamics see the air-relative velocity
    ``v_body − R_nbᵀ w_ned − gust`` and the air-relative rates ``ω − gust rates``.
    """

    wind_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    gust_body_mps: Vec3 = (0.0, 0.0, 0.0)
    gust_body_radps: Vec3 = (0.0, 0.0, 0.0)

    @classmethod
    def from_gust(cls, wind_ned_mps: Vec3, gust: tuple[float, ...]) -> AirMotion:
        """From a wind (NED, m/s) and a 6-tuple gust (u, v, w m/s, p, q, r rad/s, body axes)."""
        return cls(wind_ned_mps, (gust[0], gust[1], gust[2]), (gust[3], gust[4], gust[5]))


CALM = AirMotion()
"""Still air: the airframe's default."""


AIR_RELATIVE_SOURCE: Final = (
    "if air is None:",
    f"    {AIR_RELATIVE_LOCALS} = x[3], x[4], x[5], x[10], x[11], x[12]",
    "else:",
    "    (wn, we, wd), (gu, gv, gw), (gp, gq, gr) = air",
    "    qw, qx, qy, qz = x[6], x[7], x[8], x[9]",
    "    # R_nbᵀ w: the wind in body axes (rotate_ned_to_body, written out)",
    "    wu = (",
    "        (1.0 - 2.0 * (qy * qy + qz * qz)) * wn",
    "        + 2.0 * (qx * qy + qw * qz) * we",
    "        + 2.0 * (qx * qz - qw * qy) * wd",
    "    )",
    "    wv = (",
    "        2.0 * (qx * qy - qw * qz) * wn",
    "        + (1.0 - 2.0 * (qx * qx + qz * qz)) * we",
    "        + 2.0 * (qy * qz + qw * qx) * wd",
    "    )",
    "    ww = (",
    "        2.0 * (qx * qz + qw * qy) * wn",
    "        + 2.0 * (qy * qz - qw * qx) * we",
    "        + (1.0 - 2.0 * (qx * qx + qy * qy)) * wd",
    "    )",
    "    ua, va, wa = x[3] - wu - gu, x[4] - wv - gv, x[5] - ww - gw",
    "    pa, qa, ra = x[10] - gp, x[11] - gq, x[12] - gr",
)
"""The body velocity and rates relative to the air (:data:`AIR_RELATIVE_LOCALS`: velocity minus the
wind and the gust, rates minus the gust's rates) from the locals ``x`` (the state) and ``air`` (an
:class:`AirMotion`, or None: still air), as source lines. The wind is rotated into body axes with the
state's own attitude, so each RK4 stage sees it at the stage's attitude. The one copy behind
:func:`air_relative_state` and the aircraft's generated rates."""

air_relative_state: Callable[[State, AirMotion], State] = compile_function(
    "air_relative_state",
    [
        "def air_relative_state(x, air):",
        *indented(AIR_RELATIVE_SOURCE),
        "    return (x[0], x[1], x[2], ua, va, wa, x[6], x[7], x[8], x[9], pa, qa, ra, *x[13:])",
    ],
    {},
)
air_relative_state.__doc__ = """air_relative_state(x, air)

``x`` with its body velocity and rates replaced by those relative to the air ``air`` (same length), see
:data:`AIR_RELATIVE_SOURCE`."""


class AirframeOutputs(NamedTuple):
    """What the airframe reports at one state (SI; frames in the names)."""

    position_ned_m: Vec3
    h_m: float
    v_ned_mps: Vec3
    v_body_mps: Vec3
    q_body_to_ned: tuple[float, float, float, float]
    euler_rad: Vec3
    omega_body_radps: Vec3
    specific_force_body_mps2: Vec3
    alpha_rad: float
    beta_rad: float
    tas_mps: float
    mach: float
    qbar_pa: float
    eas_mps: float
    cas_mps: float
    force_aero_body_n: Vec3
    """Aerodynamic force, body axes, N (thrust and gear excluded)."""
    moment_aero_body_nm: Vec3
    """Aerodynamic moment about the CG, body axes, N·m (with the Cmα̇ damping term)."""
    force_propulsion_body_n: Vec3
    """Engine (propeller) force, body axes, N."""
    moment_propulsion_body_nm: Vec3
    """Engine moment about the CG (thrust line offset), body axes, N·m."""


def _params(model: FixedWingModel) -> tuple:
    """The model's numbers packed in a flat tuple for the hot path (cached on the model instance)."""
    cached = model.__dict__.get("_airframe_params")
    if cached is not None:
        return cached
    m = model
    dcl0 = dcd = dcm0 = dcyb = dcyp = dcyr = dclr = 0.0
    if m.flaps is not None and m.flap_rad != 0.0:
        dcl0, dcd, dcm0 = m.flaps.increments(m.flap_rad)
        dcyb, dcyp, dcyr, dclr = m.flaps.lateral_increments(m.flap_rad)
    packed = (
        1.0 / m.mass_kg, m.wing_area_m2, m.span_m, m.chord_m,
        m.cl0_nd + dcl0, m.cl_alpha_per_rad, m.cl_qhat_nd, m.cl_de_per_rad, m.cd_p_nd, m.cd_k_nd,
        m.cm0_nd + dcm0, m.cm_alpha_per_rad, m.cm_qhat_nd, m.cm_alphadothat_nd, m.cm_de_per_rad,
        m.cy_beta_per_rad + dcyb, m.cy_phat_nd + dcyp, m.cy_rhat_nd + dcyr, m.cy_da_per_rad, m.cy_dr_per_rad,
        m.croll_beta_per_rad, m.croll_phat_nd, m.croll_rhat_nd + dclr, m.croll_da_per_rad, m.croll_dr_per_rad,
        m.cn_beta_per_rad, m.cn_phat_nd, m.cn_rhat_nd, m.cn_da_per_rad, m.cn_dr_per_rad,
        *_thrust_law(m),
        m.gear, 1.0 / m.rudder_max_rad,
        m.mass_properties, dcd, m.cd_beta_abs_per_rad, m.cd_de_abs_per_rad,
    )  # fmt: skip
    object.__setattr__(model, "_airframe_params", packed)  # derived data, not part of the model's value
    return packed


def _thrust_law(m: FixedWingModel) -> tuple[float, float, float]:
    """(k, c, Vs²) of the simple thrust law T = throttle k (σ − 0.117) / sqrt(c V² + Vs²): constant power
    (k = η_p P_max/0.883, c = 1) or, when the model gives ``max_thrust_n``, constant thrust (c = 0)."""
    if math.isfinite(m.max_thrust_n):
        return m.max_thrust_n / 0.883, 0.0, 1.0
    return m.prop_efficiency_nd * m.max_power_w / 0.883, 1.0, m.static_speed_mps**2


CLAMP_CONTROLS_SOURCE: Final = (
    "de, da, dr, thr = controls.elevator_rad, controls.aileron_rad, controls.rudder_rad, controls.throttle",
    "de = -de_max if -de_max > de else (de_max if de_max < de else de)",
    "da = -da_max if -da_max > da else (da_max if da_max < da else da)",
    "dr = -dr_max if -dr_max > dr else (dr_max if dr_max < dr else dr)",
    "thr = 0.0 if 0.0 > thr else (1.0 if 1.0 < thr else thr)",
)
"""The ``controls``' elevator, aileron, rudder and throttle as the locals ``de, da, dr, thr``, limited to
±``de_max``, ±``da_max``, ±``dr_max`` (rad) and 0..1: ``min(max(c, -m), m)`` without the calls (NaN
passes through, as it does through min and max). The one copy behind :func:`clamp_controls` and the
generated AB2 steps."""

_clamp_controls: Callable[..., tuple[float, float, float, float]] = compile_function(
    "clamp_controls",
    [
        "def clamp_controls(controls, de_max, da_max, dr_max):",
        *indented(CLAMP_CONTROLS_SOURCE),
        "    return de, da, dr, thr",
    ],
    {},
)


def _control_limits(model: AircraftModel) -> tuple[float, float, float]:
    """(elevator, aileron, rudder) limits of the model, rad (cached on the model instance)."""
    limits = model.__dict__.get("_control_limits")
    if limits is None:
        limits = (model.elevator_max_rad, model.aileron_max_rad, model.rudder_max_rad)
        object.__setattr__(model, "_control_limits", limits)  # derived data, not part of the model's value
    return limits


def clamp_controls(model: AircraftModel, controls: Controls) -> tuple[float, float, float, float]:
    """(elevator, aileron, rudder, throttle) limited to the model's surface limits and 0..1."""
    return _clamp_controls(controls, *(model.__dict__.get("_control_limits") or _control_limits(model)))


_SIMPLE_THRUST_SOURCE = (
    "thrust = thr * thrust_k * (rho / RHO0_KGPM3 - 0.117) / math.sqrt(thrust_c * vt2 + vs2)",
    "thrust_mx = thrust_my = thrust_mz = thrust_spin = 0.0",
)
"""The simple thrust law (``_thrust_law``'s k, c, Vs² bound) as source lines, see :func:`_thrust_source`."""


def _thrust_source(model: FixedWingModel) -> tuple[list[str], dict[str, object]]:
    """The derivative model's thrust along body x (``thrust``, N), its moments about the CG
    (``thrust_mx``, ``thrust_my``, ``thrust_mz``, N·m, body axes) and the propeller's angular momentum
    along x (``thrust_spin``, N·m·s; :data:`_GYROSCOPIC_SOURCE`) as source lines, and the globals they
    add to the model's: the simple thrust law (:data:`_SIMPLE_THRUST_SOURCE`, through the CG) or the
    propeller's operating point and moments
    (:meth:`simulator.propulsion.FixedPitchPropeller.operating_point_source` and ``moments_source``,
    their names prefixed ``prop_``), at density ``rho``, throttle ``thr``, the air-relative ``ua``,
    ``va``, ``wa`` and ``vt2`` (V²)."""
    prop = model.propeller
    if prop is None:
        return list(_SIMPLE_THRUST_SOURCE), {}
    lines, namespace = prop.operating_point_source("prop_", "thr", "rho", "ua")
    moment_lines, moment_namespace = prop.moments_source("prop_", "rho", "ua", "va", "wa")
    lines += [
        *moment_lines,
        "thrust = prop_thrust",
        "thrust_mx, thrust_my, thrust_mz = prop_mx, prop_my, prop_mz",
        "thrust_spin = prop_spin",
    ]
    return lines, {**namespace, **moment_namespace}


_ALPHA_DOT_MOMENT_SOURCE = (
    "vxz2 = ua * ua + wa * wa",
    "if vxz2 > 0.0:",
    "    alpha_dot = (ua * dw - wa * du) / vxz2",
    "    vs = vt if vt > _V_MIN_MPS else _V_MIN_MPS",
    "    alpha_dot_my = qbar * S * c * cmad * alpha_dot * c * 0.5 / vs",
    "else:",
    "    alpha_dot_my = 0.0",
)
"""The pitching moment of the Cmα̇ term (``alpha_dot_my``, N·m) as source lines, at the air-relative
``ua``, ``wa`` with the body accelerations ``du``, ``dw`` (u̇, ẇ; the air's motion held over the tick:
the rotation of the wind into body axes, −ω × R_nbᵀw, is neglected in α̇ only), the air-relative
``vt`` and ``qbar`` and the model's ``S``, ``c``, ``cmad``."""


_PARAM_NAMES = (
    "inv_mass", "S", "b", "c",
    "cl0", "cla", "clq", "clde", "cdp", "cdk",
    "cm0", "cma", "cmq", "cmad", "cmde",
    "cyb", "cyp", "cyr", "cyda", "cydr",
    "crb", "crp", "crr", "crda", "crdr",
    "cnb", "cnp", "cnr", "cnda", "cndr",
    "thrust_k", "thrust_c", "vs2", "gear", "inv_dr_max", "props", "cdf", "cdb", "cdde",
)  # fmt: skip
"""The names of ``_params``'s numbers in the generated code."""

_SOURCE_NAMESPACE = {
    **ISA_NAMESPACE,
    **RIGID_BODY_NAMESPACE,
    "NAN": math.nan,
    "_V_MIN_MPS": _V_MIN_MPS,
    "RHO0_KGPM3": RHO0_KGPM3,
    **GEAR_SOURCE_NAMESPACE,
}
"""The globals every derivative model's generated functions share."""


def _forces_source(model: FixedWingModel) -> tuple[list[str], dict[str, object]]:
    """The derivative model's body forces (aero + thrust, N: fx, fy, fz), moments without the α̇ term
    (N·m: mx, my, mz) and air data (alpha, beta rad, vt m/s, qbar Pa, a_sound m/s) as source lines, from
    the air-relative state ``xa`` and the commands ``de, da, dr, thr`` (see the module docstring's
    equations), and their globals: the model's numbers (``_params``, named as in ``_PARAM_NAMES``) and
    the thrust's (:func:`_thrust_source`). The one copy behind the model's forces and rates."""
    thrust_lines, thrust_namespace = _thrust_source(model)
    tail_lines, tail_namespace = _tail_dynamic_pressure_source(model)
    tabled = () if model.alpha_tables is None else [SOURCE_NAMES[n] for n in model.alpha_tables.names]
    rate = {n: f"({n} + {n}_alpha)" if n in tabled else n for n in SOURCE_NAMES.values()}
    transfer_lines, transfer_namespace = _moment_transfer_source(model)
    lines = [
        "h = -xa[2]",
        "if h == h:",
        "    isa_h, isa_dt = h, 0.0",
        *indented(ISA_SOURCE),
        "    rho, a_sound = isa_rho, isa_a",
        "else:  # a NaN altitude propagates (see is_finite), not raises",
        "    rho = a_sound = NAN",
        "vxz2 = ua * ua + wa * wa",
        "vt2 = vxz2 + va * va",
        "vt = math.sqrt(vt2)",
        "vs = vt if vt > _V_MIN_MPS else _V_MIN_MPS",
        "vxz = math.sqrt(vxz2)",
        "if vxz > 0.0:",
        "    sin_a, cos_a = wa / vxz, ua / vxz",
        "else:",
        "    sin_a, cos_a = 0.0, 1.0",
        "alpha = math.atan2(wa, ua)",
        "sb = va / vs",
        "beta = math.asin(sb if -1.0 <= sb <= 1.0 else (1.0 if sb > 0.0 else -1.0))",
        "qbar = 0.5 * rho * vt2",
        "qs = qbar * S",
        "half_v = 0.5 / vs",
        "qhat = qa * c * half_v",
        "phat = pa * b * half_v",
        "rhat = ra * b * half_v",
        *_lift_and_drag_source(model),
        *(model.alpha_tables.source("alpha") if model.alpha_tables is not None else ()),
        f"cy = cyb * beta + {rate['cyp']} * phat + {rate['cyr']} * rhat + cyda * da + cydr * dr",
        *thrust_lines,
        "drag_k = qs * cd / vs",
        "fx = qs * cl * sin_a - drag_k * ua + thrust",
        "fy = qs * cy - drag_k * va",
        "fz = -qs * cl * cos_a - drag_k * wa",
        "qsb = qs * b",
        *tail_lines,
        f"mx = qsb * (crb * beta + {rate['crp']} * phat + {rate['crr']} * rhat + crda * da + crdr * dr)"
        " + thrust_mx",
        "my = qs * c * (cm0 + cma * alpha + cmq * qhat) + qs_tail * c * cmde * de + thrust_my",
        f"mz = qsb * (cnb * beta + {rate['cnp']} * phat + {rate['cnr']} * rhat + cnda * da)"
        " + qs_tail * b * cndr * dr + thrust_mz",
        *transfer_lines,
    ]
    namespace = {
        **_SOURCE_NAMESPACE,
        **dict(zip(_PARAM_NAMES, _params(model), strict=True)),
        **thrust_namespace,
        **tail_namespace,
        **transfer_namespace,
    }
    if model.ground_effect is not None:
        namespace.update(ground_effect_namespace(model.ground_effect))
    if model.flaps is not None:  # the coefficients the flaps change, at their position ``flap``
        lateral = (model.cy_beta_per_rad, model.cy_phat_nd, model.cy_rhat_nd, model.croll_rhat_nd)
        namespace["flap_coefficients"] = model.flaps.coefficients(model.cl0_nd, model.cm0_nd, lateral)
        lines.insert(0, "cl0, cdf, cm0, cyb, cyp, cyr, crr = flap_coefficients(flap)")
    return lines, namespace


def _flap_parameter(model: AircraftModel) -> str:
    """The generated forces' and rates' flap parameter: ``", flap=<the model's own deflection>"`` for a
    model with flaps (:mod:`simulator.flaps`), none without."""
    if flaps_of(model) is None:
        return ""
    return f", flap={model.flap_rad!r}"


def flap_arguments(model: AircraftModel, controls: Controls) -> tuple[float, ...]:
    """The flaps' position of ``controls`` as the generated functions' last argument: ``(flap_rad,)``
    for a model with flaps and ``controls.flap_rad`` given, ``()`` otherwise (the model's own)."""
    flap = controls.flap_rad
    return () if flap is None or flaps_of(model) is None else (flap,)


def _tail_dynamic_pressure_source(model: FixedWingModel) -> tuple[list[str], dict[str, object]]:
    """``qs_tail``, the dynamic pressure times S the elevator's and rudder's moments act at, as source
    lines and their globals: the slipstream's with a propeller whose tail is in it
    (:attr:`simulator.propulsion.FixedPitchPropeller.tail_in_slipstream`; ``thrust`` and ``ua`` are
    the propeller's thrust and the airspeed along the shaft), else the free stream's ``qs``."""
    prop = model.propeller
    if prop is None or not prop.tail_in_slipstream:
        return ["qs_tail = qs"], {}
    lines = ["qs_tail = slipstream_dynamic_pressure(rho, ua, thrust) * S"]
    return lines, {"slipstream_dynamic_pressure": prop.slipstream_dynamic_pressure_pa}


def control_dynamic_pressure_ratio(model: AircraftModel, air_data: AirframeOutputs | StateMessage) -> float:
    """The dynamic pressure the elevator and rudder act at over the free stream's at ``air_data`` (the
    airframe's outputs or a State message: q̄, TAS, α, β and the thrust): the slipstream's over q̄ for a
    propeller whose tail is in it (:attr:`simulator.propulsion.FixedPitchPropeller.tail_in_slipstream`),
    1 otherwise."""
    prop = getattr(model, "propeller", None)
    if prop is None or not prop.tail_in_slipstream or air_data.force_propulsion_body_n is None:
        return 1.0
    v, qbar = air_data.tas_mps, air_data.qbar_pa
    if not (v > 0.0 and qbar > 0.0):
        return 1.0
    v_axial = v * math.cos(air_data.alpha_rad) * math.cos(air_data.beta_rad)
    thrust = air_data.force_propulsion_body_n[0]
    return prop.slipstream_dynamic_pressure_pa(2.0 * qbar / (v * v), v_axial, thrust) / qbar


_MOMENT_TRANSFER_SOURCE = (
    "fxa = fx - thrust",
    "mx += ref_y * fz - ref_z * fy",
    "my += ref_z * fxa - ref_x * fz",
    "mz += ref_x * fy - ref_y * fxa",
)
"""The moment about the CG of the aerodynamic force (body axes; ``fx`` less the thrust, ``fy``, ``fz``)
acting at the moment reference point (``ref_x``, ``ref_y``, ``ref_z``, m), r × F, added to ``mx``,
``my``, ``mz``: the coefficients' moments are about that point (JSBSim's aerodynamic reference point)."""


def _moment_transfer_source(model: FixedWingModel) -> tuple[list[str], dict[str, object]]:
    """:data:`_MOMENT_TRANSFER_SOURCE` and the model's moment reference point (body axes from the CG,
    m) as its globals; nothing for a model whose coefficients are about the CG."""
    point = (model.moment_reference_x_m, model.moment_reference_y_m, model.moment_reference_z_m)
    if point == (0.0, 0.0, 0.0):
        return [], {}
    return list(_MOMENT_TRANSFER_SOURCE), dict(zip(("ref_x", "ref_y", "ref_z"), point, strict=True))


def _lift_and_drag_source(model: FixedWingModel) -> list[str]:
    """``cl`` and ``cd`` as source lines; with ground effect (:mod:`simulator.ground_effect`) the lift
    of α (CL0 + CLα α) times ``kcl`` and the drag K·CL² (of the CL without it) times ``kcd``."""
    control_drag = []  # JSBSim's CDbeta and CDDe, which ground effect does not change
    if model.cd_beta_abs_per_rad or model.cd_de_abs_per_rad:
        control_drag = ["cd = cd + cdb * abs(beta) + cdde * abs(de)"]
    if model.ground_effect is None:
        return [
            "cl = cl0 + cla * alpha + clq * qhat + clde * de",
            "cd = cdp + cdf + cdk * cl * cl",
            *control_drag,
        ]
    return [
        *GROUND_EFFECT_SOURCE,
        "cl_alpha = cl0 + cla * alpha",
        "cl_free = cl_alpha + clq * qhat + clde * de",
        "cl = cl_free + (kcl - 1.0) * cl_alpha",
        "cd = cdp + kcd * (cdf + cdk * cl_free * cl_free)",
        *control_drag,
    ]


_FORCES_VALUES = ("fx", "fy", "fz", "mx", "my", "mz", "alpha", "beta", "vt", "qbar", "a_sound")


def _forces_function(model: FixedWingModel) -> Callable[..., tuple]:
    """``forces(xa, δe, δa, δr, throttle)`` of ``model``: body forces (aero + thrust, N), moments without
    the α̇ term (N·m) and air data (α, β rad, V m/s, q̄ Pa, speed of sound m/s) at the air-relative state
    ``xa`` (:func:`_forces_source`)."""
    lines, namespace = _forces_source(model)
    return FunctionSource(
        f"xa, de, da, dr, thr{_flap_parameter(model)}",
        lines,
        _FORCES_VALUES,
        namespace,
        (AIR_RELATIVE_OF_STATE_SOURCE,),
    ).compile("forces")


def _thrust_function(model: FixedWingModel) -> Callable[..., tuple[float, float, float, float, float]]:
    """``thrust(throttle, ρ, u, v, w, V²)`` of ``model`` (airspeed in body axes): (thrust N, its moments
    about x, y, z N·m, the propeller's angular momentum along x N·m·s), :func:`_thrust_source`."""
    lines, namespace = _thrust_source(model)
    params = dict(zip(_PARAM_NAMES, _params(model), strict=True))
    return FunctionSource(
        "thr, rho, ua, va, wa, vt2", lines, ("thrust", "thrust_mx", "thrust_my", "thrust_mz", "thrust_spin"),
        {**_SOURCE_NAMESPACE, **params, **namespace},
    ).compile("thrust")  # fmt: skip


_alpha_dot_moment: Callable[..., float] = compile_function(
    "_alpha_dot_moment",
    [
        "def _alpha_dot_moment(P, xa, du, dw, vt, qbar):",
        "    S, c, cmad = P[1], P[3], P[13]",
        "    ua, wa = xa[3], xa[5]",
        *indented(_ALPHA_DOT_MOMENT_SOURCE),
        "    return alpha_dot_my",
    ],
    _SOURCE_NAMESPACE,
)
"""``_alpha_dot_moment(P, xa, u̇, ẇ, V, q̄)``: the Cmα̇ term's pitching moment, N·m
(:data:`_ALPHA_DOT_MOMENT_SOURCE`)."""


def _forces_in_air(
    forces: Callable[..., tuple],
    x: State,
    de: float,
    da: float,
    dr: float,
    thr: float,
    air: AirMotion | None = None,
) -> tuple:
    return forces(x if air is None else air_relative_state(x, air), de, da, dr, thr)


_GYROSCOPIC_SOURCE = ("my -= r * thrust_spin", "mz += q * thrust_spin")
"""The propeller's gyroscopic moment −ω × H on the airframe, H = (``thrust_spin``, 0, 0) N·m·s along body x
and ω = (p, q, r) the body's rates (not the air-relative ones the forces see), added to ``my``, ``mz``."""


def _gyroscopic_source(model: FixedWingModel) -> tuple[str, ...]:
    """:data:`_GYROSCOPIC_SOURCE` for a model whose propeller has a polar inertia, nothing otherwise."""
    prop = model.propeller
    return _GYROSCOPIC_SOURCE if prop is not None and prop.polar_inertia_kgm2 > 0.0 else ()


def _rates_source(model: FixedWingModel) -> FunctionSource:
    """The derivative model's state rates ``rates(x, δe, δa, δr, throttle, air=None, brake=0.0)`` as a
    function source for ``model`` (its numbers bound as globals): the forces of the air-relative state,
    the gear's, then the rigid body's equations (:mod:`simulator.rigid_body`'s source lines), the Cmα̇
    moment from the translational accelerations, and the tyres' rates last."""
    forces_lines, namespace = _forces_source(model)
    rigid_body_lines, rigid_body_rates, inertia = rigid_body_rates_source(model.mass_properties.flat)
    return FunctionSource(
        f"x, de, da, dr, thr, air=None, brake=0.0{_flap_parameter(model)}",
        [
            *forces_lines,
            "steer_fraction = dr * inv_dr_max",
            *WITH_GEAR_FORCES_SOURCE,
            f"{RIGID_BODY_LOCALS} = x[3:13]",
            *_gyroscopic_source(model),
            *ATTITUDE_TERMS_SOURCE,
            *TRANSLATIONAL_ACCELERATION_SOURCE,
            *_ALPHA_DOT_MOMENT_SOURCE,
            "my += alpha_dot_my",
            *rigid_body_lines,
        ],
        (*rigid_body_rates, "*tail"),
        {**namespace, **inertia, "tyre_start": 13},  # the tyres' deflections follow the 13 rigid-body states
        _AIR_INPUTS,
    )


_AIR_INPUTS = (*AIR_RELATIVE_SOURCE, "xa = x")
"""The inputs of the rates' bodies from the locals ``x`` and ``air``: :data:`AIR_RELATIVE_LOCALS`, and
``xa``, the state whose other values the forces read (the air moves neither the position, the attitude
nor the model's own states)."""


class Dynamics(NamedTuple):
    """A model's physics as plain functions of (state, δe rad, δa rad, δr rad, throttle) in still air
    (``rates``, ``forces``), and of (state, δe, δa, δr, throttle, air, brake) in the air's motion
    ``air`` (an :class:`AirMotion` or None) with wheel brakes ``brake`` 0..1 (``rates_in_air``,
    ``forces_in_air``; ``forces_in_air`` takes no brake: the gear is not in ``forces``)."""

    rates: Callable[..., State]
    """All state rates (SI)."""
    forces: Callable[..., tuple]
    """(fx, fy, fz N body, mx, my, mz N·m, α rad, β rad, V m/s, q̄ Pa, speed of sound m/s): aero and
    thrust; α, β and V relative to the air."""
    n_states: int
    rates_in_air: Callable[..., State]
    forces_in_air: Callable[..., tuple]
    ab2_step: Callable[..., tuple[State, Ab2History] | None]
    """``ab2_step(x, controls, dt_s, air, brake, history)``: :func:`step_ab2`'s AB2 step in one generated
    function, or None where that step is not AB2's (see :func:`_ab2_step_function`)."""


def dynamics(model: AircraftModel) -> Dynamics:
    """The model's :class:`Dynamics` (built once per model instance)."""
    cached = model.__dict__.get("_dynamics")
    if cached is not None:
        return cached
    if isinstance(model, FixedWingModel):
        source = _rates_source(model)
        rates, forces = source.compile("rates"), _forces_function(model)
        n = 13 + n_tyre_states(model.gear)
        ab2 = _ab2_step_function(model, source, list(_AIR_INPUTS), n)
        result = Dynamics(rates, forces, n, rates, partial(_forces_in_air, forces), ab2)
        object.__setattr__(model, "_thrust", _thrust_function(model))  # for outputs
    else:
        air_rates, air_forces = partial(_daveml_rates, model), partial(_daveml_forces, model)
        rates = model._rates_fn  # type: ignore[attr-defined]  # DaveMLAircraft.rates without the method call
        source = model._rates_source  # type: ignore[attr-defined]
        ab2 = _ab2_step_function(model, source, list(_AIR_INPUTS), model.n_states)
        result = Dynamics(rates, model.forces, model.n_states, air_rates, air_forces, ab2)
    object.__setattr__(model, "_dynamics", result)  # derived data, not part of the model's value
    return result


def _daveml_forces(
    model: DaveMLAircraft, x: State, de: float, da: float, dr: float, thr: float, air: AirMotion | None = None
) -> tuple:
    return model.forces(x if air is None else air_relative_state(x, air), de, da, dr, thr)


def _daveml_rates(
    model: DaveMLAircraft,
    x: State,
    de: float,
    da: float,
    dr: float,
    thr: float,
    air: AirMotion | None = None,
    brake: float = 0.0,
) -> State:
    """The DAVE-ML aircraft's rates, its forces from the state relative to the air."""
    rates = model._rates_fn  # type: ignore[attr-defined]
    return rates(x, de, da, dr, thr, None if air is None else air_relative_state(x, air), brake)


def _check_state(model: AircraftModel, x: State) -> None:
    """Raise ValueError unless ``x`` has the model's state length (see the module docstring)."""
    n = dynamics(model).n_states
    if len(x) != n:
        tyres = n_tyre_states(landing_gear(model))
        raise ValueError(
            f"aircraft {model.key}: the state has {len(x)} values, the model needs {n} (13 rigid-body, "
            f"{n - 13 - tyres} of the model's own, {tyres} tyre deflections)"
        )


def n_states(model: AircraftModel) -> int:
    """Length of the model's state tuple (13 rigid-body states + the model's own + the tyres')."""
    return dynamics(model).n_states


def derivatives(
    model: AircraftModel, x: State, controls: Controls, air: AirMotion | None = None, brake: float = 0.0
) -> State:
    """The state rates (SI) of the airframe at state ``x`` under ``controls`` (clamped to limits), in
    the air's motion ``air`` (default: still air), with wheel brakes ``brake`` 0..1 (gear only).

    Raises ValueError if the altitude ``-x[2]`` leaves the atmosphere's range (-5 km to 86 km). A
    non-finite state (NaN anywhere, including the altitude) gives non-finite rates instead of an
    exception, so that a diverged run can be detected with :func:`is_finite`.
    """
    _check_state(model, x)
    de, da, dr, thr = clamp_controls(model, controls)
    flap = flap_arguments(model, controls)
    if air is None and brake == 0.0 and not flap:
        return dynamics(model).rates(x, de, da, dr, thr)
    return dynamics(model).rates_in_air(x, de, da, dr, thr, air, min(max(brake, 0.0), 1.0), *flap)


def _rates_and_arguments(
    model: AircraftModel, controls: Controls, air: AirMotion | None, brake: float
) -> tuple[Callable[..., State], tuple]:
    """The state rates as a function ``f`` and the arguments ``args`` that follow the state: the rates
    at ``x`` under ``controls`` (clamped) in ``air`` with ``brake`` are ``f(x, *args)``."""
    args = clamp_controls(model, controls)
    model_dynamics = model.__dict__.get("_dynamics") or dynamics(model)  # dynamics(model), mostly cached
    flap = flap_arguments(model, controls)
    if air is None and brake == 0.0 and not flap:
        return model_dynamics.rates, args
    return model_dynamics.rates_in_air, (*args, air, min(max(brake, 0.0), 1.0), *flap)


def _rate_function(
    model: AircraftModel, controls: Controls, air: AirMotion | None, brake: float
) -> Callable[[State], State]:
    """The state rates as a function of the state alone, under ``controls`` (clamped) in ``air``."""
    rates, args = _rates_and_arguments(model, controls, air, brake)
    return lambda s: rates(s, *args)


def step(
    model: AircraftModel,
    x: State,
    controls: Controls,
    dt_s: float,
    air: AirMotion | None = None,
    brake: float = 0.0,
) -> State:
    """The state after ``dt_s`` seconds of flight under constant ``controls`` (one RK4 step), in the
    air's motion ``air`` held over the step (default: still air), wheel brakes ``brake`` 0..1."""
    _check_state(model, x)
    f = _rate_function(model, controls, air, brake)
    substeps = _gear_substeps(model, x, dt_s)
    if substeps == 1:
        return rk4_step(f, x, dt_s)
    h = dt_s / substeps
    for _ in range(substeps):
        x = rk4_step(f, x, h)
    return x


def step_ab2(
    model: AircraftModel,
    x: State,
    controls: Controls,
    dt_s: float,
    air: AirMotion | None = None,
    brake: float = 0.0,
    history: Ab2History | None = None,
) -> tuple[State, Ab2History | None]:
    """:func:`step` with the one-evaluation AB2 scheme of :mod:`simulator.integrators`: the state after
    ``dt_s`` s and the history for the next step (pass None at a start or a discontinuity; a history
    from another state or dt is ignored). Near the ground (within :data:`GEAR_SUBSTEP_HEIGHT_M` plus
    |V| dt of a wheel) the step is :func:`step`'s RK4 and the history None (AB2 starts again when
    clear of the ground). The AB2 step itself is the model's generated one (:func:`_ab2_step_function`);
    what it does not take (a start, the ground's neighbourhood) goes through :func:`ab2_step`."""
    stepped = (model.__dict__.get("_dynamics") or dynamics(model)).ab2_step(
        x, controls, dt_s, air, brake, history
    )
    if stepped is not None:
        return stepped
    if _gear_near_ground(model, x, dt_s):
        return step(model, x, controls, dt_s, air, brake), None
    rates, args = _rates_and_arguments(model, controls, air, brake)
    return ab2_step(rates, x, dt_s, history, args)


_FLAP_OF_CONTROLS_SOURCE = (
    "flap = controls.flap_rad",
    "if flap is None:",
    "    flap = flap_rad",
)
"""The flaps' position ``flap`` of the ``controls`` (None: the model's own, ``flap_rad``), for the AB2
step of a model with flaps (its rates' body reads ``flap``)."""


def _ab2_step_function(
    model: AircraftModel, rates: FunctionSource, prelude: list[str], n: int
) -> Callable[..., tuple[State, Ab2History] | None]:
    """The model's AB2 step as one generated function ``ab2(x, controls, dt, air, brake, history)``:
    :func:`step_ab2`'s result when ``history`` is valid (:data:`AB2_RESTART_CONDITION`) and, with gear,
    the CG is clear of the gear's reach (:data:`_CLEAR_OF_GEAR_REACH_SOURCE`), None otherwise. Written
    from the single sources: the controls' clamp (:data:`CLAMP_CONTROLS_SOURCE`), the model's
    ``rates`` body (after ``prelude``, the lines that give it its arguments from ``air``) and the AB2
    update (:func:`simulator.integrators.ab2_update_source`, relaxed tyres copied); the same arithmetic
    as :func:`ab2_step` over ``dynamics(model)``'s rates (tests/simulator/test_integrators.py)."""
    gear_check = (
        [] if model.gear is None else [*_CLEAR_OF_GEAR_REACH_SOURCE, "if not clear:", "    return None"]
    )
    flap_namespace = {} if flaps_of(model) is None else {"flap_rad": model.flap_rad}
    names = {prefix: ", ".join(f"{prefix}{k}" for k in range(n)) for prefix in "xafy"}
    *values, last = rates.values
    if last.startswith("*"):  # the rates' tail (the tyres', none without gear), unpacked
        rates_lines = [f"a{k} = {value}" for k, value in enumerate(values)]
        if len(values) < n:
            rates_lines.append(f"{', '.join(f'a{k}' for k in range(len(values), n))}, = {last[1:]}")
    else:
        rates_lines = [f"a{k} = {value}" for k, value in enumerate(rates.values)]
    if re.search(r"\b[ax]\d+\b", "\n".join(rates.body)):
        raise ValueError("the rates' body uses a name a<k> or x<k> of the AB2 step's")
    lines = [
        "def ab2(x, controls, dt, air, brake, history):",
        f"    if {AB2_RESTART_CONDITION}:",
        "        return None",
        f"    {names['x']}, = x",
        *indented(gear_check),
        *indented(CLAMP_CONTROLS_SOURCE),
        "    brake = 0.0 if 0.0 > brake else (1.0 if 1.0 < brake else brake)",
        *indented(_FLAP_OF_CONTROLS_SOURCE if flap_namespace else ()),
        *indented(prelude),
        *indented(rates.body),
        *indented(rates_lines),
        f"    a = ({names['a']},)",
        f"    {names['f']}, = history.rates",
        *ab2_update_source(n, n_tyre_states(model.gear)),
        f"    y = ({names['y']},)",
        "    return y, _new_tuple(Ab2History, (y, a, dt))",
    ]
    de_max, da_max, dr_max = _control_limits(model)
    namespace = {
        **rates.namespace,
        **flap_namespace,
        **_GEAR_REACH_NAMESPACE,
        "de_max": de_max,
        "da_max": da_max,
        "dr_max": dr_max,
        "Ab2History": Ab2History,
        "_new_tuple": tuple.__new__,
    }
    return compile_function("ab2", lines, namespace)


GEAR_STEP_MAX_S = 0.005
"""Longest RK4 step with a wheel on the ground, s; near the ground a longer step is split into equal
substeps (the real-time default, 500 Hz, is not; 200 Hz is not; 100 Hz takes 2, 50 Hz 4). The stiffest
motion on the gear is a strut's: at rest the Jacobian's largest root is −117 1/s (the Navion's heave
on its struts; the C172 −62, the F-16 −64 1/s; the tyres' modes are slower, 12–30 rad/s), where RK4
is stable up to 2.79/117 = 24 ms. 5 ms keeps |λ| h ≤ 0.6 (RK4's error on that root under 0.5 % a
step) with a margin for the contacts switching on and off; measured at 50 Hz with substeps of 2.5,
5 and 10 ms: the F-16's braked stop from 30 m/s, the C172's from 15 m/s, their turn radii and a 0.5 m
drop come out within 1 mm of 2 ms steps. (The tyres' old friction ramp, full friction at 5 cm/s of
slip, damped the C172's roll at ~175 1/s and needed 2.5 ms.)"""
GEAR_SUBSTEP_HEIGHT_M = 0.5
"""The lowest wheel nearer the ground than this plus the distance the aircraft can fall in a step
(|V| dt) substeps (m)."""


def _gear_substeps(model: AircraftModel, x: State, dt_s: float) -> int:
    """How many RK4 substeps a step of ``dt_s`` takes: 1, or ⌈dt/``GEAR_STEP_MAX_S``⌉ near the ground."""
    if dt_s <= GEAR_STEP_MAX_S or not _gear_near_ground(model, x, dt_s):
        return 1
    return math.ceil(dt_s / GEAR_STEP_MAX_S - 1e-9)


_CLEAR_OF_GEAR_REACH_SOURCE: Final = (
    "reach = GEAR_SUBSTEP_HEIGHT_M + math.sqrt(x3 * x3 + x4 * x4 + x5 * x5) * dt",
    "clear = -x2 - GEAR_REACH_M > reach",
)
"""``reach``: how near a wheel may come to the ground before a step of ``dt`` s from the state ``x0``..
(locals) substeps
(``GEAR_SUBSTEP_HEIGHT_M`` plus the distance the aircraft can fall in the step, |V| dt, m); ``clear``:
True if the CG is so high that no wheel can be that near (none hangs ``GEAR_REACH_M`` below it)."""

_GEAR_REACH_NAMESPACE = {"GEAR_SUBSTEP_HEIGHT_M": GEAR_SUBSTEP_HEIGHT_M, "GEAR_REACH_M": GEAR_REACH_M}

_gear_reach: Callable[[State, float], tuple[float, bool]] = compile_function(
    "gear_reach",
    [
        "def gear_reach(x, dt):",
        "    x2, x3, x4, x5 = x[2], x[3], x[4], x[5]",
        *indented(_CLEAR_OF_GEAR_REACH_SOURCE),
        "    return reach, clear",
    ],
    _GEAR_REACH_NAMESPACE,
)


def _gear_near_ground(model: AircraftModel, x: State, dt_s: float) -> bool:
    """True if the model has gear and its lowest wheel is within ``GEAR_SUBSTEP_HEIGHT_M`` plus the
    distance the aircraft can fall in the step (|V| dt) of the ground."""
    gear = model.gear
    if gear is None:
        return False
    reach, clear = _gear_reach(x, dt_s)
    if clear:
        return False
    return min(point_height_m(x, leg.position_body_m) for leg in gear.legs) <= reach


def landing_gear(model: AircraftModel) -> LandingGear | None:
    """The model's landing gear, or None."""
    return model.gear


def outputs(
    model: AircraftModel, x: State, controls: Controls, air: AirMotion | None = None, brake: float = 0.0
) -> AirframeOutputs:
    """Kinematics and air data at state ``x``; specific force = (aero + thrust + gear force)/mass,
    body axes.

    α, β, true airspeed, Mach and q̄ are relative to the air (``air``, default still air); the
    velocities are relative to the ground.
    """
    _check_state(model, x)
    de, da, dr, thr = clamp_controls(model, controls)
    xa = x if air is None else air_relative_state(x, air)
    forces = dynamics(model).forces(xa, de, da, dr, thr, *flap_arguments(model, controls))
    fx, fy, fz, mx, my, mz, alpha, beta, vt, qbar, a = forces
    h = -x[2]
    atm = isa(h) if h == h else _NAN_ATMOSPHERE
    if isinstance(model, FixedWingModel):
        thrust, mx_t, my_t, mz_t, spin = model._thrust(thr, atm.density_kgm3, xa[3], xa[4], xa[5], vt * vt)  # type: ignore[attr-defined]
        engine = (thrust, 0.0, 0.0, mx_t, my_t, mz_t)
    else:
        engine, spin = model.propulsion_forces(xa, vt / a), 0.0
    aero = (fx - engine[0], fy - engine[1], fz - engine[2], mx - engine[3], my - engine[4], mz - engine[5])
    if spin:  # the propeller's gyroscopic moment −ω × H (the rates add it, :data:`_GYROSCOPIC_SOURCE`)
        engine = (*engine[:4], engine[4] - x[12] * spin, engine[5] + x[11] * spin)
    gear = landing_gear(model)
    if gear is not None:
        gx, gy, gz = gear_forces(gear, x, dr / model.rudder_max_rad, min(max(brake, 0.0), 1.0))[:3]
        fx, fy, fz = fx + gx, fy + gy, fz + gz
    inv_m = 1.0 / model.mass_properties.mass_kg
    if isinstance(model, FixedWingModel):
        du, _dv, dw = translational_acceleration(inv_m, x, fx, fy, fz)
        aero = (*aero[:4], aero[4] + _alpha_dot_moment(_params(model), xa, du, dw, vt, qbar), aero[5])
    q = (x[6], x[7], x[8], x[9])
    v_body = (x[3], x[4], x[5])
    return AirframeOutputs(
        position_ned_m=(x[0], x[1], x[2]),
        h_m=-x[2],
        v_ned_mps=rotate_body_to_ned(q, v_body),
        v_body_mps=v_body,
        q_body_to_ned=q,
        euler_rad=quat_to_euler(q),
        omega_body_radps=(x[10], x[11], x[12]),
        specific_force_body_mps2=(fx * inv_m, fy * inv_m, fz * inv_m),
        alpha_rad=alpha,
        beta_rad=beta,
        tas_mps=vt,
        mach=vt / a,
        qbar_pa=qbar,
        eas_mps=math.sqrt(2.0 * qbar / RHO0_KGPM3),
        cas_mps=calibrated_airspeed_mps(vt, atm) if h == h else math.nan,
        force_aero_body_n=aero[0:3],
        moment_aero_body_nm=aero[3:6],
        force_propulsion_body_n=engine[0:3],
        moment_propulsion_body_nm=engine[3:6],
    )


def wingspan_m(model: AircraftModel) -> float:
    """The model's reference wingspan, m (for the turbulence rate terms)."""
    return model.span_m if isinstance(model, FixedWingModel) else model._geometry[1]  # type: ignore[attr-defined]


def is_finite(x: State) -> bool:
    """True if every component of the state is a finite number (no NaN, no ±inf)."""
    return all(math.isfinite(value) for value in x)
