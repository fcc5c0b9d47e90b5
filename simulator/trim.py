"""Trim: the controls and attitude for steady straight, wings-level flight.

:func:`trim_straight_level` solves for angle of attack α, elevator δe and throttle so that the
airframe's state rates are zero in level flight (flight-path angle 0, so pitch θ = α) heading north.
The solver (scipy ``least_squares``, Levenberg–Marquardt) works on the unclamped controls; the
solution is then checked against the model's limits, so an impossible trim says which limit it hit.
A model with its own states (actuators, engine) has them at rest on the trim commands
(``model.equilibrium_extra``), so their rates are zero by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares

from simulator.aircraft import AircraftModel, FixedWingModel
from simulator.airframe import clamp_controls, dynamics
from simulator.messages import Controls
from simulator.rigid_body import G0_MPS2, State, euler_to_quat

RESIDUAL_TOLERANCE = 1e-6
"""Largest accepted |state rate| at trim (SI: m/s², rad/s², 1/s), position rates excluded."""

_STATE_NAMES = ("n_dot", "e_dot", "d_dot", "u_dot", "v_dot", "w_dot",
                "qw_dot", "qx_dot", "qy_dot", "qz_dot", "p_dot", "q_dot", "r_dot")  # fmt: skip


class TrimCondition(NamedTuple):
    """A flight condition to trim at: geometric altitude (m) and true airspeed (m/s)."""

    altitude_m: float
    tas_mps: float


DEFAULT_TRIM = TrimCondition(altitude_m=1000.0, tas_mps=53.6)
"""Used when neither the caller nor the aircraft file gives a trim condition."""


class TrimError(ValueError):
    """The aircraft cannot be trimmed at the requested condition; the message says why."""


@dataclass(frozen=True)
class TrimResult:
    """A trimmed flight condition: the full state (13 + the model's own), the controls, the residual."""

    state: State
    controls: Controls
    residual_max: float
    """max |state rate| over all components except the position rates (SI units)."""
    alpha_rad: float
    theta_rad: float
    iterations: int
    """Number of residual evaluations the solver used."""


def default_trim_condition(model: AircraftModel) -> TrimCondition:
    """The aircraft file's trim condition (``trim_altitude_m``, ``trim_tas_mps``)."""
    return TrimCondition(model.trim_altitude_m, model.trim_tas_mps)


def level_state(altitude_m: float, tas_mps: float, alpha_rad: float) -> State:
    """13-state of wings-level flight heading north at ``altitude_m`` with θ = α (level flight path)."""
    q = euler_to_quat(0.0, alpha_rad, 0.0)
    return (0.0, 0.0, -altitude_m, tas_mps * math.cos(alpha_rad), 0.0, tas_mps * math.sin(alpha_rad),
            *q, 0.0, 0.0, 0.0)  # fmt: skip


def _residual_max(rates: State) -> tuple[float, str]:
    worst = max(range(3, 13), key=lambda i: abs(rates[i]))
    return abs(rates[worst]), _STATE_NAMES[worst]


def _extra_states(model: AircraftModel, de: float, thr: float) -> tuple[float, ...]:
    if isinstance(model, FixedWingModel):
        return ()
    de, _, _, thr = clamp_controls(
        model, Controls(elevator_rad=de, aileron_rad=0.0, rudder_rad=0.0, throttle=thr)
    )
    return model.equilibrium_extra(de, 0.0, 0.0, thr)


def _initial_guess(model: AircraftModel, h: float, v: float) -> tuple[float, float, float]:
    """(α, δe, throttle): from the linear lift and moment equations for a derivative model."""
    if not isinstance(model, FixedWingModel):
        return model.trim_guess(h, v)
    from simulator.atmosphere import isa  # local: isa validates the altitude with a clear message

    qbar = 0.5 * isa(h).density_kgm3 * v * v
    cl_needed = model.mass_kg * G0_MPS2 / (qbar * model.wing_area_m2)
    alpha0 = (cl_needed - model.cl0_nd) / model.cl_alpha_per_rad
    alpha0 = max(min(alpha0, 0.5), -0.5)
    de0 = -(model.cm0_nd + model.cm_alpha_per_rad * alpha0) / model.cm_de_per_rad
    return alpha0, de0, 0.5


def trim_straight_level(
    model: AircraftModel, altitude_m: float | None = None, tas_mps: float | None = None
) -> TrimResult:
    """Trim ``model`` for straight, wings-level, constant-altitude flight heading north.

    ``altitude_m`` (geometric, m) and ``tas_mps`` (true airspeed, m/s) default to the aircraft
    file's trim condition. Raises TrimError naming the limit that was hit (stall angle of attack,
    elevator stop, throttle above 1 or below 0) and the residual that stays large, or naming the
    residual when the solver does not converge below :data:`RESIDUAL_TOLERANCE`.
    """
    default = default_trim_condition(model)
    h = default.altitude_m if altitude_m is None else float(altitude_m)
    v = default.tas_mps if tas_mps is None else float(tas_mps)
    if not (v > 0.0 and math.isfinite(v)):
        raise TrimError(f"true airspeed must be positive and finite, got {v!r} m/s")
    state_rates = dynamics(model).rates

    def full_state(alpha: float, de: float, thr: float) -> State:
        return level_state(h, v, alpha) + _extra_states(model, de, thr)

    def rates(z: np.ndarray) -> State:
        alpha, de, thr = float(z[0]), float(z[1]), float(z[2])
        return state_rates(full_state(alpha, de, thr), de, 0.0, 0.0, thr)

    def residual(z: np.ndarray) -> list[float]:
        r = rates(z)
        return [r[3], r[5], r[11]]

    from simulator.atmosphere import isa  # local: isa validates the altitude with a clear message

    isa(h)
    alpha0, de0, thr0 = _initial_guess(model, h, v)
    solution = least_squares(
        residual, np.array([alpha0, de0, thr0]), method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
        x_scale=np.array([0.1, 0.1, 0.5]),
    )  # fmt: skip
    alpha, de, thr = (float(value) for value in solution.x)
    worst, worst_name = _residual_max(rates(solution.x))
    where = f"at h = {h:g} m, TAS = {v:g} m/s"

    limits_hit = []
    if alpha > model.alpha_stall_rad:
        limits_hit.append(
            f"speed below stall: alpha {alpha:.4f} rad exceeds the stall limit {model.alpha_stall_rad:g} rad"
        )
    if abs(de) > model.elevator_max_rad:
        limits_hit.append(f"elevator at its stop: {de:.4f} rad needed, limit ±{model.elevator_max_rad:g} rad")
    if thr > 1.0:
        limits_hit.append(f"throttle would exceed 1 ({thr:.4f} needed)")
    if thr < 0.0:
        limits_hit.append(f"throttle would be below 0 ({thr:.4f} needed)")
    if limits_hit:
        de_c, _, _, thr_c = clamp_controls(
            model, Controls(elevator_rad=de, aileron_rad=0.0, rudder_rad=0.0, throttle=thr)
        )
        alpha_c = min(alpha, model.alpha_stall_rad)
        limited = state_rates(full_state(alpha_c, de_c, thr_c), de_c, 0.0, 0.0, thr_c)
        value, name = _residual_max(limited)
        raise TrimError(
            f"cannot trim {where}: {'; '.join(limits_hit)}; at the limit, residual {name} stays "
            f"{limited[_STATE_NAMES.index(name)]:+.4g} (|{value:.3g}| > {RESIDUAL_TOLERANCE:g})"
        )
    if not worst < RESIDUAL_TOLERANCE:
        raise TrimError(
            f"cannot trim {where}: solver stopped ({solution.message}) with residual {worst_name} "
            f"= {worst:.3g} > {RESIDUAL_TOLERANCE:g}"
        )
    controls = Controls(elevator_rad=de, aileron_rad=0.0, rudder_rad=0.0, throttle=thr)
    return TrimResult(
        state=full_state(alpha, de, thr),
        controls=controls,
        residual_max=worst,
        alpha_rad=alpha,
        theta_rad=alpha,
        iterations=int(solution.nfev),
    )
