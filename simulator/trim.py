"""Trim: the controls, attitude and rates of steady (or, for a pull-up, instantaneously steady) flight.

:func:`trim` solves one :class:`FlightCondition` for any library aircraft, through the airframe's own
nonlinear equations (``simulator.airframe.dynamics``), so analysis and simulation never disagree:

* straight and level (the default; :func:`trim_straight_level` is this case),
* steady climb or descent at a flight-path angle γ (``gamma_rad``; see :func:`gamma_from_vertical_speed`),
* steady coordinated turn (β = 0) at a turn rate ω about the vertical (``turn_rate_radps``) or at a bank
  angle (``bank_rad``), level or climbing,
* steady-heading sideslip at a sideslip angle β (``sideslip_rad``): bank, aileron and rudder balance it,
* symmetric pull-up at a body pitch rate (``pitch_rate_radps``), wings level: the instant at which the
  forces and moments balance while the flight path curves up (θ̇ = q ≠ 0, so only the accelerations are
  zero, not the attitude rates).

Heading is north (ψ = 0) at the trim instant. Unknowns, always the same nine: α, β, φ, θ, δe, δa, δr,
throttle and the turn rate ω. Equations: the six body accelerations u̇ v̇ ẇ ṗ q̇ ṙ = 0, the flight path
(ḣ = V sin γ), and two that fix what the condition names (β, and ω or φ). The body rates are
ω (−sin θ, sin φ cos θ, cos φ cos θ) + (0, q_pull-up, 0). A model with its own states (actuators, engine)
has them at rest on the trim commands (``model.equilibrium_extra``), so their rates are zero by
construction. The solver (scipy ``least_squares``, Levenberg–Marquardt) works on unclamped controls;
the solution is then checked against the model's limits, so an impossible trim says which limit it
hit (a surface at its stop, throttle outside 0..1, α beyond the stall or the data) and which residual
stays large at that limit.

An in-flight trim whose wheels would touch the ground (the runway plane is h = 0, see
:mod:`simulator.gear`) is refused with the leg named. :func:`trim_on_ground` finds the aircraft at rest
on its gear: height and attitude where the struts carry the weight.

On the round rotating Earth (WGS-84, J2 gravity, :mod:`simulator.earth`), :func:`trim_round_earth`
trims straight and level flight heading north along the meridian: the airframe's forces with
:func:`simulator.earth.derivatives_ecef`, the body turning with the local level (Earth rate +
transport rate), so the Earth-relative NED velocity and the body rates are constant. Only that
condition is there (the other kinds are flat-Earth only), and the airframe itself still flies the
flat Earth, so a round-Earth trim is for analysis, not for starting a flight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares

from simulator.aircraft import AircraftModel, FixedWingModel
from simulator.airframe import clamp_controls, dynamics, landing_gear
from simulator.gear import LandingGear, gear_forces, leg_loads_n, rest_deflections
from simulator.messages import Controls
from simulator.rigid_body import G0_MPS2, State, euler_to_quat, rotate_body_to_ned

RESIDUAL_TOLERANCE = 1e-6
"""Largest accepted trim residual (SI: m/s², rad/s², 1/s; flight-path error in m/s)."""

_RESIDUAL_NAMES = ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot", "h_dot error", "beta error")
_RATE_INDEX = (3, 4, 5, 10, 11, 12)


class TrimCondition(NamedTuple):
    """A flight condition to trim at: geometric altitude (m) and true airspeed (m/s)."""

    altitude_m: float
    tas_mps: float


DEFAULT_TRIM = TrimCondition(altitude_m=1000.0, tas_mps=53.6)
"""Used when neither the caller nor the aircraft file gives a trim condition."""


class TrimError(ValueError):
    """The aircraft cannot be trimmed at the requested condition; the message says why."""


@dataclass(frozen=True)
class FlightCondition:
    """What to trim for (SI). Give at most one of ``turn_rate_radps`` and ``bank_rad``; a turn is
    coordinated (β = 0), so it excludes ``sideslip_rad``; a pull-up is wings level and straight."""

    altitude_m: float
    tas_mps: float
    gamma_rad: float = 0.0
    """Flight-path angle, rad (positive climbing)."""
    turn_rate_radps: float | None = None
    """Rate of turn about the vertical, rad/s (positive to the right)."""
    bank_rad: float | None = None
    """Bank angle of a coordinated turn, rad (positive right wing down)."""
    sideslip_rad: float = 0.0
    """Sideslip angle β of a steady-heading sideslip, rad (positive wind from the right)."""
    pitch_rate_radps: float = 0.0
    """Body pitch rate of a symmetric pull-up, rad/s."""

    def __post_init__(self) -> None:
        for name in ("altitude_m", "tas_mps", "gamma_rad", "sideslip_rad", "pitch_rate_radps"):
            if not math.isfinite(getattr(self, name)):
                raise TrimError(f"{name} must be finite, got {getattr(self, name)!r}")
        if not self.tas_mps > 0.0:
            raise TrimError(f"true airspeed must be positive and finite, got {self.tas_mps!r} m/s")
        if abs(self.gamma_rad) >= 0.5 * math.pi:
            raise TrimError(f"flight-path angle {self.gamma_rad!r} rad must be within ±π/2")
        if self.turn_rate_radps is not None and self.bank_rad is not None:
            raise TrimError("give a turn rate or a bank angle, not both")
        turning = self.turn_rate_radps is not None or self.bank_rad is not None
        if self.bank_rad is not None and not abs(self.bank_rad) < 0.5 * math.pi:
            raise TrimError(f"bank angle {self.bank_rad!r} rad must be within ±π/2")
        if turning and self.sideslip_rad != 0.0:
            raise TrimError("a turn is coordinated (sideslip 0): give a turn or a sideslip, not both")
        if self.pitch_rate_radps != 0.0 and (turning or self.sideslip_rad != 0.0):
            raise TrimError("a pull-up is symmetric: no turn or sideslip with a pitch rate")

    @property
    def kind(self) -> str:
        """'level', 'climb', 'turn', 'sideslip' or 'pull-up'."""
        if self.pitch_rate_radps != 0.0:
            return "pull-up"
        if self.turn_rate_radps is not None or self.bank_rad is not None:
            return "turn"
        if self.sideslip_rad != 0.0:
            return "sideslip"
        return "level" if self.gamma_rad == 0.0 else "climb"


@dataclass(frozen=True)
class TrimResult:
    """A trimmed flight condition: the full state (13 + the model's own), the controls, the residual."""

    state: State
    controls: Controls
    residual_max: float
    """max |residual| (SI): body accelerations, the model's own state rates, the flight-path error."""
    alpha_rad: float
    theta_rad: float
    iterations: int
    """Number of residual evaluations the solver used."""
    condition: FlightCondition | None = field(default=None, compare=False)
    beta_rad: float = 0.0
    phi_rad: float = 0.0
    turn_rate_radps: float = 0.0
    load_factor: float = 1.0
    """Normal load factor n = −(aero + thrust force along body z)/(m g)."""


def gamma_from_vertical_speed(tas_mps: float, vertical_speed_mps: float) -> float:
    """Flight-path angle γ (rad) of a climb (+) or descent (−) at ``vertical_speed_mps`` and TAS."""
    if not abs(vertical_speed_mps) < tas_mps:
        raise TrimError(
            f"vertical speed {vertical_speed_mps:g} m/s must be below the airspeed {tas_mps:g} m/s"
        )
    return math.asin(vertical_speed_mps / tas_mps)


def default_trim_condition(model: AircraftModel) -> TrimCondition:
    """The aircraft file's trim condition (``trim_altitude_m``, ``trim_tas_mps``)."""
    return TrimCondition(model.trim_altitude_m, model.trim_tas_mps)


def level_state(altitude_m: float, tas_mps: float, alpha_rad: float) -> State:
    """13-state of wings-level flight heading north at ``altitude_m`` with θ = α (level flight path)."""
    return flight_state(altitude_m, tas_mps, alpha_rad, 0.0, 0.0, alpha_rad, (0.0, 0.0, 0.0))


def flight_state(
    altitude_m: float,
    tas_mps: float,
    alpha_rad: float,
    beta_rad: float,
    phi_rad: float,
    theta_rad: float,
    omega_body_radps: tuple[float, float, float],
) -> State:
    """13-state heading north (ψ = 0) at the origin from air data, attitude and body rates (SI)."""
    ca, sa, cb, sb = math.cos(alpha_rad), math.sin(alpha_rad), math.cos(beta_rad), math.sin(beta_rad)
    q = euler_to_quat(phi_rad, theta_rad, 0.0)
    return (0.0, 0.0, -altitude_m, tas_mps * ca * cb, tas_mps * sb, tas_mps * sa * cb, *q, *omega_body_radps)


def _extra_states(model: AircraftModel, de: float, da: float, dr: float, thr: float) -> tuple[float, ...]:
    if isinstance(model, FixedWingModel):
        return rest_deflections(model.gear)
    de, da, dr, thr = clamp_controls(
        model, Controls(elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=thr)
    )
    return model.equilibrium_extra(de, da, dr, thr)


def _initial_guess(
    model: AircraftModel, h: float, v: float, load_factor: float
) -> tuple[float, float, float]:
    """(α, δe, throttle): from the linear lift and moment equations for a derivative model."""
    if not isinstance(model, FixedWingModel):
        return model.trim_guess(h, v)
    from simulator.atmosphere import isa  # local: isa validates the altitude with a clear message

    qbar = 0.5 * isa(h).density_kgm3 * v * v
    cl_needed = load_factor * model.mass_kg * G0_MPS2 / (qbar * model.wing_area_m2)
    alpha0 = (cl_needed - model.cl0_nd) / model.cl_alpha_per_rad
    alpha0 = max(min(alpha0, 0.5), -0.5)
    de0 = -(model.cm0_nd + model.cm_alpha_per_rad * alpha0) / model.cm_de_per_rad
    return alpha0, de0, 0.5


def describe_condition(c: FlightCondition) -> str:
    """The condition in words and SI units, e.g. ``level at h = 1000 m, TAS = 53.6 m/s``."""
    parts = [f"h = {c.altitude_m:g} m", f"TAS = {c.tas_mps:g} m/s"]
    if c.gamma_rad:
        parts.append(f"gamma = {c.gamma_rad:g} rad")
    if c.turn_rate_radps is not None:
        parts.append(f"turn rate = {c.turn_rate_radps:g} rad/s")
    if c.bank_rad is not None:
        parts.append(f"bank = {c.bank_rad:g} rad")
    if c.sideslip_rad:
        parts.append(f"sideslip = {c.sideslip_rad:g} rad")
    if c.pitch_rate_radps:
        parts.append(f"pitch rate = {c.pitch_rate_radps:g} rad/s")
    return f"{c.kind} at " + ", ".join(parts)


class _Problem:
    """The trim equations of one model and condition, as functions of the nine unknowns."""

    def __init__(self, model: AircraftModel, condition: FlightCondition) -> None:
        self.model, self.c = model, condition
        self.rates_fn = dynamics(model).rates

    def state_and_controls(self, z: np.ndarray) -> tuple[State, tuple[float, float, float, float]]:
        alpha, beta, phi, theta, de, da, dr, thr, omega = (float(v) for v in z)
        st, ct = math.sin(theta), math.cos(theta)
        q = omega * math.sin(phi) * ct + self.c.pitch_rate_radps
        rates = (-omega * st, q, omega * math.cos(phi) * ct)
        x = flight_state(self.c.altitude_m, self.c.tas_mps, alpha, beta, phi, theta, rates)
        return x + _extra_states(self.model, de, da, dr, thr), (de, da, dr, thr)

    def residuals(self, z: np.ndarray, x: State | None = None, u: tuple | None = None) -> list[float]:
        """u̇ v̇ ẇ ṗ q̇ ṙ, ḣ error, β error, then ω or φ error, then the model's own state rates."""
        if x is None:
            x, u = self.state_and_controls(z)
        r = self.rates_fn(x, *u)
        c = self.c
        last = z[2] - c.bank_rad if c.bank_rad is not None else z[8] - (c.turn_rate_radps or 0.0)
        return [
            *(r[i] for i in _RATE_INDEX),
            -r[2] - c.tas_mps * math.sin(c.gamma_rad),
            z[1] - c.sideslip_rad,
            last,
            *r[13:],
        ]


def _worst(residuals: list[float]) -> tuple[float, str]:
    names = (*_RESIDUAL_NAMES, "bank/turn-rate error", *(f"state {13 + i} rate" for i in range(99)))
    i = max(range(len(residuals)), key=lambda k: abs(residuals[k]))
    return abs(residuals[i]), names[i]


def trim(model: AircraftModel, condition: FlightCondition) -> TrimResult:
    """Trim ``model`` at ``condition`` (see the module docstring for what is solved and held).

    Raises TrimError naming the limit that was hit (stall angle of attack, a surface at its stop,
    throttle above 1 or below 0) and the residual that stays large there, or naming the residual when
    the solver does not converge below :data:`RESIDUAL_TOLERANCE`. Raises ValueError (the
    atmosphere's) for an altitude outside the standard atmosphere.
    """
    from simulator.atmosphere import isa  # local: isa validates the altitude with a clear message

    c = condition
    isa(c.altitude_m)
    problem = _Problem(model, c)
    if c.bank_rad is not None:
        phi0 = c.bank_rad
        omega0 = G0_MPS2 * math.tan(phi0) / c.tas_mps
    else:
        omega0 = c.turn_rate_radps or 0.0
        phi0 = math.atan(omega0 * c.tas_mps / G0_MPS2)
    n0 = 1.0 / math.cos(phi0) + c.tas_mps * c.pitch_rate_radps / G0_MPS2
    alpha0, de0, thr0 = _initial_guess(model, c.altitude_m, c.tas_mps, n0)
    z0 = np.array([alpha0, c.sideslip_rad, phi0, alpha0 + c.gamma_rad, de0, 0.0, 0.0, thr0, omega0])
    n_eq = 9

    _refuse_ground_contact(model, problem.state_and_controls(z0)[0], describe_condition(c))
    solution = least_squares(
        lambda z: problem.residuals(z)[:n_eq], z0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
        x_scale=np.array([0.1, 0.1, 0.3, 0.1, 0.1, 0.1, 0.1, 0.5, 0.1]),
    )  # fmt: skip
    z = solution.x
    alpha, beta, phi, theta, de, da, dr, thr, omega = (float(v) for v in z)
    x, u = problem.state_and_controls(z)
    worst, worst_name = _worst(problem.residuals(z, x, u))
    where = describe_condition(c)

    _refuse_ground_contact(model, x, where)
    limits_hit = []
    if alpha > model.alpha_stall_rad:
        limits_hit.append(
            f"speed below stall: alpha {alpha:.4f} rad exceeds the stall limit {model.alpha_stall_rad:g} rad"
        )
    for name, value, limit in (
        ("elevator", de, model.elevator_max_rad),
        ("aileron", da, model.aileron_max_rad),
        ("rudder", dr, model.rudder_max_rad),
    ):
        if abs(value) > limit:
            limits_hit.append(f"{name} at its stop: {value:.4f} rad needed, limit ±{limit:g} rad")
    if thr > 1.0:
        limits_hit.append(f"throttle would exceed 1 ({thr:.4f} needed)")
    if thr < 0.0:
        limits_hit.append(f"throttle would be below 0 ({thr:.4f} needed)")
    if limits_hit:
        de_c, da_c, dr_c, thr_c = clamp_controls(
            model, Controls(elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=thr)
        )
        # at the limit, the condition as asked (β, ω or φ) and the physical equations' residuals
        beta_c, omega_c = c.sideslip_rad, omega if c.turn_rate_radps is None else c.turn_rate_radps
        phi_c = phi if c.bank_rad is None else c.bank_rad
        z_c = np.array(
            [min(alpha, model.alpha_stall_rad), beta_c, phi_c, theta, de_c, da_c, dr_c, thr_c, omega_c]
        )
        limited = problem.residuals(z_c)[:7]
        value, name = _worst(limited)
        signed = limited[[abs(v) for v in limited].index(value)]
        raise TrimError(
            f"cannot trim {where}: {'; '.join(limits_hit)}; at the limit, residual {name} stays "
            f"{signed:+.4g} (|{value:.3g}| > {RESIDUAL_TOLERANCE:g})"
        )
    if not worst < RESIDUAL_TOLERANCE:
        raise TrimError(
            f"cannot trim {where}: solver stopped ({solution.message}) with residual {worst_name} "
            f"= {worst:.3g} > {RESIDUAL_TOLERANCE:g}"
        )
    fz = dynamics(model).forces(x, *u)[2]
    return TrimResult(
        state=x,
        controls=Controls(elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=thr),
        residual_max=worst,
        alpha_rad=alpha,
        theta_rad=theta,
        iterations=int(solution.nfev),
        condition=c,
        beta_rad=beta,
        phi_rad=phi,
        turn_rate_radps=omega,
        load_factor=-fz / (model.mass_kg * G0_MPS2),
    )


def _refuse_ground_contact(model: AircraftModel, x: State, where: str) -> None:
    touching = _legs_in_contact(model, x)
    if touching:
        raise TrimError(
            f"cannot trim {where} in flight: the landing gear ({', '.join(touching)}) would be in the "
            f"ground (the runway is at h = 0 m); trim higher, or on the ground (trim_on_ground)"
        )


def _legs_in_contact(model: AircraftModel, x: State) -> list[str]:
    gear = landing_gear(model)
    if gear is None:
        return []
    q = (x[6], x[7], x[8], x[9])
    return [leg.name for leg in gear.legs if x[2] + rotate_body_to_ned(q, leg.position_body_m)[2] > 0.0]


_GROUND_ATTITUDE_RAD = 0.5
"""Pitch and roll bound of the ground-trim search, rad (a wheeled aircraft rests within it)."""


def _resting_on_every_leg(gear: LandingGear, squash_m: float) -> np.ndarray:
    """The ground trim's first guess (CG's NED z, roll, pitch): the attitude at which every leg's contact
    point touches the level ground (least squares over the legs, in small angles: a point at body
    (x, y, z) is at NED z + z − θ x + φ y), lowered by the struts' static compression ``squash_m``. From
    level, the solver found the C172's tipping balance on its nose and one main wheel (22.8° of bank):
    at level only the nose wheel touches, and a nose wheel off the centre line rolls the aircraft."""
    points = np.array([leg.position_body_m for leg in gear.legs])
    lines = np.column_stack([np.ones(len(points)), points[:, 1], -points[:, 0]])
    (height, phi, theta), *_ = np.linalg.lstsq(lines, -points[:, 2], rcond=None)
    return np.array([height + squash_m, phi, theta])


def trim_on_ground(model: AircraftModel) -> TrimResult:
    """``model`` at rest on its landing gear on the level runway (h = 0), engine idle (throttle 0),
    surfaces neutral, brakes off, heading north: the CG height and the pitch and roll at which the
    struts carry the weight (ẇ = ṗ = q̇ = 0; v̇, ṙ are zero at rest on level ground and are checked).
    u̇ is zero too with no thrust at idle; an engine's idle thrust (the F-16's 4.7 kN) the tyres do not
    hold at the trim (their deflections are zero, unloaded), so u̇ = T/m is checked against what full
    brakes hold, g Σ μ_brake N / W, instead: released, such an aircraft rolls unless braked, and
    braked its tyres deflect until they carry the thrust. ``residual_max`` is
    over the other rates. ``alpha_rad`` is 0 (no airspeed); ``load_factor`` is the gear's share of the
    weight along body z (cos θ cos φ when it carries it all).
    Raises TrimError for an aircraft without gear, when no rest attitude is found, or when the brakes
    cannot hold the idle thrust.
    """
    gear = landing_gear(model)
    if gear is None:
        raise TrimError(f"aircraft {model.key} has no landing gear: it cannot be trimmed on the ground")
    rates_fn = dynamics(model).rates
    controls = (0.0, 0.0, 0.0, 0.0)

    def state(z: np.ndarray) -> State:
        d, phi, theta = (float(v) for v in z)
        x = (0.0, 0.0, d, 0.0, 0.0, 0.0, *euler_to_quat(phi, theta, 0.0), 0.0, 0.0, 0.0)
        return x + _extra_states(model, *controls)

    def residuals(z: np.ndarray) -> list[float]:
        r = rates_fn(state(z), *controls)
        return [r[5], r[10], r[11]]

    lowest = max(leg.position_body_m[2] for leg in gear.legs)
    squash = model.mass_kg * G0_MPS2 / sum(leg.stiffness_npm for leg in gear.legs)  # static compression
    solution = least_squares(
        residuals, _resting_on_every_leg(gear, squash), method="trf", xtol=1e-15, ftol=1e-15,
        gtol=1e-15, x_scale=np.array([0.1, 0.01, 0.01]),
        bounds=([-lowest - 1.0, -_GROUND_ATTITUDE_RAD, -_GROUND_ATTITUDE_RAD],
                [-lowest + 1.0, _GROUND_ATTITUDE_RAD, _GROUND_ATTITUDE_RAD]),
    )  # fmt: skip
    x = state(solution.x)
    off_the_ground = sorted({leg.name for leg in gear.legs} - set(_legs_in_contact(model, x)))
    if off_the_ground:
        raise TrimError(
            f"cannot trim {model.key} on the ground: at the balance the solver found "
            f"(roll {math.degrees(solution.x[1]):.1f}°, pitch {math.degrees(solution.x[2]):.1f}°) "
            f"{', '.join(off_the_ground)} {'is' if len(off_the_ground) == 1 else 'are'} off the ground"
        )
    r = rates_fn(x, *controls)
    normals_n = leg_loads_n(gear, x)
    brakes_hold_mps2 = (
        sum(leg.braking_friction_nd * n for leg, n in zip(gear.legs, normals_n, strict=True)) / model.mass_kg
    )
    if abs(r[3]) < brakes_hold_mps2:
        r = (*r[:3], 0.0, *r[4:])  # the idle thrust, held by the brakes
    all_residuals = [r[i] for i in _RATE_INDEX]
    worst = max(abs(v) for v in all_residuals)
    if not worst < RESIDUAL_TOLERANCE:
        name = _RESIDUAL_NAMES[[abs(v) for v in all_residuals].index(worst)]
        raise TrimError(
            f"cannot trim {model.key} on the ground: solver stopped ({solution.message}) with residual "
            f"{name} = {worst:.3g} > {RESIDUAL_TOLERANCE:g}"
        )
    gear_fz = gear_forces(gear, x, 0.0, 0.0)[2]
    _, phi, theta = (float(v) for v in solution.x)
    return TrimResult(
        state=x,
        controls=Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0),
        residual_max=worst,
        alpha_rad=0.0,
        theta_rad=theta,
        iterations=int(solution.nfev),
        phi_rad=phi,
        load_factor=-gear_fz / (model.mass_kg * G0_MPS2),
    )


@dataclass(frozen=True)
class RoundEarthTrim:
    """Straight flight, level or at a constant flight-path angle, on the rotating WGS-84 Earth (SI)."""

    state_ecef: State
    """Round-Earth state (:mod:`simulator.earth`): ECEF position, Earth-relative velocity, body→ECEF
    quaternion, body rates relative to inertial space; then the model's own states."""
    controls: Controls
    alpha_rad: float
    theta_rad: float
    phi_rad: float
    """The bank that balances the Coriolis force (2 Ω V sin(lat) to the right in the northern hemisphere)."""
    load_factor: float
    """Aero + thrust force along −body z over m g0."""
    residual_max: float
    """max |rate| of the Earth-relative NED velocity (m/s²), of the body rates (rad/s²), of the
    model's own states, and |vertical speed − V sin γ| (m/s)."""
    iterations: int


def _transport_radps(lat_rad: float, h_m: float, v_ned_mps: tuple[float, float, float]) -> tuple:
    """Angular velocity of local-level NED relative to inertial space, in NED (rad/s): Earth rate +
    transport rate over the WGS-84 ellipsoid (meridian radius M, prime-vertical radius N)."""
    from simulator.earth import OMEGA_E_RADPS, radii_of_curvature_m

    s = math.sin(lat_rad)
    m_radius, n_radius = radii_of_curvature_m(lat_rad)
    vn, ve, _ = v_ned_mps
    return (
        OMEGA_E_RADPS * math.cos(lat_rad) + ve / (n_radius + h_m),
        -vn / (m_radius + h_m),
        -OMEGA_E_RADPS * s - ve * math.tan(lat_rad) / (n_radius + h_m),
    )


def trim_round_earth(
    model: AircraftModel,
    lat_rad: float,
    lon_rad: float,
    altitude_m: float,
    tas_mps: float,
    heading_rad: float = 0.0,
    gamma_rad: float = 0.0,
    turn_rate_radps: float = 0.0,
    sideslip_rad: float = 0.0,
    pitch_rate_radps: float = 0.0,
) -> RoundEarthTrim:
    """Trim ``model`` at a geodetic position on the rotating Earth, in still air (true airspeed =
    Earth-relative speed), for the flat-Earth trim's kinds (:class:`FlightCondition`, whose rules on
    combining them apply): straight and level, or climbing at ``gamma_rad`` (rad, positive up); a
    coordinated turn at ``turn_rate_radps`` (rad/s, positive right); a steady-heading sideslip at
    ``sideslip_rad``; a symmetric pull-up at ``pitch_rate_radps`` (rad/s), with the body yawed to
    ``heading_rad`` (true heading, rad). Unknowns α, θ, φ, δe, δa, δr, throttle; equations: the rates of
    the Earth-relative NED velocity (3) and of the body rates relative to inertial space (3) equal to
    those of the steady motion (heading turning at ψ̇, pitch at θ̇ = q, attitude otherwise fixed, along
    which both rates are central differences), and the vertical speed equal to V sin γ. (Steady at the
    instant: density and gravity change with height.) Errors as :func:`trim`."""
    from simulator import earth
    from simulator.atmosphere import isa
    from simulator.rigid_body import rotate_ned_to_body

    isa(altitude_m)
    if not (tas_mps > 0.0 and math.isfinite(tas_mps)):
        raise TrimError(f"true airspeed must be positive and finite, got {tas_mps!r} m/s")
    if not abs(lat_rad) < 0.5 * math.pi - 1e-6:
        raise TrimError(
            f"latitude {lat_rad!r} rad: a trim needs |lat| < π/2 (local north undefined at a pole)"
        )
    if not math.isfinite(heading_rad):
        raise TrimError(f"heading_rad must be finite, got {heading_rad!r}")
    if not math.isfinite(turn_rate_radps):
        raise TrimError(f"turn_rate_radps must be finite, got {turn_rate_radps!r}")
    turn = turn_rate_radps if turn_rate_radps != 0.0 else None
    condition = FlightCondition(
        altitude_m, tas_mps, gamma_rad=gamma_rad, turn_rate_radps=turn, sideslip_rad=sideslip_rad,
        pitch_rate_radps=pitch_rate_radps,
    )  # fmt: skip
    cb, sb = math.cos(sideslip_rad), math.sin(sideslip_rad)
    forces_fn = dynamics(model).forces
    rates_fn = dynamics(model).rates
    props = model.mass_properties
    omega_ie_ned = (earth.OMEGA_E_RADPS * math.cos(lat_rad), 0.0, -earth.OMEGA_E_RADPS * math.sin(lat_rad))

    def body_rates(phi: float, theta: float, alpha: float, t_s: float) -> tuple[tuple, tuple, tuple]:
        """(ω_ib in body axes, q body→NED, NED velocity) t_s into the steady motion (t_s is a central-
        difference step: latitude and height move at their rates at t = 0)."""
        psi = heading_rad + turn_rate_radps * t_s
        q_bn = euler_to_quat(phi, theta + pitch_rate_radps * t_s, psi)
        v_body = (tas_mps * math.cos(alpha) * cb, tas_mps * sb, tas_mps * math.sin(alpha) * cb)
        v_ned = rotate_body_to_ned(q_bn, v_body)
        lat = lat_rad - _transport_radps(lat_rad, altitude_m, v_ned)[1] * t_s  # φ̇ = vn / (M + h)
        omega_ln = _transport_radps(lat, altitude_m - v_ned[2] * t_s, v_ned)
        omega_in = (  # + the turn about local down and the pitch about the yawed y axis
            omega_ln[0] - pitch_rate_radps * math.sin(psi),
            omega_ln[1] + pitch_rate_radps * math.cos(psi),
            omega_ln[2] + turn_rate_radps,
        )
        return rotate_ned_to_body(q_bn, omega_in), q_bn, v_ned

    def build(z: np.ndarray) -> tuple[State, State, tuple]:
        alpha, phi, theta, de, da, dr, thr = (float(v) for v in z)
        omega_ib, q_bn, v_ned = body_rates(phi, theta, alpha, 0.0)
        v_body = rotate_ned_to_body(q_bn, v_ned)
        omega_eb = [a - b for a, b in zip(omega_ib, rotate_ned_to_body(q_bn, omega_ie_ned), strict=True)]
        extra = _extra_states(model, de, da, dr, thr)
        flat = (0.0, 0.0, -altitude_m, *v_body, *q_bn, *omega_eb, *extra)  # the air sees Earth-relative rates
        x = earth.initial_state(lat_rad, lon_rad, altitude_m, v_ned, q_bn, omega_ib) + extra
        return x, flat, (de, da, dr, thr)

    def residuals(z: np.ndarray) -> list[float]:
        x, flat, u = build(z)
        out = forces_fn(flat, *u)
        d = earth.derivatives_ecef(props, x[:13], out[0:3], out[3:6])
        h = 1e-3  # s: the NED velocity's rate by a central difference along the motion
        ahead = earth.velocity_ned(tuple(a + h * b for a, b in zip(x[:13], d, strict=True)))
        behind = earth.velocity_ned(tuple(a - h * b for a, b in zip(x[:13], d, strict=True)))
        v_dot = [(a - b) / (2.0 * h) for a, b in zip(ahead, behind, strict=True)]
        vd = earth.velocity_ned(x[:13])[2]
        alpha, phi, theta = (float(v) for v in z[:3])
        (omega_ahead, _, v_ahead), (omega_behind, _, v_behind) = (
            body_rates(phi, theta, alpha, t) for t in (h, -h)
        )
        v_dot_steady = [(a - b) / (2.0 * h) for a, b in zip(v_ahead, v_behind, strict=True)]
        omega_dot_steady = [(a - b) / (2.0 * h) for a, b in zip(omega_ahead, omega_behind, strict=True)]
        return [
            *(a - b for a, b in zip(v_dot, v_dot_steady, strict=True)),
            *(a - b for a, b in zip(d[10:13], omega_dot_steady, strict=True)),
            vd + tas_mps * math.sin(gamma_rad),
            *rates_fn(flat, *u)[13:],
        ]

    flat_trim = trim(model, condition)
    c = flat_trim.controls
    z0 = np.array([flat_trim.alpha_rad, flat_trim.phi_rad, flat_trim.theta_rad, c.elevator_rad, c.aileron_rad,
                   c.rudder_rad, c.throttle])  # fmt: skip
    solution = least_squares(
        lambda z: residuals(z)[:7], z0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
        x_scale=np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.5]),
    )  # fmt: skip
    alpha, phi, theta, de, da, dr, thr = (float(v) for v in solution.x)
    final = residuals(solution.x)
    worst = max(abs(v) for v in final)
    place = f"on the round Earth at lat {lat_rad:g} rad, heading {heading_rad:g} rad"
    where = f"{place}: {describe_condition(condition)}"
    limits = [f"{name} at its stop ({value:.4f} rad)" for name, value, limit in (
        ("elevator", de, model.elevator_max_rad), ("aileron", da, model.aileron_max_rad),
        ("rudder", dr, model.rudder_max_rad)) if abs(value) > limit]  # fmt: skip
    if not 0.0 <= thr <= 1.0:
        limits.append(f"throttle outside 0..1 ({thr:.4f} needed)")
    if limits or not worst < RESIDUAL_TOLERANCE:
        raise TrimError(f"cannot trim {where}: {'; '.join(limits) or 'solver stopped'}; residual {worst:.3g}")
    x, flat, u = build(solution.x)
    fz = forces_fn(flat, *u)[2]
    return RoundEarthTrim(
        state_ecef=x,
        controls=Controls(elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=thr),
        alpha_rad=alpha, theta_rad=theta, phi_rad=phi, load_factor=-fz / (model.mass_kg * G0_MPS2),
        residual_max=worst, iterations=int(solution.nfev),
    )  # fmt: skip


def trim_straight_level(
    model: AircraftModel, altitude_m: float | None = None, tas_mps: float | None = None
) -> TrimResult:
    """Trim ``model`` for straight, wings-level, constant-altitude flight heading north.

    ``altitude_m`` (geometric, m) and ``tas_mps`` (true airspeed, m/s) default to the aircraft
    file's trim condition. Errors as :func:`trim`.
    """
    default = default_trim_condition(model)
    h = default.altitude_m if altitude_m is None else float(altitude_m)
    v = default.tas_mps if tas_mps is None else float(tas_mps)
    return trim(model, FlightCondition(h, v))


__all__ = [
    "DEFAULT_TRIM",
    "RESIDUAL_TOLERANCE",
    "FlightCondition",
    "RoundEarthTrim",
    "TrimCondition",
    "TrimError",
    "TrimResult",
    "default_trim_condition",
    "flight_state",
    "gamma_from_vertical_speed",
    "level_state",
    "trim",
    "trim_on_ground",
    "trim_round_earth",
    "trim_straight_level",
]
