"""Numerical linearisation of any library aircraft about a trim: ẋ = A x + B u, y = C x + D u.

The linear model comes from the same nonlinear functions the simulator flies
(``simulator.airframe.dynamics``), by central differences, so analysis and simulation agree.

States (perturbations about the trim, SI), in one of two axis sets:

* ``"body"``:      u, v, w (m/s), p, q, r (rad/s), φ, θ, ψ (rad), h (m)
* ``"stability"``: V (m/s), α, β (rad), p_s, q, r_s (rad/s, stability axes: body axes turned by the
  trim α about y), φ, θ, ψ (rad), h (m)

followed by the model's own states (a DAVE-ML aircraft's actuator positions, rad, and engine power
state, %). Euler angles replace the quaternion (three states, no constraint); position north/east is
left out (nothing depends on it). Inputs: elevator, aileron, rudder (rad), throttle (0..1). Outputs:
V, α, β, p, q, r (body), φ, θ, ψ, h, γ (rad), ḣ (m/s), n_z (g, positive up: −body-z specific force/g),
n_y (g, body y specific force/g).

Step sizes, per variable: h_j = ε^(1/3) · scale_j with ε the double-precision epsilon (the optimum for
central differences when truncation O(h²) and round-off O(ε/h) balance), and scale_j the size of the
variable: the trim airspeed for velocities, 1 rad for angles, 1 rad/s for rates, 1000 m for height,
100 % for the engine power state, 1 rad for surfaces and 1 for throttle.

:meth:`LinearModel.subset` gives the decoupled longitudinal (u, w, q, θ or V, α, q, θ) and
lateral-directional (v, p, r, φ or β, p_s, r_s, φ) sets (:meth:`LinearModel.longitudinal`,
:meth:`LinearModel.lateral`), each with the model's own states of that channel. Dimensional stability
derivatives in stability axes: :func:`stability_derivatives`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal

from simulator.aircraft import AircraftModel, FixedWingModel
from simulator.airframe import dynamics
from simulator.gear import n_tyre_states
from simulator.rigid_body import G0_MPS2, State, euler_to_quat, quat_to_euler
from simulator.trim import TrimResult

_STEP = float(np.finfo(float).eps) ** (1.0 / 3.0)
_TF_ZERO = 1e-9
"""Numerator coefficients below this fraction of the largest are round-off of ss2tf, set to zero."""

BODY_STATES = (("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s"),
               ("phi", "rad"), ("theta", "rad"), ("psi", "rad"), ("h", "m"))  # fmt: skip
STABILITY_STATES = (("V", "m/s"), ("alpha", "rad"), ("beta", "rad"), ("p_s", "rad/s"),
                    ("q", "rad/s"), ("r_s", "rad/s"), ("phi", "rad"), ("theta", "rad"), ("psi", "rad"),
                    ("h", "m"))  # fmt: skip
INPUTS = (("elevator", "rad"), ("aileron", "rad"), ("rudder", "rad"), ("throttle", "1"))
OUTPUTS = (("V", "m/s"), ("alpha", "rad"), ("beta", "rad"), ("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s"),
           ("phi", "rad"), ("theta", "rad"), ("psi", "rad"), ("h", "m"), ("gamma", "rad"), ("h_dot", "m/s"),
           ("n_z", "g"), ("n_y", "g"))  # fmt: skip
LONGITUDINAL = {"body": ("u", "w", "q", "theta"), "stability": ("V", "alpha", "q", "theta")}
LATERAL = {"body": ("v", "p", "r", "phi"), "stability": ("beta", "p_s", "r_s", "phi")}


def model_states(model: AircraftModel) -> tuple[tuple[str, str, str], ...]:
    """(name, unit, channel 'lon'/'lat') of the model's own states, after the 13 rigid-body ones (the
    tyre deflections are not states of the linear model, see :class:`Coordinates`)."""
    if isinstance(model, FixedWingModel):
        return ()
    names = []
    for surface, channel in (("elevator", "lon"), ("aileron", "lat"), ("rudder", "lat")):
        order = getattr(model, surface).order
        names += [(f"{surface}_position", "rad", channel), (f"{surface}_rate", "rad/s", channel)][:order]
    names.append(("engine_power", "%", "lon"))
    own = dynamics(model).n_states - 13 - n_tyre_states(model.gear)
    if len(names) != own:
        raise ValueError(f"aircraft {model.key}: cannot name its {own} own states")
    return tuple(names)


@dataclass(frozen=True)
class LinearModel:
    """ẋ = A x + B u, y = C x + D u about an operating point (x0, u0, y0); names and units label rows."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    states: tuple[str, ...]
    state_units: tuple[str, ...]
    inputs: tuple[str, ...]
    input_units: tuple[str, ...]
    outputs: tuple[str, ...]
    output_units: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    axes: str
    state_channels: tuple[str, ...]
    """'lon', 'lat' or '' (ψ, h) for each state: which decoupled set it belongs to."""

    def subset(self, states: Sequence[str], inputs: Sequence[str] | None = None) -> LinearModel:
        """The model restricted to ``states`` (and ``inputs``; all by default), all outputs kept."""
        i = [self._index(self.states, s, "state") for s in states]
        j = [self._index(self.inputs, s, "input") for s in (inputs if inputs is not None else self.inputs)]
        return LinearModel(
            self.a[np.ix_(i, i)], self.b[np.ix_(i, j)], self.c[:, i], self.d[:, j],
            tuple(self.states[k] for k in i), tuple(self.state_units[k] for k in i),
            tuple(self.inputs[k] for k in j), tuple(self.input_units[k] for k in j),
            self.outputs, self.output_units, self.x0[i], self.u0[j], self.y0, self.axes,
            tuple(self.state_channels[k] for k in i),
        )  # fmt: skip

    def longitudinal(self) -> LinearModel:
        """Decoupled longitudinal set (+ the model's own longitudinal states), elevator and throttle."""
        own = [s for s, ch in zip(self.states[10:], self.state_channels[10:], strict=True) if ch == "lon"]
        return self.subset([*LONGITUDINAL[self.axes], *own], ["elevator", "throttle"])

    def lateral(self) -> LinearModel:
        """Decoupled lateral-directional set (+ the model's own lateral states), aileron and rudder."""
        own = [s for s, ch in zip(self.states[10:], self.state_channels[10:], strict=True) if ch == "lat"]
        return self.subset([*LATERAL[self.axes], *own], ["aileron", "rudder"])

    def transfer_function(self, output: str, input_: str) -> signal.TransferFunction:
        """Transfer function output/input (scipy) of this (sub)model, in the units of both."""
        i = self._index(self.outputs, output, "output")
        j = self._index(self.inputs, input_, "input")
        num, den = signal.ss2tf(self.a, self.b[:, [j]], self.c[[i], :], self.d[[i]][:, [j]])
        num = np.atleast_1d(np.squeeze(num))
        num = np.trim_zeros(np.where(np.abs(num) < _TF_ZERO * np.max(np.abs(num)), 0.0, num), "f")
        return signal.TransferFunction(num if num.size else np.zeros(1), den)

    def frequency_response(
        self, output: str, input_: str, omega_radps: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(gain in output-unit per input-unit, phase rad) of output/input at ``omega_radps``."""
        _, h = signal.freqresp(self.transfer_function(output, input_), omega_radps)
        return np.abs(h), np.unwrap(np.angle(h))

    @staticmethod
    def _index(names: tuple[str, ...], name: str, kind: str) -> int:
        if name not in names:
            raise ValueError(f"no {kind} named {name!r}; the {kind}s are {', '.join(names)}")
        return names.index(name)


class Coordinates:
    """Maps between the linearisation coordinates z (states of :func:`linearise`, ``axes``) and the
    airframe's state tuple, about ``trim`` (whose α fixes the stability axes).

    The tyre deflections (:mod:`simulator.gear`, the state's last values) are held at the trim's: in
    the air no wheel touches, so the rigid body does not depend on them (they only relax, a decoupled
    10 1/s root that would crowd the modes and an explicit integrator's stability limit). On the
    ground a linear model then has the tyres' damping but not their springs (the deflections frozen):
    for the aircraft's motions on its tyres take the Jacobian of the full rates instead."""

    def __init__(self, model: AircraftModel, trim: TrimResult, axes: str) -> None:
        if axes not in ("body", "stability"):
            raise ValueError(f"axes must be 'body' or 'stability', not {axes!r}")
        self.axes = axes
        self.model = model
        self.dyn = dynamics(model)
        self.alpha0 = trim.alpha_rad
        self.inv_mg = 1.0 / (model.mass_kg * G0_MPS2)
        tyres = n_tyre_states(model.gear)
        self.tyres = tuple(trim.state[len(trim.state) - tyres :])
        self.own_end = len(trim.state) - tyres

    def to_state(self, z: np.ndarray) -> State:
        if self.axes == "body":
            u, v, w = z[0], z[1], z[2]
            p, r = z[3], z[5]
        else:
            vt, alpha, beta = z[0], z[1], z[2]
            u, v, w = (
                vt * math.cos(alpha) * math.cos(beta),
                vt * math.sin(beta),
                vt * math.sin(alpha) * math.cos(beta),
            )
            ca, sa = math.cos(self.alpha0), math.sin(self.alpha0)
            p, r = z[3] * ca - z[5] * sa, z[3] * sa + z[5] * ca
        quat = euler_to_quat(z[6], z[7], z[8])
        return (0.0, 0.0, -z[9], u, v, w, *quat, p, z[4], r, *(float(e) for e in z[10:]), *self.tyres)

    def from_state(self, x: State) -> np.ndarray:
        """z of a state tuple (the inverse of :meth:`to_state`, north/east dropped)."""
        phi, theta, psi = quat_to_euler((x[6], x[7], x[8], x[9]))
        u, v, w, p, q, r = x[3], x[4], x[5], x[10], x[11], x[12]
        if self.axes == "body":
            head = [u, v, w, p, q, r]
        else:
            vt = math.sqrt(u * u + v * v + w * w)
            ca, sa = math.cos(self.alpha0), math.sin(self.alpha0)
            head = [vt, math.atan2(w, u), math.asin(v / vt), p * ca + r * sa, q, -p * sa + r * ca]
        return np.array([*head, phi, theta, psi, -x[2], *x[13 : self.own_end]])

    def rates(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        x = self.to_state(z)
        d = self.dyn.rates(x, *(float(c) for c in u))
        phi, theta = z[6], z[7]
        p, q, r = x[10], x[11], x[12]
        s = q * math.sin(phi) + r * math.cos(phi)
        euler = (p + s * math.tan(theta), q * math.cos(phi) - r * math.sin(phi), s / math.cos(theta))
        if self.axes == "body":
            head = [d[3], d[4], d[5], d[10], d[11], d[12]]
        else:
            uu, vv, ww = x[3], x[4], x[5]
            vt = math.sqrt(uu * uu + vv * vv + ww * ww)
            vt_dot = (uu * d[3] + vv * d[4] + ww * d[5]) / vt
            alpha_dot = (uu * d[5] - ww * d[3]) / (uu * uu + ww * ww)
            beta_dot = (d[4] * vt - vv * vt_dot) / (vt * math.sqrt(vt * vt - vv * vv))
            ca, sa = math.cos(self.alpha0), math.sin(self.alpha0)
            head = [vt_dot, alpha_dot, beta_dot, d[10] * ca + d[12] * sa, d[11], -d[10] * sa + d[12] * ca]
        return np.array([*head, *euler, -d[2], *d[13 : self.own_end]])

    def outputs(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        x = self.to_state(z)
        controls = tuple(float(c) for c in u)
        _fx, fy, fz, _mx, _my, _mz, alpha, beta, vt, _qbar, _a = self.dyn.forces(x, *controls)
        h_dot = -self.dyn.rates(x, *controls)[2]
        gamma = math.asin(max(-1.0, min(1.0, h_dot / vt)))
        phi, theta, psi = z[6], z[7], z[8]
        return np.array([vt, alpha, beta, x[10], x[11], x[12], phi, theta, psi, z[9], gamma, h_dot,
                         -fz * self.inv_mg, fy * self.inv_mg])  # fmt: skip


def _state_scales(model: AircraftModel, trim: TrimResult, names: list[tuple[str, str, str]]) -> np.ndarray:
    tas = math.sqrt(sum(c * c for c in trim.state[3:6]))
    by_unit = {"m/s": tas, "rad": 1.0, "rad/s": 1.0, "m": 1000.0, "%": 100.0}
    return np.array([by_unit[unit] for _, unit, _ in names])


def _jacobians(f, z0: np.ndarray, u0: np.ndarray, hz: np.ndarray, hu: np.ndarray) -> tuple:
    cols_z = []
    for j in range(len(z0)):
        e = np.zeros_like(z0)
        e[j] = hz[j]
        cols_z.append((f(z0 + e, u0) - f(z0 - e, u0)) / (2.0 * hz[j]))
    cols_u = []
    for j in range(len(u0)):
        e = np.zeros_like(u0)
        e[j] = hu[j]
        cols_u.append((f(z0, u0 + e) - f(z0, u0 - e)) / (2.0 * hu[j]))
    return np.column_stack(cols_z), np.column_stack(cols_u)


def linearise(model: AircraftModel, trim: TrimResult, axes: str = "body") -> LinearModel:
    """The full linear model (rigid body + the model's own states) of ``model`` about ``trim``.

    ``axes`` is ``"body"`` or ``"stability"`` (see the module docstring for the states of each).
    """
    coords = Coordinates(model, trim, axes)
    head = BODY_STATES if axes == "body" else STABILITY_STATES
    own = model_states(model)
    channels = ("lon", "lat", "lon", "lat", "lon", "lat", "lat", "lon", "", "")
    if axes == "stability":
        channels = ("lon", "lon", "lat", "lat", "lon", "lat", "lat", "lon", "", "")
    names = [(n, unit, ch) for (n, unit), ch in zip(head, channels, strict=True)] + list(own)
    z0 = coords.from_state(trim.state)
    c = trim.controls
    u0 = np.array([c.elevator_rad, c.aileron_rad, c.rudder_rad, c.throttle])
    hz = _STEP * _state_scales(model, trim, names)
    hu = _STEP * np.ones(4)
    a, b = _jacobians(coords.rates, z0, u0, hz, hu)
    c_mat, d = _jacobians(coords.outputs, z0, u0, hz, hu)
    return LinearModel(
        a, b, c_mat, d,
        tuple(n for n, _, _ in names), tuple(unit for _, unit, _ in names),
        tuple(n for n, _ in INPUTS), tuple(unit for _, unit in INPUTS),
        tuple(n for n, _ in OUTPUTS), tuple(unit for _, unit in OUTPUTS),
        z0, u0, coords.outputs(z0, u0), axes, tuple(ch for _, _, ch in names),
    )  # fmt: skip


# ------------------------------------------------------------------------------------------------
# Stability derivatives
# ------------------------------------------------------------------------------------------------

_VARIABLES = (("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s"),
              ("de", "rad"), ("da", "rad"), ("dr", "rad"), ("dt", "1"))  # fmt: skip


@dataclass(frozen=True)
class Derivative:
    """One stability derivative: dimensional value and unit, nondimensional name and value."""

    name: str
    value: float
    unit: str
    nd_name: str
    nd_value: float


def stability_derivatives(model: AircraftModel, trim: TrimResult) -> dict[str, Derivative]:
    """Dimensional stability derivatives in stability axes at ``trim`` (Nelson's and Etkin's forms).

    X, Y, Z are the aero + thrust force per unit mass (m/s²) and L, M, N the moments over the
    stability-axis moments of inertia Ix, Iy, Iz (rad/s²), differentiated (central differences) with
    respect to u, v, w (m/s), p, q, r (rad/s), δe, δa, δr (rad) and throttle δt: ``Xu``, ``Zw``, ``Mq``,
    ``Lp``, ``Nr``, ``Mde``, ... (the unprimed derivatives: no Ixz coupling). ``Mwdot`` is the α̇ term
    (derivative models only; the DAVE-ML aircraft have none). Nondimensional forms: velocity
    derivatives × m V/(q̄ S) or × I V/(q̄ S ℓ) (w → α, v → β: ``Cz_alpha``, ``Cl_beta``), rate derivatives
    × 2 m V/(q̄ S ℓ) or × 2 I V/(q̄ S ℓ²) (``Cm_qhat``), control derivatives × m/(q̄ S) or × I/(q̄ S ℓ)
    (``Cm_de``), with ℓ = c̄ for pitch and b for roll and yaw (b also for Y in p, r). For a model whose
    surfaces and engine are states (DAVE-ML), the control derivatives are with respect to the surface
    positions and to the throttle through the engine power state at rest (100 % per unit throttle).
    """
    forces = dynamics(model).forces
    ca, sa = math.cos(trim.alpha_rad), math.sin(trim.alpha_rad)
    rot = np.array([[ca, 0.0, -sa], [0.0, 1.0, 0.0], [sa, 0.0, ca]])  # stability → body
    vs0 = rot.T @ np.array(trim.state[3:6])
    ws0 = rot.T @ np.array(trim.state[10:13])
    c = trim.controls
    u0 = np.array([c.elevator_rad, c.aileron_rad, c.rudder_rad, c.throttle])
    inertia = rot.T @ np.array(model.mass_properties.inertia_kgm2) @ rot
    scale = np.array([1.0 / model.mass_kg] * 3 + [1.0 / inertia[k, k] for k in range(3)])

    own = [name for name, _, _ in model_states(model)]
    # where a surface or the engine is a state of the model, its command acts through that state
    # (the engine power state at rest is 100 % x throttle, see DaveMLAircraft.equilibrium_extra)
    gains = (("elevator_position", 1.0), ("aileron_position", 1.0), ("rudder_position", 1.0),
             ("engine_power", 100.0))  # fmt: skip
    through_state = [(k, 13 + own.index(name), gain) for k, (name, gain) in enumerate(gains) if name in own]

    def f(z: np.ndarray, controls: np.ndarray) -> np.ndarray:
        x = list(trim.state)
        x[3:6] = rot @ z[0:3]
        x[10:13] = rot @ z[3:6]
        for k, index, gain in through_state:
            x[index] = gain * float(controls[k])
        out = forces(tuple(x), *(float(v) for v in controls))
        fs = rot.T @ np.array(out[0:3])
        ms = rot.T @ np.array(out[3:6])
        return np.concatenate([fs, ms]) * scale

    z0 = np.concatenate([vs0, ws0])
    tas = float(np.linalg.norm(vs0))
    hz = _STEP * np.array([tas] * 3 + [1.0] * 3)
    jz, ju = _jacobians(f, z0, u0, hz, _STEP * np.ones(4))
    jac = np.hstack([jz, ju])
    air = forces(trim.state, *(float(v) for v in u0))
    qs = air[9] * model.wing_area_m2
    span, chord = _span_chord(model)
    lengths = {"X": chord, "Y": span, "Z": chord, "L": span, "M": chord, "N": span}
    refs = {"X": model.mass_kg, "Y": model.mass_kg, "Z": model.mass_kg,
            "L": inertia[0, 0], "M": inertia[1, 1], "N": inertia[2, 2]}  # fmt: skip
    nd_var = {"u": "u", "v": "beta", "w": "alpha", "p": "phat", "q": "qhat", "r": "rhat",
              "de": "de", "da": "da", "dr": "dr", "dt": "dt"}  # fmt: skip
    result = {}
    for i, axis in enumerate("XYZLMN"):
        moment = axis in "LMN"
        ell = lengths[axis]
        for j, (var, var_unit) in enumerate(_VARIABLES):
            value = float(jac[i, j])
            base = refs[axis] / (qs * (ell if moment else 1.0))
            if var_unit == "m/s":
                nd = value * base * tas
                unit = "rad/(m·s)" if moment else "1/s"
            elif var_unit == "rad/s":
                rate_len = chord if var == "q" else span
                nd = value * base * 2.0 * tas / rate_len
                unit = "1/s" if moment else "m/(s·rad)"
            else:
                nd = value * base
                unit = ("1/s²" if moment else "m/s²") + ("/rad" if var_unit == "rad" else "")
            name = f"{axis}{var}"
            result[name] = Derivative(name, value, unit, f"C{axis.lower()}_{nd_var[var]}", nd)
    if isinstance(model, FixedWingModel):
        mwdot = air[9] * model.wing_area_m2 * chord * model.cm_alphadothat_nd * chord / (2.0 * tas * tas)
        mwdot /= inertia[1, 1]
        result["Mwdot"] = Derivative("Mwdot", mwdot, "rad/m", "Cm_alphadothat", model.cm_alphadothat_nd)
    return result


def _span_chord(model: AircraftModel) -> tuple[float, float]:
    if isinstance(model, FixedWingModel):
        return model.span_m, model.chord_m
    _s, span, chord = model._geometry  # type: ignore[attr-defined]
    return span, chord
