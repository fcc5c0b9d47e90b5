"""Synthetic human-pilot models for compensatory tracking, stepped at the loop rate.

Every model is an immutable parameter record with ``initial_state(dt_s, seed)`` (a small mutable state:
delay line, filter states, its own seeded noise generator) and ``step(state, displayed_error, dt_s) ->
control``. Each has an exact time delay (a delay line of round(τ/dt) samples; ``delay_samples`` says how
many), neuromuscular dynamics and a seeded remnant. The factory functions adapt the parameters to the
controlled element the way each model prescribes; nothing is fitted to an identification result.

* ``crossover_model`` (McRuer & Jex 1967; McRuer & Krendel 1974): equalisation by the verbal rules
  (lag for K, pure gain for K/s, lead for K/s²) with a first-order neuromuscular lag; gain and pure delay
  set so that Yp·Yc = ωc e^(−jωτe)/(jω) holds at ωc, with ωc and τe from ``CROSSOVER_RULES``; on an
  element with more lag there than its class, lead, and with more lead, less lead or a lag, so the pure
  delay is a human's (0.1–0.35 s).
* ``precision_model``: the same equalisation and crossover law, with the neuromuscular dynamics written
  out: first-order lag TN and the neuromuscular mode (ωN, ζN).
* ``structural_model`` (Hess 1980/1997 structure): error gain Ke → central delay τ0 → neuromuscular
  ωn²/(s²+2ζωn s+ωn²); the control is fed back through a proprioceptive path Y_PF = Kf/(s+a), which
  turns the forward path into Ke·(s+a)/(s+a+Kf·G): a lead for K/s², a lag for K, nothing for K/s (a lead
  where a K/s element's lag keeps it below the rule's crossover). That
  parametrisation of Y_PF and its placement rule are ours (Hess gives element-dependent forms; not
  re-read); Ke is set for the crossover frequency of the crossover rules, as Hess sets it for a chosen ωc.
* the Kleinman–Baron–Levison optimal-control model is ``pilot_models.ocm.optimal_control_model``.

On an element unlike its class (an aircraft's attitude) the three keep at least the gain margin they
have on the class's pure element, or the law's own where that is less (``_keep_class_gain_margin``,
ours), lowering their gain where the law's ωc would leave less: the law fixes the loop at ωc only, and an
element whose phase falls fast above it (the C172's pitch attitude, 1.2 dB at the law's gain against the
law's 3.25 dB on K/s) otherwise rings.

* ``pursuit_model``: with target and output displayed apart, an inverse-dynamics feedforward on the
  target beside any of the compensatory models on the error (``tracking.run_pursuit``).

Remnant of the linear models is perception noise added to the displayed error: white noise through a
first-order low-pass (``remnant_bandwidth_rad_s``), with standard deviation ``remnant_std`` in displayed
error units.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal

from pilot_models import elements, identification
from pilot_models.elements import ControlledElement, gain_slope
from pilot_models.lti import DiscreteLTI, continuous_response, discretise, negative_real_axis_crossings

if TYPE_CHECKING:
    from pilot_models.ocm import OptimalControlPilot

CROSSOVER_RULES: dict[int, tuple[float, float]] = {0: (4.3, 0.28), 1: (4.0, 0.27), 2: (2.75, 0.45)}
"""Crossover frequency ωc (rad/s) and effective delay τe (s) by free integrators of the element (K, K/s,
K/s²): McRuer's adjustment rules (ωc falls and τe grows as the element needs more pilot lead), values
inside the ranges of REFERENCES.md [recalled figures: McRuer & Jex 1967; McRuer & Krendel 1974]."""


_MARGIN_GRID_RAD_S = np.logspace(-1, 2, 3000)
"""Angular frequencies (rad/s) the pilots' loops are checked for their gain margin on."""


def class_element(element: ControlledElement) -> ControlledElement:
    """The pure element of ``element``'s class: 1, 1/s or 1/s² at its time step."""
    make = {0: elements.gain, 1: elements.integrator, 2: elements.double_integrator}[element.integrators]
    return make(1.0, element.dt_s)


def gain_margin_db(open_loop: np.ndarray) -> float:
    """The least gain margin (dB) of an open loop sampled on an increasing frequency grid: the largest |L|
    below unity where L crosses the negative real axis (crossings above unity, where a loop is
    conditionally stable, left out); inf where it never does below unity."""
    level = np.abs(open_loop[negative_real_axis_crossings(open_loop)])
    level = level[level < 1.0]
    return float(-20 * np.log10(level.max())) if level.size else math.inf


def loop_gain_margin_db(pilot: LinearPilot | StructuralPilot, element: ControlledElement) -> float:
    """``gain_margin_db`` of ``pilot``'s loop on ``element`` (continuous, delays exact)."""
    w = _MARGIN_GRID_RAD_S
    return gain_margin_db(pilot.frequency_response(w) * element.frequency_response(w))


def law_gain_margin_db(integrators: int) -> float:
    """Gain margin (dB) of the crossover law's own loop ωc e^(−τe s)/s for a class (``CROSSOVER_RULES``):
    its phase passes −180° at π/(2τe), where |L| = ωc/ω: 2.31, 3.25 and 2.07 dB on K, K/s and K/s²."""
    omega_c, tau_e = CROSSOVER_RULES[integrators]
    return float(20 * np.log10(np.pi / (2 * omega_c * tau_e)))


def _keep_class_gain_margin(
    pilot: LinearPilot | StructuralPilot, element: ControlledElement, on_class: LinearPilot | StructuralPilot
) -> LinearPilot | StructuralPilot:
    """``pilot`` (designed for ``element``) with its gain lowered so its loop keeps at least the gain
    margin of ``on_class``, the same model designed for the pure element of the class
    (:func:`class_element`), or the law's own (``law_gain_margin_db``) where that is less: McRuer's
    adjustment keeps the law's phase margin on an element unlike its class, and this keeps the gain
    margin the pilot has on the class itself, no more than the law asks (ours). An element whose gain
    falls slowly near crossover while its phase falls fast (the C172's pitch attitude: a gain slope of
    0.46 over 2–5 rad/s, its phase from −93° to −126° over 5–8 rad/s) otherwise leaves the law's ωc and
    phase margin with 1.2 dB of gain margin (crossover model; 4.1 dB on K/s, the law's 3.25 dB), and the
    pilot rings."""
    floor = min(
        loop_gain_margin_db(on_class, class_element(element)), law_gain_margin_db(element.integrators)
    )
    return _keep_gain_margin(pilot, element, floor)


def _keep_gain_margin(
    pilot: LinearPilot | StructuralPilot, element: ControlledElement, floor_db: float
) -> LinearPilot | StructuralPilot:
    """``pilot`` with its gain lowered, where needed, so its loop on ``element`` keeps ``floor_db``."""
    margin = loop_gain_margin_db(pilot, element)
    if margin >= floor_db:
        return pilot
    field = "gain" if isinstance(pilot, LinearPilot) else "error_gain"
    return dataclasses.replace(pilot, **{field: getattr(pilot, field) * 10 ** ((margin - floor_db) / 20)})


def delay_samples(delay_s: float, dt_s: float) -> int:
    """Samples of a delay line for ``delay_s`` at ``dt_s`` (the delay is exactly that many samples)."""
    if delay_s < 0 or dt_s <= 0:
        raise ValueError(f"delay must be ≥ 0 and time step > 0, got {delay_s} s and {dt_s} s")
    return round(delay_s / dt_s)


@dataclass
class _Remnant:
    """First-order low-pass white noise with stationary standard deviation ``std``."""

    std: float
    pole: float
    rng: np.random.Generator
    value: float = 0.0

    def next(self) -> float:
        current = self.value
        self.value = (
            self.pole * self.value + np.sqrt(1 - self.pole**2) * self.std * self.rng.standard_normal()
        )
        return current


def _remnant(std: float, bandwidth_rad_s: float, dt_s: float, seed: int) -> _Remnant:
    rng = np.random.default_rng(seed)
    start = std * rng.standard_normal()
    return _Remnant(std, float(np.exp(-bandwidth_rad_s * dt_s)), rng, start)


@dataclass
class _DelayLine:
    """Ring buffer: ``push`` returns the value pushed ``len(buffer)`` calls earlier (0 at first)."""

    buffer: np.ndarray
    index: int = 0

    def push(self, value: float) -> float:
        if not len(self.buffer):
            return value
        out = self.buffer[self.index]
        self.buffer[self.index] = value
        self.index = (self.index + 1) % len(self.buffer)
        return float(out)


def _check_dt(expected_s: float, dt_s: float) -> None:
    if dt_s != expected_s:
        raise ValueError(f"pilot state was made for dt = {expected_s} s, stepped with {dt_s} s")


def _neuromuscular_mode(omega_rad_s: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([omega_rad_s**2]), np.array([1.0, 2 * zeta * omega_rad_s, omega_rad_s**2])


# --- linear pilots: gain · delay · equalisation (crossover and precision models) -----------------------


@dataclass
class LinearPilotState:
    """Mutable state of a ``LinearPilot``."""

    dt_s: float
    delay: _DelayLine
    filter: DiscreteLTI
    x: np.ndarray
    remnant: _Remnant


@dataclass(frozen=True)
class LinearPilot:
    """Yp(s) = gain · e^(−delay_s·s) · num(s)/den(s), driven by displayed error + remnant."""

    name: str
    gain: float
    delay_s: float
    num: tuple[float, ...]
    den: tuple[float, ...]
    remnant_std: float = 0.0
    remnant_bandwidth_rad_s: float = 10.0
    discretisation: str = "zoh"
    """How num/den is discretised (scipy's names): zero-order hold, or "bilinear" where the filter must
    keep zeros at s = 0 of order > 1 (a ZOH equivalent keeps one: s² turns into ≈ s at low frequency)."""

    def initial_state(self, dt_s: float, seed: int = 0) -> LinearPilotState:
        """Fresh state at rest for the time step ``dt_s`` (s); ``seed`` seeds the remnant."""
        filt = discretise((list(self.num), list(self.den)), dt_s, self.discretisation)
        line = _DelayLine(np.zeros(delay_samples(self.delay_s, dt_s)))
        return LinearPilotState(
            dt_s,
            line,
            filt,
            filt.initial_state(),
            _remnant(self.remnant_std, self.remnant_bandwidth_rad_s, dt_s, seed),
        )

    def step(self, state: LinearPilotState, displayed_error: float, dt_s: float) -> float:
        """The control for this sample; advances ``state`` in place."""
        _check_dt(state.dt_s, dt_s)
        w = state.delay.push(self.gain * (displayed_error + state.remnant.next()))
        u = state.filter.output(state.x, w)
        state.x = state.filter.advance(state.x, w)
        return u

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """Hp(jω) of the continuous model."""
        w = np.asarray(omega_rad_s, dtype=float)
        return (
            self.gain
            * np.exp(-1j * w * self.delay_s)
            * continuous_response((list(self.num), list(self.den)), w)
        )

    def discrete_frequency_response(self, omega_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
        """Hp(e^{jωdt}) of what ``step`` computes at ``dt_s``: gain, the delay line, the discrete filter."""
        w = np.asarray(omega_rad_s, dtype=float)
        d = delay_samples(self.delay_s, dt_s)
        filt = discretise((list(self.num), list(self.den)), dt_s, self.discretisation)
        return self.gain * np.exp(-1j * w * d * dt_s) * filt.frequency_response(w)


def _equalisation(
    integrators: int, omega_c: float, adjustment_rad: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """McRuer's equalisation rule: the pilot's lead or lag makes Yp·Yc look like an integrator around
    crossover; the lag (K) or lead (K/s²) corner sits a decade below ωc. ``adjustment_rad``: the phase
    (rad, at ωc) McRuer's adjustment rules add to it for an element with more lag (> 0: a lead
    (T s+1)) or more lead (< 0: less of the K/s² lead, then a lag 1/(T s+1)) near crossover than its
    class."""
    corner = 10.0 / omega_c
    num, den = {
        0: (np.array([1.0]), np.array([corner, 1.0])),
        1: (np.array([1.0]), np.array([1.0])),
        2: (np.array([corner, 1.0]), np.array([1.0])),
    }[integrators]
    if adjustment_rad < 0 and integrators == 2:  # less lead first: the lead left at ωc
        kept = math.atan(corner * omega_c) + adjustment_rad
        num = np.array([math.tan(max(kept, 0.0)) / omega_c, 1.0])
        adjustment_rad = min(kept, 0.0)
    factor = np.array([math.tan(abs(adjustment_rad)) / omega_c, 1.0])
    if adjustment_rad > 0:
        num = np.polymul(num, factor)
    elif adjustment_rad < 0:
        den = np.polymul(den, factor)
    return num, den


def _meet_crossover_law(
    name: str,
    element: ControlledElement,
    neuromuscular: tuple[np.ndarray, np.ndarray],
    remnant_std: float,
    keep_margin: bool = True,
) -> LinearPilot:
    """The class's equalisation (adjusted so the pure delay is a human's, ``_delay_adjustment``) times
    the ``neuromuscular`` dynamics (numerator, denominator in s), gain and pure delay so that Yp·Yc =
    ωc e^(−jωc τe)/(jωc) at ωc (the crossover model at crossover); with ``keep_margin`` the gain then
    lowered where the loop has less gain margin than on the class's pure element
    (``_keep_class_gain_margin``)."""
    omega_c, _ = CROSSOVER_RULES[element.integrators]
    num, den = _pilot_dynamics(element, neuromuscular, _delay_adjustment(name, element, neuromuscular))
    h, delay = _crossover_delay(element, num, den)
    pilot = LinearPilot(
        name, float(omega_c / (omega_c * abs(h))), float(delay), tuple(num), tuple(den), remnant_std
    )
    if not keep_margin:
        return pilot
    on_class = _meet_crossover_law(name, class_element(element), neuromuscular, 0.0, keep_margin=False)
    return _keep_class_gain_margin(pilot, element, on_class)


def _pilot_dynamics(
    element: ControlledElement, neuromuscular: tuple[np.ndarray, np.ndarray], adjustment_rad: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator (in s) of the class's equalisation with ``adjustment_rad`` of McRuer's
    adjustment (``_equalisation``) times the ``neuromuscular`` dynamics."""
    num, den = _equalisation(element.integrators, CROSSOVER_RULES[element.integrators][0], adjustment_rad)
    return np.polymul(num, neuromuscular[0]), np.polymul(den, neuromuscular[1])


def _plain_delay(element: ControlledElement, neuromuscular: tuple[np.ndarray, np.ndarray]) -> float:
    """The pure delay (s) the crossover law leaves the class's equalisation, unadjusted, times the
    ``neuromuscular`` dynamics."""
    return _crossover_delay(element, *_pilot_dynamics(element, neuromuscular))[1]


def _crossover_delay(element: ControlledElement, num: np.ndarray, den: np.ndarray) -> tuple[complex, float]:
    """num/den·Yc at the rule's ωc, and the pure delay (s) that gives it the rule's τe there. The phase is
    taken against the integrator the law makes the loop look like, within ±180° of its −90°. (A plain
    angle, within ±180° of 0°, read a loop with 190° of lag as one with 170° of lead: it gave the
    precision model 1.42 s of delay on the F-16's roll attitude, where it needs lead, and the crossover
    model taken as K/s so much delay on the F-16's pitch attitude that ``crossover_class`` took it as
    K/s², with 0.66 s.)"""
    omega_c, tau_e = CROSSOVER_RULES[element.integrators]
    w = np.array([omega_c])
    h = (continuous_response((list(num), list(den)), w) * element.frequency_response(w))[0]
    return h, float(tau_e + np.angle(1j * h) / omega_c)


MIN_PILOT_DELAY_S = 0.1
"""Least pure delay τ (s) of the crossover and precision models (REFERENCES.md: the precision model's
τ ≈ 0.1–0.2 s)."""

MAX_PILOT_DELAY_S = 0.35
"""Most pure delay τ (s) of the crossover and precision models: a little more than the law asks on a pure
K/s² (0.32 s of the crossover model, 0.27 s of the precision model; McRuer's τe ≈ 0.4–0.5 s there
holds the neuromuscular lag and the cost of the lead too) and than the visual delays of the Delft fits
(0.2–0.3 s [recalled]). Without it K/(s(s/3+1)) taken as K/s² (a gain slope of 1.52 over 2–5 rad/s)
leaves the crossover model a pure delay of 0.62 s; with it the lead falls from TL 3.6 s to 0.33 s."""

MAX_DELAY_ADJUSTMENT_RAD = np.radians(80.0)
"""Most phase (at ωc) McRuer's adjustment may add or take for an element with more lag or lead than its
class."""


def _delay_adjustment(
    name: str, element: ControlledElement, neuromuscular: tuple[np.ndarray, np.ndarray]
) -> float:
    """The phase (rad, at ωc) McRuer's adjustment rules add to the class's equalisation (with the
    ``neuromuscular`` dynamics) so that the pure delay falls within ``MIN_PILOT_DELAY_S`` to
    ``MAX_PILOT_DELAY_S``: lead where the element has more lag near crossover than its class, less lead
    or more lag where it has more lead; 0 where the delay is already a human's. ValueError if that
    takes more than 80°."""
    omega_c = CROSSOVER_RULES[element.integrators][0]
    delay = _plain_delay(element, neuromuscular)
    bound = float(np.clip(delay, MIN_PILOT_DELAY_S, MAX_PILOT_DELAY_S))
    adjustment = omega_c * (bound - delay)
    if abs(adjustment) > MAX_DELAY_ADJUSTMENT_RAD:
        raise ValueError(
            f"{name}: element {element.name} needs {np.degrees(adjustment):+.0f}° of phase at "
            f"{omega_c} rad/s for a delay of {bound} s"
        )
    return adjustment


CROSSOVER_NEUROMUSCULAR_LAG_S = 0.1
"""The crossover model's neuromuscular lag TN (s) by default (REFERENCES.md: TN ≈ 0.1 s)."""


def crossover_model(
    element: ControlledElement,
    remnant_std: float = 0.0,
    neuromuscular_lag_s: float = CROSSOVER_NEUROMUSCULAR_LAG_S,
) -> LinearPilot:
    """McRuer's crossover model for ``element``: equalisation by element, neuromuscular lag, crossover law;
    where the element has so much more lag than its class that the law leaves less than a human's pure
    delay, ``MIN_PILOT_DELAY_S``, McRuer's lead (the delay then that), and where it has so much more
    lead that the law leaves more than ``MAX_PILOT_DELAY_S``, less lead or a lag (``_delay_adjustment``).
    Without the lead the law left the Navion's pitch attitude 7 ms of delay and the C172's bank 37 ms."""
    return _meet_crossover_law("crossover model", element, _first_order(neuromuscular_lag_s), remnant_std)


def _first_order(lag_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The crossover model's neuromuscular lag 1/(TN s+1) as (numerator, denominator) in s."""
    return np.array([1.0]), np.array([lag_s, 1.0])


NOMINAL_DELAY_S = 0.2
"""The pure delay :func:`crossover_class` aims the crossover model's design at (REFERENCES.md: the
precision model's τ ≈ 0.1–0.2 s, the structural model's τ0 ≈ 0.15–0.2 s)."""


def crossover_class(element: ControlledElement) -> ControlledElement:
    """``element`` with the class (free integrators near crossover) whose crossover rule fits it best.

    An aircraft's attitude lies between classes (its gain slope over 2–5 rad/s between whole numbers),
    and rounding the slope flips the design at x.5: the C172's roll at 33 m/s and 100 m has 1.56 with
    the flaps up and 1.63 at 30°, where the K/s² rule's lead a decade below crossover leaves a pure
    delay of 0.72 and 0.70 s; the F-16's roll at its trim 1.60 (K/s²: 0.55 s) and its pitch 1.69 (0.66
    s). Of the two classes either side of the slope this takes the one whose plain crossover-model
    design (before McRuer's adjustment, ``_delay_adjustment``) leaves the pure delay nearest
    ``NOMINAL_DELAY_S``; those four become K/s (plain delays 0.00, −0.01, −0.11 and −0.13 s; adjusted,
    with lead, 0.10 s). The C172's pitch at 50 m/s and 1000 m has 0.46 and is K/s (0.21 s; the K rule's
    lag leaves −0.14 s). An element of a whole class is left as it is."""

    def misfit(k: int) -> float:
        candidate = dataclasses.replace(element, integrators=k)
        return abs(_plain_delay(candidate, _first_order(CROSSOVER_NEUROMUSCULAR_LAG_S)) - NOMINAL_DELAY_S)

    return dataclasses.replace(element, integrators=min(neighbouring_classes(element), key=misfit))


def neighbouring_classes(element: ControlledElement) -> tuple[int, ...]:
    """The classes (free integrators near crossover, 0–2) either side of ``element``'s gain slope over
    2–5 rad/s: one for a slope of a whole number, else the two around it, the lower first."""
    slope = gain_slope(element.continuous)
    low, high = (int(np.clip(f(slope), 0, 2)) for f in (math.floor, math.ceil))
    return (low,) if low == high else (low, high)


def precision_model(
    element: ControlledElement,
    remnant_std: float = 0.0,
    neuromuscular_lag_s: float = 0.1,
    neuromuscular_omega_rad_s: float = 12.0,
    neuromuscular_zeta: float = 0.25,
) -> LinearPilot:
    """McRuer's precision model Kp e^(−τs)(TL s+1)/((TI s+1)(TN s+1)) × neuromuscular mode.

    Equalisation by the element's class (``_equalisation``), adjusted as the crossover model's
    (``_delay_adjustment``): where the element has more lag near crossover than its class (an
    aircraft's θ/δe with its short period there: the Navion's is K/s-like with −129° at 4 rad/s) the
    pilot adds lead, TL set so the pure delay is ``MIN_PILOT_DELAY_S`` (the Navion: TL 0.15 s;
    without it the rule asked for τ = −0.04 s and the model was refused); where it has more lead, less
    lead or a lag TI, so the delay is at most ``MAX_PILOT_DELAY_S``. ValueError if either takes more
    than 80°."""
    nm_num, nm_den = _neuromuscular_mode(neuromuscular_omega_rad_s, neuromuscular_zeta)
    neuromuscular = (nm_num, np.polymul([neuromuscular_lag_s, 1.0], nm_den))
    return _meet_crossover_law("precision model", element, neuromuscular, remnant_std)


# --- Hess structural model ------------------------------------------------------------------------------


@dataclass
class StructuralPilotState:
    """Mutable state of a ``StructuralPilot``."""

    dt_s: float
    lag: DiscreteLTI
    x_lag: np.ndarray
    delay: _DelayLine
    neuromuscular: DiscreteLTI
    x_nm: np.ndarray
    proprioceptive: DiscreteLTI
    x_pf: np.ndarray
    remnant: _Remnant


@dataclass(frozen=True)
class StructuralPilot:
    """Hess's structural model: Ke/(TI s+1), delay τ0, neuromuscular mode, proprioceptive feedback
    Kf/(s+a) from the control back to the input of the delay (TI = 0: a pure error gain)."""

    error_gain: float
    delay_s: float
    feedback_gain: float
    feedback_pole_rad_s: float
    neuromuscular_omega_rad_s: float = 10.0
    neuromuscular_zeta: float = 0.707
    remnant_std: float = 0.0
    remnant_bandwidth_rad_s: float = 10.0
    error_lag_s: float = 0.0

    def _lag(self) -> tuple[list[float], list[float]]:
        return [self.error_gain], [self.error_lag_s, 1.0] if self.error_lag_s > 0 else [1.0]

    def initial_state(self, dt_s: float, seed: int = 0) -> StructuralPilotState:
        """Fresh state at rest for the time step ``dt_s`` (s); ``seed`` seeds the remnant."""
        lag = discretise(self._lag(), dt_s)
        nm = discretise(_neuromuscular_mode(self.neuromuscular_omega_rad_s, self.neuromuscular_zeta), dt_s)
        pf = discretise(([self.feedback_gain], [1.0, self.feedback_pole_rad_s]), dt_s)
        return StructuralPilotState(
            dt_s,
            lag,
            lag.initial_state(),
            _DelayLine(np.zeros(delay_samples(self.delay_s, dt_s))),
            nm,
            nm.initial_state(),
            pf,
            pf.initial_state(),
            _remnant(self.remnant_std, self.remnant_bandwidth_rad_s, dt_s, seed),
        )

    def step(self, state: StructuralPilotState, displayed_error: float, dt_s: float) -> float:
        """The control for this sample; advances ``state`` in place."""
        _check_dt(state.dt_s, dt_s)
        perceived = displayed_error + state.remnant.next()
        command = state.lag.output(state.x_lag, perceived)
        state.x_lag = state.lag.advance(state.x_lag, perceived)
        feedback = state.proprioceptive.output(state.x_pf, 0.0)
        w = state.delay.push(command - feedback)
        u = state.neuromuscular.output(state.x_nm, w)
        state.x_nm = state.neuromuscular.advance(state.x_nm, w)
        state.x_pf = state.proprioceptive.advance(state.x_pf, u)
        return u

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """Hp(jω) = Ke/(TI jω+1)·G/(1 + G·Y_PF), G = e^(−jωτ0)·neuromuscular (continuous)."""
        w = np.asarray(omega_rad_s, dtype=float)
        g = np.exp(-1j * w * self.delay_s) * continuous_response(
            _neuromuscular_mode(self.neuromuscular_omega_rad_s, self.neuromuscular_zeta), w
        )
        lag = continuous_response(self._lag(), w)
        return lag * g / (1 + g * self.feedback_gain / (1j * w + self.feedback_pole_rad_s))


HESS_CROSSOVER_RAD_S = 2.0
"""Crossover frequency (rad/s) the structural model aims at on K/s²: Hess's outer-loop crossover
(REFERENCES.md [recalled]), inside the crossover law's 2–3.5 rad/s."""


def structural_model(
    element: ControlledElement, remnant_std: float = 0.0, delay_s: float = 0.15
) -> StructuralPilot:
    """Hess's structural model for ``element`` (τ0 = ``delay_s``, neuromuscular 10 rad/s, ζ 0.707).

    Equalisation by McRuer's rule, corner a decade below crossover (as the crossover model): for K/s² a
    lead made by the proprioceptive loop, zero at ωc/10 and pole at 1.75 ωc, with ωc = 2 rad/s
    (``HESS_CROSSOVER_RAD_S``; at the crossover rules' 2.75 rad/s no such lead leaves both a stable loop
    and τe below 0.5 s with τ0 = 0.15 s: the inner loop's gain Kf/a and the delay in it limit the lead);
    for K/s nothing; for K a lag TI = 10/ωc on the error path (a proprioceptive lag, the positive
    feedback Kf/(s+a) with Kf < 0, cannot make it: through the delay the inner loop turns into 1 − G,
    which leads by ≈ 50° at ωc, and the identified τe on K falls to 0.13 s). ωc of K and K/s from
    ``CROSSOVER_RULES``; Ke then sets |Yp·Yc(jωc)| = 1. The effective delay and phase margin are not
    set: they come out of τ0, the neuromuscular mode and the equalisation. On an element with more lag
    than its class near crossover (an aircraft's θ/δe with its short period there) ωc comes down to where
    the phase margin is the one the model has on the class's pure element (:func:`class_element`; 22°,
    22° and 47° on K, K/s and K/s²), and Ke then to where the gain margin is too
    (``_keep_class_gain_margin``). Without the first the loop on the Navion's pitch was unstable (−193° at
    4 rad/s); with a fixed 15° instead of the class's margins it kept 15° and 1.2–2.3 dB on the library
    aircraft's attitudes (2.5 dB on K/s), and rang (the F-16's bank, a 20° step: ±14° still 3 s on).
    On a K/s element whose margin brings ωc below the rule's, the pilot may make lead with the
    proprioceptive loop, as on K/s², where a lead lets it cross over higher (``_structural_lead``): with
    ωc lowered alone the F-16's bank crossed over at 1.84 rad/s and a 20° step was within 1° only 14.4 s
    on; with the lead (zero 6.5, pole 16 rad/s) 2.79 rad/s, 31°, 3.3 dB, 5.5 s (the Navion's and the
    C172's bank 6.3 and 6.7 s, were 10.7 and 12.9; ``bench/bench_pilot_tasks.py``). In moderate
    turbulence it then rolls more (bank-hold roll rate 9.8–11.0°/s RMS against 7.3–8.0) and its bank
    error is 8–12 % larger on the Navion and the C172, 11 % smaller on the F-16."""
    on_class, _, class_margin_deg = _structural_design(class_element(element), 0.0, delay_s, -math.inf)
    pilot, omega_c, _ = _structural_design(element, remnant_std, delay_s, class_margin_deg)
    pilot = _keep_class_gain_margin(pilot, element, on_class)
    if element.integrators == 1 and omega_c < CROSSOVER_RULES[1][0]:
        return _structural_lead(element, remnant_std, delay_s, class_margin_deg, pilot, omega_c)
    _check_structural_loop(pilot, element, omega_c)
    return pilot


STRUCTURAL_LEADS: tuple[tuple[float, float], ...] = tuple(
    (float(zero), pole)
    for zero in np.geomspace(2.0, 0.1, 15)
    for pole in (1.2, 1.5, 1.75, 2.5, 4.0)
    if pole > zero
)
"""The proprioceptive leads (zero, pole; multiples of the K/s rule's ωc) the structural pilot chooses among
on an element of class K/s with more lag than K/s near crossover (``_structural_lead``; ours)."""


def _structural_lead(
    element: ControlledElement, remnant_std: float, delay_s: float, min_margin_deg: float,
    plain: StructuralPilot, plain_omega_c: float,
) -> StructuralPilot:  # fmt: skip
    """The structural pilot on a K/s element that leaves no class phase margin at the rule's ωc: of the
    ``plain`` design (no lead, ωc lowered to ``plain_omega_c``) and those with a lead of
    ``STRUCTURAL_LEADS`` (each with ωc lowered to keep ``min_margin_deg`` of phase and its gain to keep the
    law's gain margin), the stable one that crosses over highest (McRuer's adjustment: as near the law's
    crossover as the margins allow). A lead lifts the loop's gain above crossover, where the delay and
    the neuromuscular mode turn its phase through −180°, so it is held to the law's own gain margin
    (3.25 dB), not the 2.5 dB the model has on pure K/s: at that floor the bank-hold pilot in moderate
    turbulence rolled at 13-14°/s RMS (Navion, F-16) against 8°/s without a lead."""
    rule_omega_c, floor_db = CROSSOVER_RULES[1][0], law_gain_margin_db(1)
    designs = [(_loop_crossover_rad_s(plain, element), plain_omega_c, plain)]
    for zero, pole in STRUCTURAL_LEADS:
        try:
            corners = (zero * rule_omega_c, pole * rule_omega_c)
            lead, omega_c, _ = _structural_design(element, remnant_std, delay_s, min_margin_deg, corners)
        except ValueError:  # no phase margin below the rule's ωc with this lead
            continue
        lead = _keep_gain_margin(lead, element, floor_db)
        designs.append((_loop_crossover_rad_s(lead, element), omega_c, lead))
    for _, omega_c, pilot in sorted(designs, key=lambda design: -design[0]):
        try:
            _check_structural_loop(pilot, element, omega_c)
        except ValueError:
            if pilot is plain:
                raise
            continue
        return pilot
    raise AssertionError("unreachable: the plain design raises or returns")


def _loop_crossover_rad_s(pilot: StructuralPilot, element: ControlledElement) -> float:
    """The crossover frequency (rad/s) of ``pilot``'s loop on ``element`` (:func:`identification.crossover`
    on ``_MARGIN_GRID_RAD_S``)."""
    w = _MARGIN_GRID_RAD_S
    loop = pilot.frequency_response(w) * element.frequency_response(w)
    return identification.crossover(identification.FrequencyResponse(w, loop)).omega_c_rad_s


def _structural_design(
    element: ControlledElement, remnant_std: float, delay_s: float, min_phase_margin_deg: float,
    lead: tuple[float, float] | None = None,
) -> tuple[StructuralPilot, float, float]:  # fmt: skip
    """``structural_model``'s rule before its gain-margin check, ωc lowered to keep
    ``min_phase_margin_deg``: the pilot, the crossover frequency (rad/s) it was set for and its phase
    margin there (deg). ``lead``: (zero, pole) of a proprioceptive lead (rad/s) in place of the class's
    equalisation."""
    k = element.integrators
    omega_c = HESS_CROSSOVER_RAD_S if k == 2 else CROSSOVER_RULES[k][0]
    lag_s, zero, pole = {
        0: (10 / omega_c, 1.0, 1.0),
        1: (0.0, 1.0, 1.0),
        2: (0.0, omega_c / 10, 1.75 * omega_c),
    }[k]
    if lead is not None:
        zero, pole = lead
    unit = StructuralPilot(1.0, delay_s, pole - zero, zero, remnant_std=remnant_std, error_lag_s=lag_s)
    w = np.logspace(np.log10(omega_c / 20), np.log10(omega_c), 400)
    loop = unit.frequency_response(w) * element.frequency_response(w)
    margin = 180 + np.degrees(np.unwrap(np.angle(loop)))
    margin -= 360 * np.round((margin[0] - 90) / 360)  # the branch of −90° (an integrator) at ωc/20
    kept = float(margin[-1])
    if kept < min_phase_margin_deg:
        below = np.nonzero(margin < min_phase_margin_deg)[0]
        if not len(below) or below[0] == 0:
            raise ValueError(
                f"structural model: element {element.name} leaves no phase margin below {omega_c} rad/s"
            )
        i = below[0]
        frac = (margin[i - 1] - min_phase_margin_deg) / (margin[i - 1] - margin[i])
        omega_c = float(np.exp(np.log(w[i - 1]) + frac * np.log(w[i] / w[i - 1])))
        kept = min_phase_margin_deg
    h = unit.frequency_response(np.array([omega_c]))[0] * element.frequency_response(np.array([omega_c]))[0]
    return dataclasses.replace(unit, error_gain=float(1 / abs(h))), omega_c, kept


def _check_structural_loop(pilot: StructuralPilot, element: ControlledElement, omega_c: float) -> None:
    """ValueError if the structural pilot's loop on ``element`` is unstable: its rule fits the element's
    class near crossover, and an aircraft whose response changes class below crossover (the F-16's θ/δe:
    K/s below its short period, K/s² above) can defeat it. The test is exact for what ``step`` flies: the
    closed loop's one-step map (pilot delay line, filters and element at the element's time step, built
    column by column from the step functions themselves) must have its eigenvalues inside the unit circle,
    leaving out the element's own modes the loop does not touch (a full airframe's position and heading,
    say: eigenvalues shared with the element alone)."""
    dt = element.dt_s
    quiet = dataclasses.replace(pilot, remnant_std=0.0)
    probe = quiet.initial_state(dt)
    sizes = [
        element.initial_state().size,
        probe.x_lag.size,
        probe.delay.buffer.size,
        probe.x_nm.size,
        probe.x_pf.size,
    ]
    cuts = np.cumsum(sizes)[:-1]

    def one_step(vector: np.ndarray) -> np.ndarray:
        el_state, x_lag, buffer, x_nm, x_pf = np.split(vector, cuts)
        state = dataclasses.replace(probe, x_lag=x_lag, x_nm=x_nm, x_pf=x_pf, delay=_DelayLine(buffer.copy()))
        u = quiet.step(state, -element.output(el_state), dt)
        el_state = element.step(el_state, u)
        line = np.roll(state.delay.buffer, -state.delay.index)
        return np.concatenate([el_state, state.x_lag, line, state.x_nm, state.x_pf])

    n = int(sum(sizes))
    closed = np.column_stack([one_step(e) for e in np.eye(n)])
    untouched = np.append(np.linalg.eigvals(element.discrete.a), 0.0)  # the element's last-input state: 0
    roots = [v for v in np.linalg.eigvals(closed) if np.min(np.abs(untouched - v)) > 1e-7]
    if roots and max(abs(v) for v in roots) > 1 + 1e-9:
        raise ValueError(
            f"structural model: its rule for a {('K', 'K/s', 'K/s²')[element.integrators]} element gives an "
            f"unstable loop on {element.name} (crossover {omega_c:.2f} rad/s)"
        )


# --- pursuit: a target feedforward beside a compensatory pilot --------------------------------------------


@dataclass
class PursuitPilotState:
    """Mutable state of a ``PursuitPilot``: its two paths' states."""

    feedforward: LinearPilotState
    feedback: object


@dataclass(frozen=True)
class PursuitPilot:
    """u = Yp,t·ft + Yp,e·(ft − y): with target and output shown apart, the pilot adds a feedforward path
    on the target (``feedforward``) to a compensatory pilot on the error (``feedback``, any model here)."""

    feedforward: LinearPilot
    feedback: LinearPilot | StructuralPilot | OptimalControlPilot

    def initial_state(self, dt_s: float, seed: int = 0) -> PursuitPilotState:
        """Fresh state at rest; the feedback path's remnant takes ``seed``, the feedforward's ``seed`` + 1."""
        return PursuitPilotState(
            self.feedforward.initial_state(dt_s, seed + 1), self.feedback.initial_state(dt_s, seed)
        )

    def step(self, state: PursuitPilotState, target: float, output: float, dt_s: float) -> float:
        """The control for this sample from the displayed target and output; advances ``state``."""
        return self.feedforward.step(state.feedforward, target, dt_s) + self.feedback.step(
            state.feedback, target - output, dt_s
        )


def pursuit_model(
    element: ControlledElement,
    feedback: LinearPilot | StructuralPilot | OptimalControlPilot | None = None,
    feedforward_gain: float = 1.0,
    feedforward_delay_s: float = 0.1,
    smoothing_s: float = 0.05,
) -> PursuitPilot:
    """A pursuit pilot for ``element``: the feedforward is the element's inverse (the pilot has learnt it)
    at ``feedforward_gain``, delayed by ``feedforward_delay_s`` and made proper by (``smoothing_s``·s+1)
    per excess pole, Yp,t = Kt e^(−τt s)/(Yc(s)·(T s+1)^n) (the inverse-dynamics feedforward of Drop,
    Pool et al., TU Delft [recalled]); the feedback is the crossover model unless given. The default delay
    and smoothing are our choice: with 0.2 s and 0.1 s the feedforward's lag makes the error at the target
    frequencies no smaller than in compensatory tracking on K/s and K/s² (ratio 1.0 and 1.1 analytically),
    with 0.1 s and 0.05 s it is 0.2–0.35 of it. ValueError for an element with right-half-plane zeros
    (its inverse is unstable)."""
    num, den = signal.ss2tf(
        element.continuous.A, element.continuous.B, element.continuous.C, element.continuous.D
    )
    num = np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f")
    den = np.trim_zeros(np.atleast_1d(np.squeeze(den)), "f")
    if np.any(np.roots(num).real > 0):
        raise ValueError(
            f"pursuit model: element {element.name} has right-half-plane zeros; no stable inverse"
        )
    excess = len(den) - len(num)
    smoothing = np.array([1.0])
    for _ in range(excess):
        smoothing = np.polymul(smoothing, [smoothing_s, 1.0])
    feedforward = LinearPilot(
        "inverse feedforward",
        feedforward_gain,
        feedforward_delay_s,
        tuple(den),
        tuple(np.polymul(num, smoothing)),
        discretisation="bilinear",
    )
    return PursuitPilot(feedforward, feedback if feedback is not None else crossover_model(element))
