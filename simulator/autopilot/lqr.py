"""Full-state LQR stability augmentation, designed from each aircraft's own linearisation.

**Design.** At a trim, the stability-axis linear model (:func:`simulator.linearise.linearise`) is cut
into its decoupled sets; each design (:data:`DESIGNS`) takes the rigid-body states it feeds back,
its inputs and the states it integrates (integral action for command tracking: the augmented state
ξ̇ = y − y_ref), and solves the continuous algebraic Riccati equation (``scipy.linalg.
solve_continuous_are``) for u = −K [x; ξ] with Bryson's-rule weights (:class:`BrysonWeights`):
Q = diag(1/x_max²), R = diag(1/u_max²). A DAVE-ML aircraft's actuator and engine states are left out
of the design (the law measures only what the State message carries) and put back to check what
they cost (see margins below).

**Gain schedule.** The designs are repeated at trims of the same altitude and the speeds
:data:`SCHEDULE_SPEED_FACTORS` × the trim airspeed (q̄ from 0.64 to 1.56 × the trim's); the law
interpolates every gain linearly in q̄ between them (held at the ends).

**Margins** (:func:`input_margins`), loop broken at each input in turn with the other inputs' loops
closed: the gain reduction and increase (dB) that keep the closed loop stable (exact, from the
eigenvalues) and the phase margin at the gain crossover. The continuous design has LQR's guarantee
(gain −6 dB … ∞, phase ≥ 60° for a diagonal R); the *implemented* loop adds what the aircraft has
and the design left out — the zero-order hold of the law's step ``dt_s`` and the model's actuator and
engine lags — and is evaluated discretely on the unit circle.

**The law** (:class:`LqrLaw`, name ``"lqr"``) flies one of three modes, each both axes:

* ``lqr_sas``: full-state regulator about the condition at engagement; the pilot's inputs add to it.
* ``pitch_rate_command``: q follows ``pitch_rate_radps`` plus the stick (full aft = +0.2 rad/s), with
  integral action on q (released stick: attitude held); the lateral axis as in ``lqr_sas``.
* ``attitude_hold``: pitch ``pitch_rad``, bank ``bank_rad`` (coordinated: β → 0) and airspeed
  ``tas_mps``, with integral action on θ, V, φ and β.

References start at the state at engagement and move to their targets through first-order filters
(:data:`REFERENCE_TIME_CONSTANTS_S`), so engagement is bumpless; at a bank the rate references are
those of the coordinated turn, and α's follows the schedule's trim α as q̄ changes. Integrators stop
while a surface or the throttle is at its limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from simulator.aircraft import AircraftModel
from simulator.autopilot.elements import FirstOrderLowPass, clamp
from simulator.autopilot.law import AutopilotError
from simulator.autopilot.modeset import ModeSet, ModeSpec
from simulator.linearise import LinearModel, linearise
from simulator.messages import AutopilotRequest, Controls, State
from simulator.modes import modes
from simulator.rigid_body import G0_MPS2
from simulator.runway import Runway
from simulator.trim import FlightCondition, TrimError, TrimResult, trim

SCHEDULE_SPEED_FACTORS = (0.8, 1.0, 1.25)
"""Design speeds of the gain schedule, × the trim's true airspeed (same altitude)."""

REFERENCE_TIME_CONSTANTS_S = {"attitude": 1.0, "rate": 0.3, "airspeed": 5.0, "air": 1.0}
"""Reference prefilters (s): θ and φ; p, q, r; V; α and β (from their engagement values)."""

PITCH_RATE_STICK_RADPS = 0.2
"""Pitch rate commanded by full aft stick in ``pitch_rate_command``, rad/s."""

_GAIN_LIMIT = 1e3
"""Gain multiplier (±60 dB) beyond which a loop counts as stable for any gain change."""


@dataclass(frozen=True)
class BrysonWeights:
    """Bryson's rule: the largest acceptable excursion of each state and input (SI).

    Q = diag(1/x_max²), R = diag(1/u_max²). Integrated states ξ (of a tracked y) weigh
    1/(y_max · ``integral_time_s``)²: an error of y_max held for that long counts as much as y_max;
    the integral of q is an attitude and weighs 1/``attitude_rad``² (see :meth:`integral_max`).
    """

    airspeed_fraction: float = 0.05
    """V: this fraction of the design point's true airspeed."""
    alpha_rad: float = math.radians(2.0)
    beta_rad: float = math.radians(2.0)
    rate_radps: float = math.radians(20.0)
    """p, q, r."""
    attitude_rad: float = math.radians(5.0)
    """θ, φ."""
    surface_fraction: float = 0.25
    """Elevator, aileron, rudder: this fraction of the surface's limit."""
    throttle: float = 0.2
    integral_time_s: float = 3.0

    def state_max(self, name: str, tas_mps: float) -> float:
        """x_max of state ``name`` at a design point of airspeed ``tas_mps`` (m/s)."""
        by_name = {"V": self.airspeed_fraction * tas_mps, "alpha": self.alpha_rad, "beta": self.beta_rad,
                   "p_s": self.rate_radps, "q": self.rate_radps, "r_s": self.rate_radps,
                   "theta": self.attitude_rad, "phi": self.attitude_rad}  # fmt: skip
        if name not in by_name:
            raise ValueError(f"no Bryson weight for state {name!r}; weighted: {', '.join(by_name)}")
        return by_name[name]

    def integral_max(self, name: str, tas_mps: float) -> float:
        """ξ_max of the integral of state ``name``'s error: the attitude excursion for q (∫q is θ),
        else x_max × ``integral_time_s``."""
        if name == "q":
            return self.attitude_rad
        return self.state_max(name, tas_mps) * self.integral_time_s

    def input_max(self, name: str, model: AircraftModel) -> float:
        """u_max of input ``name`` (rad for surfaces, 0..1 for throttle)."""
        if name == "throttle":
            return self.throttle
        limits = {"elevator": model.elevator_max_rad, "aileron": model.aileron_max_rad,
                  "rudder": model.rudder_max_rad}  # fmt: skip
        if name not in limits:
            raise ValueError(f"no input {name!r}; the inputs are throttle, {', '.join(limits)}")
        return self.surface_fraction * limits[name]


DEFAULT_WEIGHTS = BrysonWeights()


@dataclass(frozen=True)
class DesignSpec:
    """Which states a design feeds back, which inputs it drives, which states it integrates."""

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    integrals: tuple[str, ...] = ()


DESIGNS: dict[str, DesignSpec] = {
    "lon_sas": DesignSpec(("V", "alpha", "q", "theta"), ("elevator", "throttle")),
    "lat_sas": DesignSpec(("beta", "p_s", "r_s", "phi"), ("aileron", "rudder")),
    "lon_prc": DesignSpec(("alpha", "q"), ("elevator",), ("q",)),
    "lon_att": DesignSpec(("V", "alpha", "q", "theta"), ("elevator", "throttle"), ("theta", "V")),
    "lat_att": DesignSpec(("beta", "p_s", "r_s", "phi"), ("aileron", "rudder"), ("phi", "beta")),
}
"""The designs at each schedule point (stability-axis states)."""


@dataclass(frozen=True)
class LoopMargin:
    """Stability margins of the loop broken at one input (others closed)."""

    input: str
    gain_reduction_db: float
    """How far the loop gain may drop before instability, dB (inf: to zero). 60 dB means "60 dB or
    more", where the loop opened completely is unstable (or neutral, through an integrator)."""
    gain_increase_db: float
    """How far it may rise, dB (inf: beyond ±60 dB)."""
    phase_deg: float
    """Phase margin at the gain crossover, deg (the smallest over crossovers; inf: no crossover)."""
    crossover_radps: float | None

    @property
    def gain_db(self) -> float:
        """The smaller of the two gain margins, dB."""
        return min(self.gain_reduction_db, self.gain_increase_db)


@dataclass(frozen=True)
class Design:
    """One LQR design at one trim: u = −K [x − x_ref; ξ] (SI; stability axes)."""

    name: str
    spec: DesignSpec
    gain: np.ndarray
    """K, inputs × (states + integrals)."""
    a: np.ndarray
    """The design model's A (integrators appended)."""
    b: np.ndarray
    q: np.ndarray
    r: np.ndarray
    margins: tuple[LoopMargin, ...]
    """The continuous design's loop-at-input margins."""
    margins_implemented: tuple[LoopMargin, ...]
    """With the hold of the law's step and the model's actuator and engine states (discrete)."""
    open_loop: LinearModel = field(repr=False)
    """The rigid-body set the design started from (no integrators)."""
    feedforward: np.ndarray
    """W = [K, −F] the law applies as Δu = −W [x − x_ref; ξ; Δy]: F = K_x N_x + N_u maps a change Δy of
    the integrated outputs' references to the inputs of the new steady state (N_x, N_u solve
    A x + B u = 0 with y = Δy), N_x counted for the states with no reference of their own (α);
    W = K for a design without integrators."""

    @property
    def closed_loop_eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.a - self.b @ self.gain)


def _augment(lin: LinearModel, integrals: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    n, ni = len(lin.states), len(integrals)
    a = np.zeros((n + ni, n + ni))
    a[:n, :n] = lin.a
    for k, name in enumerate(integrals):
        a[n + k, lin.states.index(name)] = 1.0
    b = np.vstack([lin.b, np.zeros((ni, lin.b.shape[1]))])
    return a, b


def lqr_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """K = R⁻¹ Bᵀ P of the continuous algebraic Riccati equation (u = −K x)."""
    p = scipy.linalg.solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p)


def discrete_lqr_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, dt_s: float) -> np.ndarray:
    """The discrete LQR gain at step ``dt_s`` (s) of the zero-order-hold model, u_k = −K x_k, from
    ``scipy.linalg.solve_discrete_are`` with the continuous weights sampled as Q dt and R dt (the
    first-order discretisation of the cost). The law flies the continuous gain; this is to see what a
    design at the loop's step would change."""
    phi, gamma = _discrete(a, b, dt_s)
    qd, rd = q * dt_s, r * dt_s
    p = scipy.linalg.solve_discrete_are(phi, gamma, qd, rd)
    return np.linalg.solve(rd + gamma.T @ p @ gamma, gamma.T @ p @ phi)


def design(
    model: AircraftModel,
    lin: LinearModel,
    name: str,
    dt_s: float,
    weights: BrysonWeights = DEFAULT_WEIGHTS,
) -> Design:
    """The design ``name`` of :data:`DESIGNS` from the full stability-axis ``lin`` of ``model``, with
    its margins as designed and as implemented at step ``dt_s`` (s)."""
    if lin.axes != "stability":
        raise ValueError("the LQR designs need the stability-axis linear model (axes='stability')")
    if name not in DESIGNS:
        raise ValueError(f"no design {name!r}; the designs are {', '.join(DESIGNS)}")
    spec = DESIGNS[name]
    tas = float(lin.x0[lin.states.index("V")])
    # the model's own states of these inputs (actuators, engine): residualised for the design (at rest
    # on their commands; the law does not measure them), kept for the implemented loop
    extra = [s for u in spec.inputs for s in _OWN_STATES[u] if s in lin.states]
    plant = lin.subset([*spec.states, *extra], spec.inputs)
    n = len(spec.states)
    a_ro, a_oo = plant.a[:n, n:], plant.a[n:, n:]
    rigid = lin.subset(spec.states, spec.inputs)
    if extra:
        a_eff = plant.a[:n, :n] - a_ro @ np.linalg.solve(a_oo, plant.a[n:, :n])
        b_eff = plant.b[:n] - a_ro @ np.linalg.solve(a_oo, plant.b[n:])
        rigid = replace(rigid, a=a_eff, b=b_eff)
    a, b = _augment(rigid, spec.integrals)
    x_max = [weights.state_max(s, tas) for s in spec.states]
    x_max += [weights.integral_max(s, tas) for s in spec.integrals]
    q = np.diag(1.0 / np.square(x_max))
    r = np.diag([1.0 / weights.input_max(u, model) ** 2 for u in spec.inputs])
    k = lqr_gain(a, b, q, r)
    margins = input_margins(a, b, k, spec.inputs)
    a_full, b_full = _augment(plant, spec.integrals)
    k_full = np.hstack([k[:, :n], np.zeros((len(spec.inputs), len(extra))), k[:, n:]])
    implemented = input_margins(a_full, b_full, k_full, spec.inputs, dt_s)
    return Design(name, spec, k, a, b, q, r, margins, implemented, rigid, _runtime_gain(rigid, spec, k))


_OWN_STATES = {"elevator": ("elevator_position", "elevator_rate"),
               "aileron": ("aileron_position", "aileron_rate"),
               "rudder": ("rudder_position", "rudder_rate"), "throttle": ("engine_power",)}  # fmt: skip
"""The model's own states (:func:`simulator.linearise.model_states`) each input acts through."""


_OWN_REFERENCE = frozenset({"p_s", "q", "r_s", "beta"})
"""States whose reference the law sets itself (coordinated-turn rates, β = 0), not by N_x."""


def _runtime_gain(rigid: LinearModel, spec: DesignSpec, k: np.ndarray) -> np.ndarray:
    """W = [K, −F] (see :attr:`Design.feedforward`)."""
    if not spec.integrals:
        return k
    n = len(spec.states)
    free = [i for i, s in enumerate(spec.states) if s not in spec.integrals]
    fixed = [spec.states.index(y) for y in spec.integrals]
    # unknowns: the free states and the inputs; A_free x_free + B u = −A_fixed Δy
    lhs = np.hstack([rigid.a[:, free], rigid.b])
    solution = np.linalg.lstsq(lhs, -rigid.a[:, fixed], rcond=None)[0]
    nx = np.zeros((n, len(fixed)))
    nx[free] = solution[: len(free)]
    nu = solution[len(free) :]
    for i, state in enumerate(spec.states):
        if state in _OWN_REFERENCE or state in spec.integrals:
            nx[i] = 0.0
    f = k[:, :n] @ nx + nu
    return np.hstack([k, -f])


def _discrete(a: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation (Φ, Γ) of ẋ = A x + B u at step ``dt_s``."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a, b
    e = scipy.linalg.expm(block * dt_s)
    return e[:n, :n], e[:n, n:]


def input_margins(
    a: np.ndarray, b: np.ndarray, k: np.ndarray, inputs: tuple[str, ...], dt_s: float | None = None
) -> tuple[LoopMargin, ...]:
    """Loop-at-input margins of u = −K x on ẋ = A x + B u, continuous (``dt_s`` None) or with the
    control held over steps of ``dt_s`` (s; evaluated on the unit circle), each input's loop broken
    in turn with the others closed. See :class:`LoopMargin`."""
    if dt_s is not None:
        a, b = _discrete(a, b, dt_s)

    def stable(m: np.ndarray) -> bool:
        values = np.linalg.eigvals(m)
        return bool(np.all(np.abs(values) < 1.0)) if dt_s is not None else bool(np.all(values.real < 0.0))

    result = []
    for j, name in enumerate(inputs):
        others = a - sum((np.outer(b[:, i], k[i]) for i in range(len(inputs)) if i != j), np.zeros_like(a))
        bj, kj = b[:, j], k[j]

        def stable_at(
            g: float, others: np.ndarray = others, bj: np.ndarray = bj, kj: np.ndarray = kj
        ) -> bool:
            return stable(others - g * np.outer(bj, kj))

        low = _gain_limit(stable_at, down=True)
        high = _gain_limit(stable_at, down=False)
        phase, crossover = _phase_margin(others, bj, kj, dt_s)
        result.append(
            LoopMargin(
                name,
                math.inf if low == 0.0 else -20.0 * math.log10(low),
                math.inf if math.isinf(high) else 20.0 * math.log10(high),
                phase,
                crossover,
            )
        )
    return tuple(result)


def _gain_limit(stable_at: Callable[[float], bool], down: bool) -> float:
    """The gain multiplier nearest 1 (below it if ``down``) at which the loop goes unstable, walking
    out in 3 dB steps to ±60 dB and then bisecting (to 0.001 dB). Nothing found within ±60 dB: inf
    upwards; downwards 0.0 if the loop is stable opened completely, else the 60 dB bound itself."""
    if not stable_at(1.0):
        return 1.0
    step = -0.15 if down else 0.15
    end = -math.log10(_GAIN_LIMIT) if down else math.log10(_GAIN_LIMIT)
    good = 0.0
    while abs(good) < abs(end) - 1e-12:
        trial = good + step
        if not stable_at(10.0**trial):
            bad = trial
            for _ in range(12):
                mid = 0.5 * (good + bad)
                good, bad = (mid, bad) if stable_at(10.0**mid) else (good, mid)
            return 10.0**bad
        good = trial
    if not down:
        return math.inf
    return 0.0 if stable_at(0.0) else 1.0 / _GAIN_LIMIT


def _phase_margin(
    a_others: np.ndarray, bj: np.ndarray, kj: np.ndarray, dt_s: float | None
) -> tuple[float, float | None]:
    """Phase margin (deg) of L(s) = k (sI − A)⁻¹ b (or of z on the unit circle) and its crossover:
    |L| on a log grid from 1e-3 rad/s to 1e3 rad/s (or the Nyquist frequency), each crossing refined
    by bisection."""
    top = math.log10(math.pi / dt_s) if dt_s is not None else 3.0
    omega = np.logspace(-3.0, top, 600)
    eye = np.eye(len(bj))

    def points(w: np.ndarray) -> np.ndarray:
        return np.exp(1j * w * dt_s) if dt_s is not None else 1j * w

    values, vectors = np.linalg.eig(a_others)
    left, right = kj @ vectors, np.linalg.solve(vectors, bj)
    mags = np.abs((left * right / (points(omega)[:, None] - values[None, :])).sum(axis=1))

    def loop(w: float) -> complex:
        return complex(kj @ np.linalg.solve(complex(points(np.array(w))) * eye - a_others, bj))

    margin, crossover = math.inf, None
    for i in np.nonzero(np.diff(np.sign(mags - 1.0)))[0]:
        lo, hi = math.log10(omega[i]), math.log10(omega[i + 1])
        for _ in range(25):
            mid = 0.5 * (lo + hi)
            if (abs(loop(10.0**mid)) - 1.0) * (mags[i] - 1.0) > 0.0:
                lo = mid
            else:
                hi = mid
        w = 10.0 ** (0.5 * (lo + hi))
        pm = 180.0 - abs(math.degrees(np.angle(loop(w))))
        if pm < margin:
            margin, crossover = pm, w
    return margin, crossover


# ------------------------------------------------------------------------------------------------
# The gain schedule
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SchedulePoint:
    """The designs at one trim of the schedule."""

    trim: TrimResult
    tas_mps: float
    qbar_pa: float
    designs: dict[str, Design]


def design_schedule(
    model: AircraftModel,
    trim_result: TrimResult,
    dt_s: float,
    weights: BrysonWeights = DEFAULT_WEIGHTS,
    speed_factors: tuple[float, ...] = SCHEDULE_SPEED_FACTORS,
) -> list[SchedulePoint]:
    """Every design of :data:`DESIGNS` at trims of ``trim_result``'s altitude and the speeds
    ``speed_factors`` × its airspeed, in increasing q̄. A speed the aircraft cannot be trimmed at is
    left out; raises TrimError when none remains."""
    if not dt_s > 0.0:
        raise ValueError(f"the law's step dt_s must be positive, got {dt_s!r} s")
    altitude = -trim_result.state[2]
    tas0 = math.sqrt(sum(v * v for v in trim_result.state[3:6]))
    points = []
    refused = []
    for factor in speed_factors:
        try:
            point = trim_result if factor == 1.0 else trim(model, FlightCondition(altitude, tas0 * factor))
        except TrimError as error:
            refused.append(str(error))
            continue
        lin = linearise(model, point, "stability")
        qbar = 0.5 * float(lin.y0[lin.outputs.index("V")]) ** 2
        qbar *= _density(altitude)
        designs = {name: design(model, lin, name, dt_s, weights) for name in DESIGNS}
        points.append(SchedulePoint(point, tas0 * factor, qbar, designs))
    if not points:
        raise TrimError(f"no trim for the LQR gain schedule of {model.key}: {'; '.join(refused)}")
    return sorted(points, key=lambda p: p.qbar_pa)


def _density(altitude_m: float) -> float:
    from simulator.atmosphere import isa

    return isa(altitude_m).density_kgm3


def _mode_list(design_: Design) -> list[dict[str, Any]]:
    """Closed-loop eigenvalues with their figures; named by :func:`simulator.modes.modes` for a
    design without integrators (its states are the linear model's own)."""
    if not design_.spec.integrals:
        named = modes(replace(design_.open_loop, a=design_.a - design_.b @ design_.gain))
        return [_mode_dict(m.name, m.eigenvalue) for m in named]
    values = [v for v in design_.closed_loop_eigenvalues if v.imag >= 0.0]
    return [_mode_dict(None, complex(v)) for v in sorted(values, key=lambda v: -abs(v))]


def _mode_dict(name: str | None, value: complex) -> dict[str, Any]:
    wn = abs(value)
    return {"name": name, "eigenvalue": [value.real, value.imag], "natural_frequency_radps": wn,
            "damping_ratio": -value.real / wn if wn > 0.0 else 0.0}  # fmt: skip


def _margin_dict(m: LoopMargin) -> dict[str, Any]:
    """The margins as JSON-ready numbers: None where a margin is unbounded (no crossover, or a gain
    change of any size in that direction keeps the loop stable)."""

    def bounded(value: float | None) -> float | None:
        return None if value is None or math.isinf(value) else value

    return {"input": m.input, "gain_reduction_db": bounded(m.gain_reduction_db),
            "gain_increase_db": bounded(m.gain_increase_db), "phase_deg": bounded(m.phase_deg),
            "crossover_radps": m.crossover_radps}  # fmt: skip


def design_report(
    model: AircraftModel,
    trim_result: TrimResult,
    dt_s: float = 0.002,
    weights: BrysonWeights = DEFAULT_WEIGHTS,
) -> dict[str, Any]:
    """The LQR law's designs for ``model`` about ``trim_result`` as a plain dict (JSON-ready, SI):
    ``weights`` (Bryson's maxima), and per schedule point (``tas_mps``, ``qbar_pa``) per design its
    states, inputs, integrals, gain matrix K (rows: inputs; columns: states then integrals), the
    open- and closed-loop modes (name or None, eigenvalue [re, im] 1/s, ωn rad/s, ζ) and the margins
    of the loop at each input, as designed (continuous) and as implemented at ``dt_s`` (s) with the
    model's actuators and engine (gain reduction / increase dB, phase deg, crossover rad/s; None where
    unbounded; see :class:`LoopMargin` for the 60 dB cap), and how far the discrete LQR gain at
    ``dt_s`` (:func:`discrete_lqr_gain`) is from the continuous one (relative Frobenius norm)."""
    schedule = design_schedule(model, trim_result, dt_s, weights)
    points = []
    for point in schedule:
        designs = {}
        for name, d in point.designs.items():
            designs[name] = {
                "states": list(d.spec.states),
                "inputs": list(d.spec.inputs),
                "integrals": list(d.spec.integrals),
                "gain": d.gain.tolist(),
                "open_loop": [_mode_dict(m.name, m.eigenvalue) for m in modes(d.open_loop)],
                "closed_loop": _mode_list(d),
                "margins": [_margin_dict(m) for m in d.margins],
                "margins_implemented": [_margin_dict(m) for m in d.margins_implemented],
                "discrete_gain_relative_difference": float(
                    np.linalg.norm(discrete_lqr_gain(d.a, d.b, d.q, d.r, dt_s) - d.gain)
                    / np.linalg.norm(d.gain)
                ),
            }
        points.append({"tas_mps": point.tas_mps, "qbar_pa": point.qbar_pa, "designs": designs})
    return {
        "law": "lqr",
        "aircraft": model.key,
        "dt_s": dt_s,
        "weights": {k: getattr(weights, k) for k in weights.__dataclass_fields__},
        "schedule": points,
    }


# ------------------------------------------------------------------------------------------------
# The law
# ------------------------------------------------------------------------------------------------

_MODES = {
    "lqr_sas": ModeSpec(
        "full-state LQR regulator about the condition at engagement; pilot inputs add", {}, "lqr"
    ),
    "pitch_rate_command": ModeSpec(
        "pitch rate follows pitch_rate_radps plus the stick, attitude held when released; lateral regulator",
        {"pitch_rate_radps": (-0.35, 0.35)},
        "lqr",
    ),
    "attitude_hold": ModeSpec(
        "holds pitch_rad, bank_rad (coordinated, beta 0) and tas_mps, LQR with integral action",
        {"pitch_rad": (-0.35, 0.35), "bank_rad": (-1.05, 1.05), "tas_mps": (0.0, math.inf)},
        "lqr",
    ),
}
_AXES = {"lqr_sas": ("lon_sas", "lat_sas"), "pitch_rate_command": ("lon_prc", "lat_sas"),
         "attitude_hold": ("lon_att", "lat_att")}  # fmt: skip
_FROZEN = {"lqr_sas": (), "pitch_rate_command": ("elevator",),
           "attitude_hold": ("elevator", "throttle", "aileron", "rudder")}  # fmt: skip
"""Inputs whose base is the pilot's control at engagement (elsewhere: the pilot's control now)."""
_REF_KIND = {"V": "airspeed", "alpha": "air", "beta": "air", "p_s": "rate", "q": "rate", "r_s": "rate",
             "theta": "attitude", "phi": "attitude"}  # fmt: skip


class _Scheduled:
    """One design's gains over the schedule, interpolated linearly in q̄ (held at the ends); the
    interpolation is redone only when q̄ has moved by more than :data:`_RESCHEDULE` (relative)."""

    def __init__(self, schedule: list[SchedulePoint], name: str) -> None:
        self.qbar = [p.qbar_pa for p in schedule]
        self.gains = [p.designs[name].feedforward for p in schedule]
        self.alpha = [p.trim.alpha_rad for p in schedule]
        self.spec = DESIGNS[name]
        self._at = math.nan
        self._gain = self.gains[0]
        self._alpha = self.alpha[0]

    def gain(self, qbar: float) -> np.ndarray:
        """W (see :attr:`Design.feedforward`) at dynamic pressure ``qbar`` (Pa)."""
        self._update(qbar)
        return self._gain

    def alpha_rad(self, qbar: float) -> float:
        """The trim α of the design points at ``qbar`` (Pa), interpolated in 1/q̄: the stability axes
        the gains work in, and level flight's α there."""
        self._update(qbar)
        return self._alpha

    def _update(self, qbar: float) -> None:
        if abs(qbar - self._at) <= _RESCHEDULE * self._at:
            return
        qs = self.qbar
        self._at = qbar
        if qbar <= qs[0] or len(qs) == 1:
            self._gain, self._alpha = self.gains[0], self.alpha[0]
            return
        for i in range(1, len(qs)):
            if qbar <= qs[i]:
                w = (qbar - qs[i - 1]) / (qs[i] - qs[i - 1])
                self._gain = self.gains[i - 1] + w * (self.gains[i] - self.gains[i - 1])
                # α of level flight goes as 1/q̄ (the lift coefficient it needs)
                v = (1.0 / qbar - 1.0 / qs[i - 1]) / (1.0 / qs[i] - 1.0 / qs[i - 1])
                self._alpha = self.alpha[i - 1] + v * (self.alpha[i] - self.alpha[i - 1])
                return
        self._gain, self._alpha = self.gains[-1], self.alpha[-1]


_RESCHEDULE = 0.002
"""Relative change of q̄ that re-interpolates the scheduled gains."""


class LqrLaw:
    """The LQR stability-augmentation law (see the module docstring), flown at step ``dt_s`` (s),
    designed about ``trim_result`` (or flying a ``schedule`` of :func:`design_schedule` made before)."""

    name = "lqr"
    axes: ClassVar[dict[str, tuple[str, ...]]] = {
        "pitch": ("attitude_hold",), "roll": ("attitude_hold",), "yaw": ("attitude_hold",)
    }  # fmt: skip
    """Modes a pilot's input on each axis disconnects (the stage's override): ``attitude_hold`` flies
    without the pilot; the SAS and the pitch-rate command take the pilot's inputs and stay."""

    def __init__(
        self,
        model: AircraftModel,
        trim_result: TrimResult,
        dt_s: float,
        weights: BrysonWeights = DEFAULT_WEIGHTS,
        speed_factors: tuple[float, ...] = SCHEDULE_SPEED_FACTORS,
        schedule: list[SchedulePoint] | None = None,
    ) -> None:
        self.model = model
        self.trim = trim_result
        self.dt_s = dt_s
        if schedule is None:
            schedule = design_schedule(model, trim_result, dt_s, weights, speed_factors)
        self.schedule = schedule
        self._gains = {name: _Scheduled(self.schedule, name) for name in DESIGNS}
        speeds = [p.tas_mps for p in self.schedule]
        specs = dict(_MODES)
        att = specs["attitude_hold"]
        specs["attitude_hold"] = replace(att, targets={**att.targets, "tas_mps": (min(speeds), max(speeds))})
        self._modes = ModeSet(specs)
        self._limits = {"elevator": (-model.elevator_max_rad, model.elevator_max_rad),
                        "aileron": (-model.aileron_max_rad, model.aileron_max_rad),
                        "rudder": (-model.rudder_max_rad, model.rudder_max_rad),
                        "throttle": (0.0, 1.0)}  # fmt: skip
        self._mode: str | None = None
        self._targets: dict[str, float] = {}
        self._refs: dict[str, FirstOrderLowPass] = {}
        self._integrals: dict[str, float] = {}
        self._base: dict[str, float] = {}
        self._saturated = False

    # -- ControlLaw ------------------------------------------------------------------------------

    def modes(self) -> dict[str, str]:
        return self._modes.descriptions()

    def engaged(self) -> tuple[str, ...]:
        return () if self._mode is None else (self._mode,)

    def targets(self) -> dict[str, float]:
        return dict(self._targets)

    def disengage_all(self, reason: str) -> None:
        self._mode = None
        self._targets = {}

    def request(self, request: AutopilotRequest, state: State) -> None:
        outcome = self._modes.plan(request, self.engaged())
        if not outcome.engaged:
            self.disengage_all("request")
            return
        mode = outcome.engaged[0]
        if mode in outcome.newly_engaged:
            self._engage(mode, state)
        self._targets.update(outcome.targets)

    def update(self, state: State, pilot: Controls) -> Controls:
        if self._mode is None:
            return pilot
        values = self._measure(state)
        goals = self._goals(values, pilot, state.qbar_pa)
        for name, ref in self._refs.items():
            ref.update(goals[name])
        out = {"elevator": pilot.elevator_rad, "aileron": pilot.aileron_rad, "rudder": pilot.rudder_rad,
               "throttle": pilot.throttle}  # fmt: skip
        for name in _FROZEN[self._mode]:
            out[name] = self._base[name]
        saturated = False
        for design_name in _AXES[self._mode]:
            scheduled = self._gains[design_name]
            spec = scheduled.spec
            error = [values[s] - self._refs[s].y for s in spec.states]
            if not self._saturated:
                for s in spec.integrals:
                    self._integrals[s] += self.dt_s * (values[s] - self._refs[s].y)
            shift = [self._refs[s].y - self._engaged_values[s] for s in spec.integrals]
            vector = np.array(error + [self._integrals[s] for s in spec.integrals] + shift)
            du = scheduled.gain(state.qbar_pa) @ vector
            for name, delta in zip(spec.inputs, du.tolist(), strict=True):
                low, high = self._limits[name]
                command = out[name] - delta
                out[name] = clamp(command, low, high)
                saturated = saturated or out[name] != command
        self._saturated = saturated
        return Controls(
            elevator_rad=out["elevator"], aileron_rad=out["aileron"], rudder_rad=out["rudder"],
            throttle=clamp(out["throttle"], 0.0, 1.0),
        )  # fmt: skip

    # -- internals -------------------------------------------------------------------------------

    def _alpha_axes(self, qbar: float) -> float:
        return self._gains["lon_sas"].alpha_rad(qbar)

    def _measure(self, state: State) -> dict[str, float]:
        a0 = self._alpha_axes(state.qbar_pa)
        ca, sa = math.cos(a0), math.sin(a0)
        p, q, r = state.omega_body_radps
        return {"V": state.tas_mps, "alpha": state.alpha_rad, "beta": state.beta_rad,
                "p_s": p * ca + r * sa, "q": q, "r_s": -p * sa + r * ca,
                "phi": state.euler_rad[0], "theta": state.euler_rad[1]}  # fmt: skip

    def _engage(self, mode: str, state: State) -> None:
        values = self._measure(state)
        self._mode = mode
        self._refs = {}
        for name, value in values.items():
            ref = FirstOrderLowPass(REFERENCE_TIME_CONSTANTS_S[_REF_KIND[name]], self.dt_s)
            ref.reset(value)
            self._refs[name] = ref
        self._integrals = {s: 0.0 for s in ("q", "theta", "V", "phi", "beta")}
        c = state.controls
        self._base = {"elevator": c.elevator_rad, "aileron": c.aileron_rad, "rudder": c.rudder_rad,
                      "throttle": c.throttle}  # fmt: skip
        self._saturated = False
        self._engaged_values = values
        self._engaged_qbar = state.qbar_pa
        if mode == "pitch_rate_command":
            self._targets = {"pitch_rate_radps": 0.0}
        elif mode == "attitude_hold":
            self._targets = {"pitch_rad": values["theta"], "bank_rad": values["phi"], "tas_mps": values["V"]}
        else:
            self._targets = {}

    def _goals(self, values: dict[str, float], pilot: Controls, qbar: float) -> dict[str, float]:
        """Where each reference is heading this tick (SI, stability axes)."""
        held = self._engaged_values
        goals = dict(held)
        goals["beta"] = 0.0
        # α of level flight at the present q̄ (the design trims'), from where it was at engagement
        goals["alpha"] = held["alpha"] + self._alpha_axes(qbar) - self._alpha_axes(self._engaged_qbar)
        if self._mode == "attitude_hold":
            goals["theta"] = self._targets["pitch_rad"]
            goals["phi"] = self._targets["bank_rad"]
            goals["V"] = self._targets["tas_mps"]
        phi, theta = self._refs["phi"].y, self._refs["theta"].y
        turn = G0_MPS2 * math.tan(phi) / max(values["V"], 1.0)  # ψ̇ of the coordinated turn
        p_body = -turn * math.sin(theta)
        q_body = turn * math.cos(theta) * math.sin(phi)
        r_body = turn * math.cos(theta) * math.cos(phi)
        a0 = self._alpha_axes(qbar)
        ca, sa = math.cos(a0), math.sin(a0)
        goals["p_s"], goals["q"], goals["r_s"] = p_body * ca + r_body * sa, q_body, -p_body * sa + r_body * ca
        if self._mode == "pitch_rate_command":
            stick = -(pilot.elevator_rad - self.trim.controls.elevator_rad) / self.model.elevator_max_rad
            goals["q"] = self._targets["pitch_rate_radps"] + PITCH_RATE_STICK_RADPS * stick
        return goals


def make_law(
    model: AircraftModel, trim_result: TrimResult, dt_s: float, runway: Runway | None = None
) -> LqrLaw:
    """The ``LAWS`` factory: the LQR law for ``model`` designed about ``trim_result``, stepped every
    ``dt_s`` (s); the runway is not used."""
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise AutopilotError(f"the law's step must be positive and finite, got {dt_s!r} s")
    return LqrLaw(model, trim_result, dt_s)
