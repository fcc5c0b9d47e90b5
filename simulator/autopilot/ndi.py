"""Nonlinear dynamic inversion: a 6-DOF attitude / flight-path controller from the aircraft's own model.

Time-scale separated loops, each inverting the model's own equations about the current state (SI,
body FRD, Euler angles z-y-x):

* **Inner (body rates).** Desired angular accelerations ω̇_des = ω_rate e + k_i ∫e + ω̇_ff
  (e = ω_cmd − ω; the integral stops while a surface is at its stop) are
  turned into surface deflections by inverting the moment equations I ω̇ = M(x, δ) − ω × I ω with the
  model's own moments: M at the surfaces' present positions from ``airframe.dynamics(model).forces``
  every tick, the control effectiveness ∂M/∂δ (3 × 3) by central differences of the same function
  every :attr:`NdiBandwidths.jacobian_period_s` (in whole ticks). Solved for δ within the surface limits: a
  surface that would pass its stop is held there and the other two solve the three moments in least
  squares (angular-acceleration units), in turn.
* **Sideslip.** r_cmd from the side-force equation: v̇ = Y/m + g cos θ sin φ − r u + p w with the
  model's side force Y, set to give β̇ = −ω_β β (sideslip zero: a coordinated turn).
* **Attitude.** Bank and pitch follow reference models (second order, ωn and ζ below) with their rate
  as feedforward and error gain ω_att: φ̇_cmd = φ̇_ref + ω_att (φ_ref − φ), likewise θ̇; p and q from
  the Euler kinematics with r_cmd.
* **Flight path** (instead of pitch). γ̇_des = γ̇_ref + ω_γ (γ_ref − γ) → the lift it needs,
  L = m (V γ̇_des + g cos γ)/cos φ → α_des = α + (L − L(α))/L_α with the model's lift and its slope by
  central differences → q_cmd = q_w + ω_α (α_des − α) + α̇_ff, q_w = (L − m g cos γ cos φ)/(m V) the
  rate of the wind axes, α̇_ff = (d/dt of that lift along the γ and bank references)/L_α.
* **Airspeed** (optional). V̇_des = ω_V (V_ref − V) → throttle from the force along the velocity and
  its slope in throttle (central differences; through the engine state at rest for a DAVE-ML engine).

A DAVE-ML aircraft's surfaces and engine lag their commands: the law runs the model's actuator and
engine equations on its own commands to know where they are (the State message does not carry
them). The law measures what the State message gives: air data (V, α, β relative to the air),
attitude, body rates, velocity over the ground (γ).

``effectiveness_scale`` makes the law's model wrong on purpose (robustness checks): its control
moments about the trim surfaces are that many times the true ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from simulator.aircraft import AircraftModel, FixedWingModel
from simulator.airframe import dynamics
from simulator.autopilot.elements import FirstOrderLowPass, clamp
from simulator.autopilot.law import AutopilotError
from simulator.autopilot.modeset import ModeSet, ModeSpec
from simulator.messages import AutopilotRequest, Controls, State
from simulator.propulsion import power_rate
from simulator.rigid_body import G0_MPS2
from simulator.runway import Runway
from simulator.trim import TrimResult

_FD_RAD = 1e-3
"""Central-difference step of the surfaces and of α, rad."""
_THROTTLE_STEP = 0.05
"""Central-difference step of the throttle, centred at least two steps inside 0..1 (an engine at idle
gives no slope below it)."""


@dataclass(frozen=True)
class NdiBandwidths:
    """The desired dynamics of each loop (rad/s), the reference models' damping and the Jacobian's
    update interval. The loops are separated by about a factor of three in bandwidth."""

    rate_radps: float = 6.0
    """Inner loops p, q, r: proportional gain (first order without the integral)."""
    rate_integral_per_s2: float = 4.5
    """Integral gain of the inner loops: with ``rate_radps`` the error dynamics s² + 6 s + 4.5 (roots
    −5.1 and −0.88 1/s); it removes what the model gets wrong about the moments."""
    attitude_radps: float = 2.0
    """Error gain of the bank and pitch loops."""
    sideslip_radps: float = 2.0
    bank_reference_radps: float = 1.5
    pitch_reference_radps: float = 1.0
    flight_path_reference_radps: float = 0.6
    flight_path_radps: float = 0.6
    """Error gain of the flight-path loop."""
    alpha_radps: float = 2.0
    airspeed_radps: float = 0.2
    """Airspeed loop (first order) and the time constant of its reference, 1/airspeed_radps."""
    reference_damping: float = 0.9
    jacobian_period_s: float = 0.05
    """How often the effectiveness, lift slope and thrust slope are re-derived (20 Hz; at least every
    tick): each costs ten evaluations of the model's forces."""

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"NDI {name} must be positive and finite, got {value!r}")


DEFAULT_BANDWIDTHS = NdiBandwidths()

BANK_LIMIT_RAD = math.radians(60.0)
FLIGHT_PATH_LIMIT_RAD = math.radians(15.0)
PITCH_LIMIT_RAD = math.radians(30.0)


class ReferenceModel:
    """ẍ = ωn² (c − x) − 2 ζ ωn ẋ, discretised exactly for a command held over each step ``dt_s``;
    gives the reference, its rate and its acceleration."""

    def __init__(self, natural_frequency_radps: float, damping: float, dt_s: float) -> None:
        wn = natural_frequency_radps
        a = np.array([[0.0, 1.0, 0.0], [-wn * wn, -2.0 * damping * wn, wn * wn], [0.0, 0.0, 0.0]])
        e = scipy.linalg.expm(a * dt_s)
        self._phi = e[:2, :2].tolist()
        self._gamma = e[:2, 2].tolist()
        self._wn2, self._2zwn = wn * wn, 2.0 * damping * wn
        self.x, self.x_dot, self.x_ddot = 0.0, 0.0, 0.0

    def reset(self, value: float) -> None:
        """At rest on ``value``."""
        self.x, self.x_dot, self.x_ddot = value, 0.0, 0.0

    def update(self, command: float) -> float:
        """One step towards ``command``; returns the reference."""
        (a, b), (c, d) = self._phi
        x, v = self.x, self.x_dot
        self.x = a * x + b * v + self._gamma[0] * command
        self.x_dot = c * x + d * v + self._gamma[1] * command
        self.x_ddot = self._wn2 * (command - self.x) - self._2zwn * self.x_dot
        return self.x


_MODES = {
    "attitude": ModeSpec(
        "bank_rad and pitch_rad by dynamic inversion, sideslip zero",
        {"bank_rad": (-BANK_LIMIT_RAD, BANK_LIMIT_RAD), "pitch_rad": (-PITCH_LIMIT_RAD, PITCH_LIMIT_RAD)},
        "path",
    ),
    "flight_path": ModeSpec(
        "bank_rad and flight_path_rad by dynamic inversion, sideslip zero",
        {
            "bank_rad": (-BANK_LIMIT_RAD, BANK_LIMIT_RAD),
            "flight_path_rad": (-FLIGHT_PATH_LIMIT_RAD, FLIGHT_PATH_LIMIT_RAD),
        },
        "path",
    ),
    "airspeed": ModeSpec(
        "tas_mps by throttle (dynamic inversion of the force along the path)",
        {"tas_mps": (1.0, 1000.0)},
        "speed",
    ),
}


class NdiLaw:
    """The NDI law (see the module docstring), flown at step ``dt_s``."""

    name = "ndi"
    axes: ClassVar[dict[str, tuple[str, ...]]] = {
        "pitch": ("attitude", "flight_path"), "roll": ("attitude", "flight_path"),
        "yaw": ("attitude", "flight_path"),
    }  # fmt: skip
    """Modes a pilot's input on each axis disconnects (the stage's override); ``airspeed`` stays."""

    def __init__(
        self,
        model: AircraftModel,
        trim_result: TrimResult,
        dt_s: float,
        bandwidths: NdiBandwidths = DEFAULT_BANDWIDTHS,
        effectiveness_scale: float = 1.0,
    ) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise AutopilotError(f"the law's step must be positive and finite, got {dt_s!r} s")
        if not (math.isfinite(effectiveness_scale) and effectiveness_scale > 0.0):
            raise ValueError(f"effectiveness_scale must be positive and finite, got {effectiveness_scale!r}")
        self.model, self.trim, self.dt_s, self.bw = model, trim_result, dt_s, bandwidths
        self.effectiveness_scale = effectiveness_scale
        self._forces = dynamics(model).forces
        self._daveml = not isinstance(model, FixedWingModel)
        props = model.mass_properties
        self._inertia = props.inertia_kgm2
        self._inertia_inv = props.inertia_inverse
        self._mass = props.mass_kg
        self._limits = (model.elevator_max_rad, model.aileron_max_rad, model.rudder_max_rad)
        c = trim_result.controls
        self._trim_surfaces = [c.elevator_rad, c.aileron_rad, c.rudder_rad]
        self._modes = ModeSet(_MODES)
        self._engaged: tuple[str, ...] = ()
        self._targets: dict[str, float] = {}
        self._bank = ReferenceModel(bandwidths.bank_reference_radps, bandwidths.reference_damping, dt_s)
        self._pitch = ReferenceModel(bandwidths.pitch_reference_radps, bandwidths.reference_damping, dt_s)
        self._path = ReferenceModel(
            bandwidths.flight_path_reference_radps, bandwidths.reference_damping, dt_s
        )
        self._speed = FirstOrderLowPass(1.0 / bandwidths.airspeed_radps, dt_s)
        self._tick = 0
        self._jacobian_ticks = max(1, round(bandwidths.jacobian_period_s / dt_s))
        self._rate_integral = [0.0, 0.0, 0.0]
        self._saturated = False
        self._b_inv: list[list[float]] | None = None
        self._b_scaled = np.eye(3)
        self._effectiveness = np.eye(3)
        self._bias = [[0.0] * 3 for _ in range(3)]
        self._lift_slope = 0.0
        self._thrust_slope = 0.0
        self._surfaces = list(self._trim_surfaces)
        self._engine = 100.0 * c.throttle
        self._throttle = c.throttle
        self._tracking = False

    # -- ControlLaw ------------------------------------------------------------------------------

    def modes(self) -> dict[str, str]:
        return self._modes.descriptions()

    def engaged(self) -> tuple[str, ...]:
        return self._engaged

    def targets(self) -> dict[str, float]:
        return dict(self._targets)

    def disengage_all(self, reason: str) -> None:
        self._engaged = ()
        self._targets = {}

    def reference(self) -> dict[str, float]:
        """Where the reference models are now (the desired response to the targets, SI) for the
        engaged modes' targets: ``bank_rad``, ``pitch_rad`` or ``flight_path_rad``, ``tas_mps``."""
        now = {"bank_rad": self._bank.x, "pitch_rad": self._pitch.x, "flight_path_rad": self._path.x,
               "tas_mps": self._speed.y}  # fmt: skip
        return {name: now[name] for name in self._targets}

    def request(self, request: AutopilotRequest, state: State) -> None:
        outcome = self._modes.plan(request, self._engaged)
        gamma = _flight_path(state)
        if not self._engaged and outcome.engaged:
            self._start(state)
        kept = {
            t: v for t, v in self._targets.items() if any(t in _MODES[m].targets for m in outcome.engaged)
        }
        for mode in outcome.newly_engaged:
            if mode in ("attitude", "flight_path"):
                self._bank.reset(state.euler_rad[0])
                kept["bank_rad"] = state.euler_rad[0]
            if mode == "attitude":
                self._pitch.reset(state.euler_rad[1])
                kept["pitch_rad"] = state.euler_rad[1]
                kept.pop("flight_path_rad", None)
            elif mode == "flight_path":
                self._path.reset(gamma)
                kept["flight_path_rad"] = gamma
                kept.pop("pitch_rad", None)
            elif mode == "airspeed":
                self._speed.reset(state.tas_mps)
                kept["tas_mps"] = state.tas_mps
        kept.update(outcome.targets)
        self._engaged, self._targets = outcome.engaged, kept

    def update(self, state: State, pilot: Controls) -> Controls:
        if not self._engaged:
            self._track(pilot)
            return pilot
        x = self._airframe_state(state)
        if self._b_inv is None or self._tick % self._jacobian_ticks == 0:
            self._linearise(x)
        self._tick += 1
        forces = self._with(x, self._surfaces)
        path = next((m for m in self._engaged if m in ("attitude", "flight_path")), None)
        elevator, aileron, rudder = pilot.elevator_rad, pilot.aileron_rad, pilot.rudder_rad
        if path is not None:
            elevator, aileron, rudder = self._surfaces_for(state, x, forces, path)
        throttle = pilot.throttle
        if "airspeed" in self._engaged:
            throttle = self._throttle_for(state, forces)
        out = Controls(elevator_rad=elevator, aileron_rad=aileron, rudder_rad=rudder, throttle=throttle)
        self._track(out)
        return out

    # -- the loops ---------------------------------------------------------------------------------

    def _surfaces_for(
        self, state: State, x: tuple[float, ...], out: tuple, path: str
    ) -> tuple[float, float, float]:
        bw, g = self.bw, G0_MPS2
        phi, theta, _psi = state.euler_rad
        p, q, r = state.omega_body_radps
        v, alpha, beta = state.tas_mps, state.alpha_rad, state.beta_rad
        u_air, w_air = x[3], x[5]
        fx, fy, fz = out[0], out[1], out[2]
        # sideslip: r for β̇ = −ω_β β
        r_cmd = (
            fy / self._mass + g * math.cos(theta) * math.sin(phi) + p * w_air + bw.sideslip_radps * v * beta
        )
        r_cmd /= max(u_air, 1.0)
        # bank
        self._bank.update(self._targets["bank_rad"])
        phi_dot = self._bank.x_dot + bw.attitude_radps * (self._bank.x - phi)
        p_ff = self._bank.x_ddot
        q_ff = 0.0
        if path == "attitude":
            self._pitch.update(self._targets["pitch_rad"])
            theta_dot = self._pitch.x_dot + bw.attitude_radps * (self._pitch.x - theta)
            q_cmd = (theta_dot + r_cmd * math.sin(phi)) / math.cos(phi)
            q_ff = self._pitch.x_ddot * math.cos(phi)
        else:
            gamma = _flight_path(state)
            self._path.update(self._targets["flight_path_rad"])
            gamma_dot = self._path.x_dot + bw.flight_path_radps * (self._path.x - gamma)
            lift = fx * math.sin(alpha) - fz * math.cos(alpha)
            needed = self._mass * (v * gamma_dot + g * math.cos(gamma)) / math.cos(phi)
            alpha_des = alpha + (needed - lift) / self._lift_slope
            alpha_des = clamp(alpha_des, -0.2, 0.8 * min(self.model.alpha_stall_rad, 0.4))
            q_wind = (lift - self._mass * g * math.cos(gamma) * math.cos(phi)) / (self._mass * v)
            # the α rate the references need: d/dt of m (V γ̇ + g cos γ)/cos φ over L_α
            bank, bank_rate = self._bank.x, self._bank.x_dot
            lift_rate = self._mass * (
                v * self._path.x_ddot / math.cos(bank)
                + (v * gamma_dot + g * math.cos(gamma)) * math.sin(bank) * bank_rate / math.cos(bank) ** 2
            )
            alpha_dot_ff = lift_rate / self._lift_slope
            q_cmd = q_wind + bw.alpha_radps * (alpha_des - alpha) + alpha_dot_ff
        p_cmd = phi_dot - (q_cmd * math.sin(phi) + r_cmd * math.cos(phi)) * math.tan(theta)
        # ω̇ now, from the (scaled) model's moments at the surfaces' present positions (plain floats)
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self._inertia
        hx, hy, hz = i00 * p + i01 * q + i02 * r, i10 * p + i11 * q + i12 * r, i20 * p + i21 * q + i22 * r
        offset = [a - b for a, b in zip(self._surfaces, self._trim_surfaces, strict=True)]
        torque = [
            out[3 + i] + sum(e * d for e, d in zip(self._bias[i], offset, strict=True)) - gyro
            for i, gyro in enumerate((q * hz - r * hy, r * hx - p * hz, p * hy - q * hx))
        ]
        errors = (p_cmd - p, q_cmd - q, r_cmd - r)
        if not self._saturated:
            self._rate_integral = [
                i + self.dt_s * e for i, e in zip(self._rate_integral, errors, strict=True)
            ]
        ki = bw.rate_integral_per_s2
        integral = self._rate_integral
        wanted = (
            bw.rate_radps * errors[0] + ki * integral[0] + p_ff,
            bw.rate_radps * errors[1] + ki * integral[1] + q_ff,
            bw.rate_radps * errors[2] + ki * integral[2],
        )
        accel = [
            w - sum(j * t for j, t in zip(row, torque, strict=True))
            for w, row in zip(wanted, self._inertia_inv, strict=True)
        ]
        return self._allocate(accel)

    def _allocate(self, accel: list[float]) -> tuple[float, float, float]:
        """Surfaces giving the angular-acceleration change ``accel`` (rad/s²) from where they are, within
        their limits: a surface that would pass its stop is held there, the others re-solve."""
        assert self._b_inv is not None
        limits = self._limits
        d = [
            s + sum(k * a for k, a in zip(row, accel, strict=True))
            for s, row in zip(self._surfaces, self._b_inv, strict=True)
        ]
        self._saturated = not all(abs(v) <= m for v, m in zip(d, limits, strict=True))
        if not self._saturated:
            return d[0], d[1], d[2]
        b = self._b_scaled
        delta = np.array(d)
        surfaces = np.array(self._surfaces)
        free = [0, 1, 2]
        for _ in range(3):
            over = [i for i in free if abs(delta[i]) > limits[i]]
            if not over:
                break
            for i in over:
                delta[i] = math.copysign(limits[i], delta[i])
                free.remove(i)
            if not free:
                break
            fixed = [i for i in range(3) if i not in free]
            rest = np.array(accel) - b[:, fixed] @ (delta[fixed] - surfaces[fixed])
            delta[free] = surfaces[free] + np.linalg.lstsq(b[:, free], rest, rcond=None)[0]
        return tuple(clamp(float(v), -m, m) for v, m in zip(delta, limits, strict=True))  # type: ignore[return-value]

    def _throttle_for(self, state: State, forces: tuple) -> float:
        gamma = _flight_path(state)
        alpha, beta = state.alpha_rad, state.beta_rad
        fx, fy, fz = forces[:3]
        along = (
            fx * math.cos(alpha) * math.cos(beta)
            + fy * math.sin(beta)
            + fz * math.sin(alpha) * math.cos(beta)
        )
        self._speed.update(self._targets["tas_mps"])
        needed = self._mass * (
            self.bw.airspeed_radps * (self._speed.y - state.tas_mps) + G0_MPS2 * math.sin(gamma)
        )
        present = self._engine / 100.0 if self._daveml else self._throttle
        if self._thrust_slope <= 0.0:
            return clamp(present, 0.0, 1.0)
        return clamp(present + (needed - along) / self._thrust_slope, 0.0, 1.0)

    # -- the law's model of the aircraft -----------------------------------------------------------

    def _start(self, state: State) -> None:
        if not self._tracking:  # built mid-flight and never stepped: the surfaces at rest on the controls
            c = state.controls
            self._surfaces = [c.elevator_rad, c.aileron_rad, c.rudder_rad]
            self._throttle = c.throttle
            self._engine = 100.0 * c.throttle
        self._b_inv = None
        self._tick = 0
        self._rate_integral = [0.0, 0.0, 0.0]
        self._saturated = False

    def _track(self, controls: Controls) -> None:
        """Advance the law's estimate of the surfaces (and engine) under the controls sent this tick."""
        self._tracking = True
        dt = self.dt_s
        commands = (controls.elevator_rad, controls.aileron_rad, controls.rudder_rad)
        if self._daveml:
            m = self.model
            for i, actuator in enumerate((m.elevator, m.aileron, m.rudder)):  # type: ignore[union-attr]
                self._surfaces[i] = _actuator_step(actuator, self._surfaces[i], commands[i], dt)
            self._engine += dt * power_rate(self._engine, 100.0 * controls.throttle)
        else:
            self._surfaces = [clamp(c, -m, m) for c, m in zip(commands, self._limits, strict=True)]
        self._throttle = controls.throttle

    def _airframe_state(self, state: State, alpha_shift: float = 0.0) -> tuple[float, ...]:
        """The airframe state the law works with: the air-relative velocity from the air data, the
        attitude and rates, and (DAVE-ML) the estimated surfaces and engine."""
        v, alpha, beta = state.tas_mps, state.alpha_rad + alpha_shift, state.beta_rad
        body = (
            v * math.cos(alpha) * math.cos(beta),
            v * math.sin(beta),
            v * math.sin(alpha) * math.cos(beta),
        )
        x = (*state.position_ned_m, *body, *state.q_body_to_ned, *state.omega_body_radps)
        if self._daveml:
            x = (*x, *self._surfaces, self._engine)
        return x

    def _with(self, x: tuple[float, ...], surfaces: list[float], throttle: float | None = None) -> tuple:
        """The model's forces at ``x`` with these surfaces and throttle (None: the present one; a
        DAVE-ML engine then at rest on the throttle given)."""
        if self._daveml:
            engine = x[16] if throttle is None else 100.0 * throttle
            x = (*x[:13], *surfaces, engine)
        return self._forces(x, *surfaces, self._throttle if throttle is None else throttle)

    def _linearise(self, x: tuple[float, ...]) -> None:
        """Control effectiveness ∂M/∂δ, its inverse in angular-acceleration units, the lift slope and
        the slope of the force along the path in throttle, by central differences at ``x``."""
        columns = []
        for i in range(3):
            plus, minus = list(self._surfaces), list(self._surfaces)
            plus[i] += _FD_RAD
            minus[i] -= _FD_RAD
            high, low = self._with(x, plus)[3:6], self._with(x, minus)[3:6]
            columns.append([(a - b) / (2.0 * _FD_RAD) for a, b in zip(high, low, strict=True)])
        self._effectiveness = np.array(columns).T
        self._bias = ((self.effectiveness_scale - 1.0) * self._effectiveness).tolist()
        self._b_scaled = np.array(self._inertia_inv) @ (self.effectiveness_scale * self._effectiveness)
        self._b_inv = np.linalg.inv(self._b_scaled).tolist()
        alpha = math.atan2(x[5], x[3])
        lifts = []
        for sign in (1.0, -1.0):
            xs = _rotate_alpha(x, sign * _FD_RAD)
            f = self._with(xs, self._surfaces)
            a = alpha + sign * _FD_RAD
            lifts.append(f[0] * math.sin(a) - f[2] * math.cos(a))
        self._lift_slope = max((lifts[0] - lifts[1]) / (2.0 * _FD_RAD), 1e-6)
        thrusts = []
        centre = clamp(self._throttle, 2.0 * _THROTTLE_STEP, 1.0 - 2.0 * _THROTTLE_STEP)
        for sign in (1.0, -1.0):
            f = self._with(x, self._surfaces, centre + sign * _THROTTLE_STEP)
            thrusts.append(f[0] * math.cos(alpha) + f[2] * math.sin(alpha))
        self._thrust_slope = (thrusts[0] - thrusts[1]) / (2.0 * _THROTTLE_STEP)


def _rotate_alpha(x: tuple[float, ...], shift: float) -> tuple[float, ...]:
    """``x`` with its body velocity turned by ``shift`` in α (same airspeed and β)."""
    u, w = x[3], x[5]
    c, s = math.cos(shift), math.sin(shift)
    return (*x[:3], u * c - w * s, x[4], u * s + w * c, *x[6:])


def _actuator_step(actuator: Any, position: float, command: float, dt_s: float) -> float:
    """A first-order (or instantaneous) actuator's position after ``dt_s`` on ``command``: exact for
    the lag, then the rate limit."""
    if actuator.order == 0:
        return actuator.clamp(command)
    if actuator.order != 1:
        raise ValueError("the NDI law tracks first-order actuators only")
    target = actuator.clamp(command)
    move = (target - position) * (1.0 - math.exp(-dt_s / actuator.time_constant_s))
    limit = actuator.rate_max_radps * dt_s
    return position + clamp(move, -limit, limit)


def _flight_path(state: State) -> float:
    """γ over the ground, rad (positive climbing)."""
    vn, ve, vd = state.v_ned_mps
    speed = math.sqrt(vn * vn + ve * ve + vd * vd)
    return math.asin(clamp(-vd / speed, -1.0, 1.0)) if speed > 0.0 else 0.0


def design_report(model: AircraftModel, trim_result: TrimResult, dt_s: float = 0.002) -> dict[str, Any]:
    """The NDI law's design for ``model`` at ``trim_result`` as a plain dict (SI): the loops'
    bandwidths (rad/s), the reference models, the control effectiveness ∂(ṗ, q̇, ṙ)/∂(δe, δa, δr)
    at the trim (rad/s² per rad), the lift slope (N/rad) and the path force's slope in throttle (N)."""
    law = NdiLaw(model, trim_result, dt_s)
    x = trim_result.state
    law._linearise(x)
    bw = law.bw
    return {
        "law": "ndi",
        "aircraft": model.key,
        "dt_s": dt_s,
        "bandwidths_radps": {k: getattr(bw, k) for k in bw.__dataclass_fields__ if k.endswith("_radps")},
        "reference_damping": bw.reference_damping,
        "jacobian_period_s": bw.jacobian_period_s,
        "effectiveness_radps2_per_rad": (np.array(law._inertia_inv) @ law._effectiveness).tolist(),
        "lift_slope_n_per_rad": law._lift_slope,
        "thrust_slope_n": law._thrust_slope,
        "limits": {
            "bank_rad": BANK_LIMIT_RAD,
            "pitch_rad": PITCH_LIMIT_RAD,
            "flight_path_rad": FLIGHT_PATH_LIMIT_RAD,
        },
    }


def make_law(
    model: AircraftModel, trim_result: TrimResult, dt_s: float, runway: Runway | None = None
) -> NdiLaw:
    """The ``LAWS`` factory: the NDI law for ``model`` (``trim_result``: the trim surfaces the law's
    model is built about), stepped every ``dt_s`` (s); the runway is not used."""
    return NdiLaw(model, trim_result, dt_s)
