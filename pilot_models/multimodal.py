"""A multimodal pilot model: a visual path on the displayed error and a vestibular path on the motion felt.

The structure is that of the Delft multimodal pilot models (Hosman; Zaal et al. 2009–2011; Pool 2012)
[recalled, not re-read]: for a compensatory task on an element with output y (an attitude, rad)::

    u = Hnms(s) · [ Kv (TL s + 1) e^(−τv s) (e + n_v)  −  Km e^(−τm s) Hscc(s) ω_m ]

* the visual path sees the displayed error e (rad) plus a seeded remnant n_v (``LinearPilot``'s
  perception noise, white through a first-order low-pass, in rad);
* the vestibular path feels ω_m, the angular rate the motion platform gives about the task's axis, in
  the sense of y (rad/s; body axes of the simulator cab, e.g. the platform's roll rate for a roll task),
  through the semicircular-canal model of :mod:`pilot_models.vestibular` (rate in, perceived rate out,
  ≈ 1 between 1/τL and 1/τS) with gain Km (control per rad/s) and its own, shorter, delay τm; the sign
  opposes the felt rate (rate feedback on y);
* both go through the same neuromuscular mode Hnms = ωN²/(s² + 2ζN ωN s + ωN²).

With the platform still (ω_m = 0) the vestibular path's output is exactly 0 and the model *is* its
visual path, a :class:`pilot_models.synthetic.LinearPilot` (same remnant sequence for the same seed).

**Parameters** (:func:`multimodal_model`), which are from where:

* delays τv = 0.25 s and τm = 0.15 s: inside the ranges 0.2–0.3 s (visual) and 0.1–0.2 s (vestibular)
  of the Delft fits [recalled: Zaal et al. 2009; Pool 2012]; τv shorter, down to 0.2 s, on an element
  whose crossover law the visual path cannot fly at 0.25 s (:data:`VISUAL_DELAYS_S`);
* neuromuscular ωN = 12 rad/s, ζN = 0.25: the precision model's values (REFERENCES.md: ωN ≈ 10–16,
  ζN ≈ 0.1–0.3 [recalled]);
* canals: :data:`pilot_models.vestibular.CANAL_ROLL` (or pitch) [secondary, after Reid & Nahon];
* visual-only gain Kv and lead TL: McRuer's crossover law [recalled], the same as the project's other
  pilots (:data:`pilot_models.synthetic.CROSSOVER_RULES`): |Hol(jωc)| = 1 and phase margin
  90° − ωc·τe·180/π at the rule's ωc, solved for Kv and TL with the delay and neuromuscular mode above;
* with motion, the adaptation rule is **ours**: the pilot knows the motion it gets, its describing
  function M(jω) = ω_m/ẏ (1 for one-to-one motion, the washout's for a washout; in the sim measured
  through the run's own cueing with the aircraft's whole motion, tilt coordination included), and trusts
  it as far as it is like the aircraft's at the crossover law's ωc: the fidelity F = max(0, 1 − |1 −
  M(jωc)|) (:func:`motion_fidelity`: 1 for one-to-one, |M| for a cue in phase, 0 for a cue of opposite
  sign or one 60° off at full size; a scalar form of Sinacori's and Schroeder's motion-fidelity
  criteria, which grade a cue by its gain and phase distortion [recalled]). It tries each weight w of
  :data:`MOTION_WEIGHTS` (0–1) with each share of its visual-only lead of :data:`LEAD_SHARES`: it feels
  the motion with w·F times the vestibular gain it would use in flight (Km·|Hscc(jωc)| = w·F·Kv·TL0,
  the visual-only rate term) and keeps that share of TL0; then it raises its gain (Kv and Km together)
  until the loop keeps the margins below, both the loop it flies (M as it is) and the loop it would fly
  were the cue in phase (|M|): the pilot adapts to a cue's size, not to its phase, so a washout's
  high-pass lead is not exploited as acceleration feedback and a lag still limits the gain. Of these
  pilots it keeps the one whose loop leaves the least tracking error against the standard disturbance
  forcing's spectrum (:data:`TASK_DISTURBANCE`, predicted at its lines from the loop): the error is what
  the pilot is after, and how much lead it drops is an outcome, not a built-in rule. With one-to-one
  motion it drops all of it (the recalled trend "visual lead falls with motion", Zaal et al. 2011 /
  Pool 2012); with weaker or washed-out cues it keeps its lead and adds a little motion feedback. A
  platform whose cue opposes the aircraft's motion (F = 0), or whose every use leaves more error, is
  ignored (w = 0: the visual path alone). How far the crossover rises follows from the delays, the
  canals and M: that is what the model predicts, against the recalled ≈ 0.5–1 rad/s. It is sensitive
  to the delays: with the defaults (τv/τm 0.25/0.15 s) one-to-one motion raises ωc on 4/s² from 2.75
  to 3.09 rad/s; with 0.25/0.10 s to 3.94, 0.28/0.12 s to 3.41, 0.30/0.15 s to 3.26, 0.30/0.10 s to
  4.19, and 0.20/0.15 s to 3.37, where the pilot keeps part of its visual lead with the motion
  (``bench/bench_multimodal.py``).

  Why the fidelity, the size and the error (each found wanting in the sessions' benches): a cue weighed
  by w alone with margins on M only let the classical washout's pitch cue (0.49 of the rate at ωc,
  leading it by 46°) cross over at 3.55 rad/s against 3.13 for one-to-one motion, by using that lead,
  and counted its 5 % roll cue in full, though at the task's roll rates (3.8°/s RMS) it is ≈ 0.2°/s, far
  below the ≈ 3°/s rotation threshold [recalled]; pilots gain less from washed-out motion than from
  one-to-one, and less as the washout's break frequency rises (the Delft motion-filter experiments
  [recalled]). Keeping the highest crossover, not the least error, let the MPC washout's cue raise the
  identified crossover from 2.76 to 2.84 rad/s while the RMS error grew from 3.88° to 4.16°, and a
  classical washout with the roll rate 1:1 above 0.3 rad/s reach 2.85 rad/s at 4.85° RMS error: both
  dropped much of the visual lead for a cue that at the disturbance's strongest, lowest lines (0.38–0.84
  rad/s) leads the rate by 75–60° and so feeds the attitude back with the wrong sign. Dropping the lead
  in proportion to the cue (TL = (1 − w·F·|M|)·TL0) and keeping the least error made the pilot ignore
  every washout; with the lead free it uses them a little, ranked as the experiments rank them.
* the margins the rule keeps, **ours** (a control engineer's check, not from the pilot literature): a
  stable loop (Nyquist, delays exact); at every gain crossover a phase margin of at least the crossover
  law's, measured as the angle between L(jω) and −1 (0–180°: an aircraft's pitch attitude, flat below its
  phugoid, crosses unity there too, far from −1); and at every crossing of the negative real axis |L| at
  least :data:`GAIN_MARGIN_DB` from 1. The crossover law alone keeps 2.0–3.8 dB on 4/s² and on the
  Navion's bank and pitch attitudes with these delays, but little on the C172's pitch attitude (its gain
  flat near crossover, a slope of 0.5 that :func:`pilot_models.synthetic.crossover_class` takes as K/s,
  and its phase falling through −180° at 5 rad/s with |L| flat: 0.4 dB when it was taken as K, which
  rang at 4.5 rad/s in the sim, ζ ≈ 0.05); with 2 dB its crossover falls to 2.4 rad/s. The gain
  search starts where the phase peaks between ωc/4 and 4ωc, not at the phugoid's phase peak.

The canal model matters: the one of the Delft fits (Hosman's, [recalled]: ω̂/ω = τ1 s (τN s + 1)/((τ1 s +
1)(τ2 s + 1)), τ1 = 5.9 s, a neural lead τN = 0.11 s, τ2 = 0.005 s) leads the project's (a lag
τS = 0.1 s) by 22–44° at 2–4 rad/s, so motion is worth more phase there. With it, at w = 1 the lead
lifts the neuromuscular resonance (12 rad/s, ζN 0.25) to a second gain crossover with no phase margin
before the first crossover reaches its margin; the rule takes w = 0.5 and one-to-one motion raises ωc on
4/s² to 5.01 rad/s, well beyond the recalled rise (a fit would lower Km or damp the mode).

**Perception threshold** (optional, ``rate_threshold_radps``; :mod:`cueing.motion_benefit` uses the
axis's of ``vestibular.ANGULAR_RATE_THRESHOLD_RADPS``, 3.0°/s in roll [recalled]): the step feels the
canals' output through a dead zone of that half-width (times the canals' mid-band gain). The rule
designs each candidate at the dead zone's random-input describing function N (:func:`dead_zone_gain`:
the share of the time the perceived rate is above threshold) at the perceived RMS its own loop leaves
against the task's disturbance (:func:`perceived_rate_std`), a fixed point; the pilot makes up for N by
1/N on what it feels, and pays for the dead zone's distortion (:func:`dead_zone_distortion`, taken as a
noise of the felt motion's spectrum) in the error by which it ranks the candidates. A cue felt less than
a quarter of the time (:data:`MIN_THRESHOLD_GAIN`) is dropped. The made-up gain 1/N is right for the
designed RMS only: a large gust, felt nearly whole (the dead zone's gain → 1), puts 1/N of the designed
motion feedback in the loop, so the candidate's loop must also be stable, with :data:`GAIN_MARGIN_DB`, at
N = 1 (not the law's phase margin: that is for the designed RMS). Without that check the sim's bank pilot
on the Navion in moderate turbulence with the task washout (``cueing.motion_benefit.TASK_WASHOUT``),
designed at N 0.55, broke into roll oscillations of up to 67°/s when, the pitch left free, the airspeed
rose 20 % (roll rate 14.8, 10.4 and 6.5°/s RMS over 150 s, seeds 3-5); with it (N 0.53) 5.7, 6.5 and
5.5°/s, at most 17-29°/s. With the wings held level and the pitch held: 5.4-5.7°/s RMS with the check,
5.8-6.8 without, 7.1-7.6 for the same pilot without a platform and 5.3-5.7 for the crossover pilot; the
bank 1.69-1.74° RMS, 1.67-1.76, 1.85-1.92 and 1.43-1.49° (``bench/bench_multimodal.py``). Requiring the
law's phase margin there too (tried) made the pilot drop one-to-one motion on the standard task.

On the standard task (4/s², 3.2°/s of perceived rate RMS) the 3°/s threshold takes one-to-one motion's
crossover from 3.09 to 2.98 rad/s (N 0.36–0.39; no motion 2.75): the pilot keeps its visual lead and adds
a little motion feedback, where without a threshold it drops its lead; 1°/s changes nothing (N 0.76, made
up in full); at 10°/s the cue is dropped. Flown, the dead zone's gain on the run's perceived rate is the
designed N within 0.01 (``tests/pilot_models/test_multimodal.py``).

What the rule leaves out: vestibular noise as such, the otoliths (false lateral cues of a tilted cab),
the threshold's frequency dependence (one threshold for all frequencies), and any cost of a false cue
beyond not using it (the weight is one for the whole motion: the pilot cannot use the rotational channel
and ignore the tilt of the same cab). The fidelity still weighs a cue's size and phase near crossover.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.special import erfc

from pilot_models import forcing
from pilot_models.elements import ControlledElement
from pilot_models.forcing import Lines, SumOfSines
from pilot_models.lti import (
    DiscreteLTI,
    closed_loop_unstable_poles,
    discretise,
    negative_real_axis_crossings,
    pole_counts,
)
from pilot_models.synthetic import (
    CROSSOVER_RULES,
    LinearPilot,
    LinearPilotState,
    _check_dt,
    _DelayLine,
    _neuromuscular_mode,
    delay_samples,
    neighbouring_classes,
)
from pilot_models.tracking import TrackingRun, _fly
from pilot_models.vestibular import CANAL_ROLL, CanalParameters, canal_transfer_function, perception_gain

VISUAL_DELAY_S = 0.25
"""Visual delay τv (s): inside 0.2–0.3 s of the Delft multimodal fits [recalled]."""
VISUAL_DELAYS_S = (VISUAL_DELAY_S, 0.225, 0.2)
"""The visual delays (s) the pilot may fly an element with, :data:`VISUAL_DELAY_S` first, down to the
Delft fits' 0.2 s (:func:`multimodal_class_and_delay`). Ours, after McRuer's adjustment as the crossover
model makes it (a shorter pure delay where the element asks more lead, ``synthetic._delay_adjustment``):
flying the F-16's pitch attitude as K/s² at 0.25 s instead (19° and 2 dB of margin) left it ringing at
≈ 2.4 rad/s after a 5° step in the sim (pitch rate 2.65°/s RMS over 5-8 s, 1.46 over 8-15 s); as K/s at
0.225 s, the first delay that flies it, it settles within 1° 3.1 s after the step (0.92 and 0.47°/s;
at 0.2 s 1.9 s, 0.77 and 0.46°/s), as the Navion's and the C172's pitch at 0.25 s (2.9 and 2.4 s)."""
MOTION_DELAY_S = 0.15
"""Vestibular delay τm (s): inside 0.1–0.2 s of the Delft multimodal fits [recalled]."""
NEUROMUSCULAR_OMEGA_RAD_S = 12.0
"""Neuromuscular mode ωN (rad/s), the precision model's (REFERENCES.md 10–16 [recalled])."""
NEUROMUSCULAR_ZETA = 0.25
"""Neuromuscular damping ζN, the precision model's (REFERENCES.md 0.1–0.3 [recalled])."""

GAIN_MARGIN_DB = 2.0
"""Least gain margin (dB) the adaptation rule keeps at every crossing of the negative real axis (ours: the
smallest the crossover law itself gives on 4/s² and the Navion's attitudes, module doc)."""

LAG_LEFT_OUT_RAD = np.radians(5.0)
"""The most phase lag the crossover law may ask of the visual path, which makes only lead: up to this
it is left out (no equalisation; the loop keeps that much more phase margin than the law's), beyond it
the element is refused. The C172's pitch attitude at its default trim asks 1° at 4 rad/s (ours)."""

MOTION_WEIGHTS = (0.0, 0.1, 0.25, 0.5, 0.75, 1.0)
"""The weights on the learnt motion the adaptation rule tries (0: the platform ignored), module doc."""
LEAD_SHARES = (1.0, 0.75, 0.5, 0.25, 0.0)
"""The shares of its visual-only lead the adaptation rule tries with each weight on the motion."""

TASK_DISTURBANCE = forcing.disturbance_forcing(seed=0)
"""The disturbance the adaptation rule weighs the motion against (unit RMS; only its spectrum counts):
the standard disturbance forcing's (:func:`pilot_models.forcing.disturbance_forcing`)."""

THRESHOLD_ITERATIONS = 60
"""Most iterations of the threshold's describing-function fixed point (gain → loop → felt RMS → gain)."""
THRESHOLD_TOLERANCE = 1e-4
"""Change of the threshold's describing-function gain at which that fixed point is reached."""
MIN_THRESHOLD_GAIN = 0.25
"""The least threshold gain N a pilot makes up for (by 1/N on what it feels); below it the cue is dropped.
A dead zone's N on a Gaussian signal is the share of the time the signal is above its threshold, so
this is a cue felt at least a quarter of the time (ours)."""

TransferFunction = tuple[tuple[float, ...], tuple[float, ...]]
"""A continuous SISO transfer function: numerator and denominator, descending powers of s."""


def canals(parameters: CanalParameters) -> TransferFunction:
    """The canal model of :mod:`pilot_models.vestibular` with ``parameters`` (e.g. ``CANAL_PITCH``)."""
    return tuple(tuple(float(c) for c in p) for p in canal_transfer_function(parameters))


ROLL_CANALS = canals(CANAL_ROLL)
"""The project's roll canals (:data:`pilot_models.vestibular.CANAL_ROLL`), rate in, perceived rate out."""
MotionResponse = Callable[[np.ndarray], np.ndarray]
"""M(ω): the platform's angular rate over the element output's rate at the angular frequencies ω (rad/s),
complex; what the pilot has learnt of the motion it gets."""


def dead_zone_gain(threshold: float, std: float) -> float:
    """The random-input describing function of a dead zone of half-width ``threshold`` on a zero-mean
    Gaussian signal of standard deviation ``std`` (same units): N = E[x·f(x)]/σ² = erfc(δ/(√2·σ)), which
    is also the share of the time |x| > δ; 1 for no threshold, 0 for no signal (Gelb & Vander Velde's
    random-input describing function [recalled]; KBL represent indifference thresholds by it)."""
    _check_dead_zone(threshold, std)
    if threshold == 0:
        return 1.0
    return float(erfc(threshold / (np.sqrt(2) * std))) if std > 0 else 0.0


def dead_zone_distortion(threshold: float, std: float) -> float:
    """The variance of a dead zone's output left uncorrelated with its Gaussian input, over the input's
    variance σ²: (E[f²] − N²σ²)/σ² with E[f²] = 2σ²((1 + a²)Q(a) − a·ϕ(a)), a = δ/σ, Q the normal tail,
    ϕ its density (``dead_zone_gain``'s setting); 0 with no threshold or no signal."""
    _check_dead_zone(threshold, std)
    if threshold == 0 or std == 0:
        return 0.0
    a = threshold / std
    tail, density = erfc(a / np.sqrt(2)) / 2, np.exp(-(a**2) / 2) / np.sqrt(2 * np.pi)
    return float(2 * ((1 + a**2) * tail - a * density) - (2 * tail) ** 2)


def _check_dead_zone(threshold: float, std: float) -> None:
    if not (np.isfinite(threshold) and threshold >= 0 and np.isfinite(std) and std >= 0):
        raise ValueError(f"dead zone: threshold and standard deviation must be ≥ 0, got {threshold}, {std}")


def _dead_zone(x: float, threshold: float) -> float:
    """x less ``threshold`` towards 0, 0 within it."""
    return math.copysign(max(abs(x) - threshold, 0.0), x)


def no_motion(omega_rad_s: np.ndarray) -> np.ndarray:
    """M = 0: the platform stands still."""
    return np.zeros(np.shape(omega_rad_s), dtype=complex)


def one_to_one(omega_rad_s: np.ndarray) -> np.ndarray:
    """M = 1: the platform moves as the aircraft does."""
    return np.ones(np.shape(omega_rad_s), dtype=complex)


@dataclass
class MultimodalPilotState:
    """Mutable state of a ``MultimodalPilot``: the visual path's, the canals', the vestibular path's."""

    dt_s: float
    visual: LinearPilotState
    canal: DiscreteLTI
    x_canal: np.ndarray
    delay: _DelayLine
    neuromuscular: DiscreteLTI
    x_nm: np.ndarray
    perceived_threshold: float
    """The dead zone's half-width on the canals' output (perceived rad/s)."""


@dataclass(frozen=True)
class MultimodalPilot:
    """Visual path ``visual`` on the error, plus Km·e^(−τm s)·Hnms·D(Hscc) on the felt rate, D the
    perception threshold's dead zone (module doc)."""

    visual: LinearPilot
    motion_gain: float
    """Km, control per rad/s of perceived rate."""
    motion_delay_s: float = MOTION_DELAY_S
    canal: TransferFunction = ROLL_CANALS
    """Canals: angular rate in, perceived rate out (:data:`ROLL_CANALS`, ``canals(CANAL_PITCH)``)."""
    neuromuscular_omega_rad_s: float = NEUROMUSCULAR_OMEGA_RAD_S
    neuromuscular_zeta: float = NEUROMUSCULAR_ZETA
    name: str = "multimodal"
    rate_threshold_radps: float = 0.0
    """The perception threshold on the felt rate (rad/s of stimulus; 0: none): a dead zone on the canals'
    output of this times their mid-band gain (``vestibular.perception_gain``)."""
    threshold_gain: float = 1.0
    """N, the dead zone's describing-function gain at the felt motion's RMS the pilot was designed for
    (:func:`dead_zone_gain`): the describing functions (``motion_response``, ``open_loop``) carry it."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.motion_gain) and self.motion_gain >= 0):
            raise ValueError(f"multimodal pilot: motion gain must be finite and ≥ 0, got {self.motion_gain}")
        if not (np.isfinite(self.motion_delay_s) and self.motion_delay_s >= 0):
            raise ValueError(f"multimodal pilot: motion delay must be ≥ 0 s, got {self.motion_delay_s}")
        if not (np.isfinite(self.rate_threshold_radps) and self.rate_threshold_radps >= 0):
            raise ValueError(
                f"multimodal pilot: rate threshold must be ≥ 0 rad/s, got {self.rate_threshold_radps}"
            )
        if not 0 <= self.threshold_gain <= 1:
            raise ValueError(f"multimodal pilot: threshold gain must be in 0–1, got {self.threshold_gain}")

    @property
    def perceived_threshold_radps(self) -> float:
        """The dead zone's half-width on the canals' output (perceived rad/s): the threshold times the
        canals' mid-band gain."""
        return self.rate_threshold_radps * perception_gain(*self.canal)

    @property
    def visual_lead_s(self) -> float:
        """TL of the visual path (s): its numerator is (TL s + 1)·ωN²."""
        num = self.visual.num
        return float(num[0] / num[-1]) if len(num) > 1 else 0.0

    def initial_state(self, dt_s: float, seed: int = 0) -> MultimodalPilotState:
        """Fresh state at rest for the time step ``dt_s`` (s); ``seed`` seeds the visual remnant."""
        canal = discretise(self.canal, dt_s, "bilinear")  # keeps the s² zeros
        nm = discretise(_neuromuscular_mode(self.neuromuscular_omega_rad_s, self.neuromuscular_zeta), dt_s)
        return MultimodalPilotState(
            dt_s,
            self.visual.initial_state(dt_s, seed),
            canal,
            canal.initial_state(),
            _DelayLine(np.zeros(delay_samples(self.motion_delay_s, dt_s))),
            nm,
            nm.initial_state(),
            self.perceived_threshold_radps,
        )

    def step(
        self, state: MultimodalPilotState, displayed_error: float, motion_rate_radps: float, dt_s: float
    ) -> float:
        """The control for this sample from the displayed error (rad) and the platform's angular rate
        about the task axis in the sense of the element's output (rad/s); advances ``state`` in place."""
        _check_dt(state.dt_s, dt_s)
        if not np.isfinite(motion_rate_radps):
            raise ValueError(f"multimodal pilot: motion rate must be finite, got {motion_rate_radps}")
        visual = self.visual.step(state.visual, displayed_error, dt_s)
        perceived = state.canal.output(state.x_canal, motion_rate_radps)
        state.x_canal = state.canal.advance(state.x_canal, motion_rate_radps)
        # the dead zone after the delay, Km after the neuromuscular mode (the same control: the delay
        # commutes with the dead zone, the mode is linear), so the states hold what was felt whatever
        # the threshold and gain, for a redesigned pilot to take over (``continued_state``)
        w = _dead_zone(state.delay.push(perceived), state.perceived_threshold)
        vestibular = -self.motion_gain * state.neuromuscular.output(state.x_nm, w)
        state.x_nm = state.neuromuscular.advance(state.x_nm, w)
        return float(visual + vestibular)  # a float whatever type Km came in

    def continued_state(self, state: MultimodalPilotState, previous: MultimodalPilot) -> MultimodalPilotState:
        """``state``, flown by ``previous``, made this pilot's: the state it would have if it had seen the
        same errors (and remnant) and felt the same motion, so a pilot redesigned mid-run (its gains, lead
        and threshold for a new task) takes over with its histories. That is exact but for the
        neuromuscular mode after the dead zone, whose memory of what passed the old threshold decays
        by e in 0.33 s; where the motion gain was 0 the new one applies at once to what the pilot feels (a
        step in its control). ``state`` is given up. ValueError unless the two share what the histories
        depend on: time step, delays, canals, neuromuscular mode, the visual path's lag and remnant."""
        shared = ("motion_delay_s", "canal", "neuromuscular_omega_rad_s", "neuromuscular_zeta")
        differ = [name for name in shared if getattr(self, name) != getattr(previous, name)]
        for name in ("delay_s", "den", "remnant_std", "remnant_bandwidth_rad_s", "discretisation"):
            if getattr(self.visual, name) != getattr(previous.visual, name):
                differ.append(f"visual {name}")
        if differ:
            raise ValueError(
                f"multimodal pilot: cannot take over a state flown with another {', '.join(differ)}"
            )
        visual, v = state.visual, self.visual
        filt = discretise((list(v.num), list(v.den)), state.dt_s, v.discretisation)  # as initial_state's
        if not (np.array_equal(filt.a, visual.filter.a) and np.array_equal(filt.b, visual.filter.b)):
            raise ValueError("multimodal pilot: the visual path's realisation differs: cannot take over")
        ratio = self.visual.gain / previous.visual.gain  # the delay line and the filter are linear in it
        visual.delay.buffer *= ratio
        visual.filter, visual.x = filt, visual.x * ratio  # x, from the same a and b, carries over
        state.perceived_threshold = self.perceived_threshold_radps
        return state

    def motion_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """Hpm(jω): control over the felt rate ω_m (continuous; the sign of the feedback and the
        threshold's describing-function gain included)."""
        w = np.asarray(omega_rad_s, dtype=float)
        nm = _response(_neuromuscular_mode(self.neuromuscular_omega_rad_s, self.neuromuscular_zeta), w)
        return (
            -self.motion_gain
            * self.threshold_gain
            * np.exp(-1j * w * self.motion_delay_s)
            * _response(self.canal, w)
            * nm
        )

    def open_loop(
        self, element: ControlledElement, motion: MotionResponse, omega_rad_s: np.ndarray
    ) -> np.ndarray:
        """The disturbance loop Hol(jω) = (Hpv − Hpm·M·jω)·Hc (broken at the element input), continuous."""
        w = np.asarray(omega_rad_s, dtype=float)
        return self._open_loop(element.frequency_response(w), motion(w), w)

    def _open_loop(self, element: np.ndarray, motion: np.ndarray, w: np.ndarray) -> np.ndarray:
        """``open_loop`` from the element's Hc(jω) and the motion's M(jω) at ``w`` (rad/s)."""
        v = self.visual
        hpv = v.gain * np.exp(-1j * w * v.delay_s) * _response((v.num, v.den), w)
        return (hpv - self.motion_response(w) * motion * 1j * w) * element


def perceived_rate_std(
    pilot: MultimodalPilot,
    element: ControlledElement,
    motion: MotionResponse,
    disturbance: Lines | SumOfSines,
) -> float:
    """RMS (rad/s) of the canals' output, before the threshold, that ``pilot``'s loop on ``element``
    predicts against ``disturbance`` (at the element input, its own size) with the motion ``motion``:
    Hscc·M·jω·Hc/(1 + Hol) at the forcing's lines. The remnant's share is left out."""
    w = disturbance.omega_rad_s
    output = element.frequency_response(w) / (1 + pilot.open_loop(element, motion, w))
    perceived = _response(pilot.canal, w) * motion(w) * 1j * w * output * disturbance.amplitudes
    return float(np.sqrt(np.sum(np.abs(perceived) ** 2) / 2))


def _response(transfer_function: tuple, w: np.ndarray) -> np.ndarray:
    """H(jω) of a transfer function (numerator, denominator; descending powers of s) at ``w`` (rad/s)."""
    num, den = transfer_function
    return np.polyval(num, 1j * w) / np.polyval(den, 1j * w)


def _visual_path(gain: float, lead_s: float, delay_s: float, remnant_std: float) -> LinearPilot:
    nm_num, nm_den = _neuromuscular_mode(NEUROMUSCULAR_OMEGA_RAD_S, NEUROMUSCULAR_ZETA)
    return LinearPilot(
        "multimodal visual path",
        gain,
        delay_s,
        tuple(np.polymul([lead_s, 1.0], nm_num)),
        tuple(nm_den),
        remnant_std,
    )


_W = np.logspace(-3, 2.5, 3000)
"""Angular frequencies (rad/s) the rule evaluates its loops on."""


def _margin_gain(
    loops: tuple[np.ndarray, ...],
    margin_rad: float,
    element: ControlledElement,
    omega_c: float,
    stable_loops: tuple[np.ndarray, ...] = (),
) -> float:
    """The largest gain g, going up from the gain that puts the crossover of the first loop
    at its phase's peak near the crossover law's ``omega_c`` (rad/s, between ωc/4 and 4ωc), for which
    every loop g·h of ``loops`` (each h at ``_W``) on ``element`` is stable (Nyquist, delays exact),
    keeps at least ``margin_rad`` of phase margin at every gain crossover and ``GAIN_MARGIN_DB`` at every
    crossing of the negative real axis, and every loop of ``stable_loops`` is stable with that gain
    margin. The phase margin
    at a crossover is the angle between L(jω) and −1 there (0–180°): an aircraft's pitch attitude, flat
    below its phugoid, crosses unity there too, far from −1, as a stable loop's low-frequency crossing
    must."""
    w = _W
    # the element's own poles: a full airframe's position and heading, which the attitude never sees, drop
    integrators, unstable_open = pole_counts(np.linalg.eigvals(element.dominant.A))
    gain_margin = GAIN_MARGIN_DB / 20 * np.log(10)

    def keeps_margins(h: np.ndarray, margin_rad: float = margin_rad) -> Callable[[float], bool]:
        phase = np.unwrap(np.angle(h))
        negative = negative_real_axis_crossings(h)  # |L| there must stay GAIN_MARGIN_DB from 1

        def ok(log_gain: float) -> bool:
            level = log_gain + np.log(np.abs(h))
            down = np.nonzero(np.sign(level[:-1]) != np.sign(level[1:]))[0]
            if not len(down) or closed_loop_unstable_poles(np.exp(log_gain) * h, integrators, unstable_open):
                return False
            frac = level[down] / (level[down] - level[down + 1])
            at_crossing = phase[down] + frac * (phase[down + 1] - phase[down])
            margins = np.pi - np.abs((at_crossing + np.pi) % (2 * np.pi) - np.pi)
            return bool(
                np.min(margins) >= margin_rad
                and np.all(np.abs(log_gain + np.log(np.abs(h[negative]))) >= gain_margin)
            )

        return ok

    checks = [keeps_margins(h) for h in loops] + [keeps_margins(h, 0.0) for h in stable_loops]

    def check(log_gain: float) -> bool:
        return all(ok(log_gain) for ok in checks)

    flown = loops[0]
    band = (w > omega_c / 4) & (w < 4 * omega_c)
    peak = -np.log(np.abs(flown[band][np.argmax(np.unwrap(np.angle(flown))[band])]))
    if not check(peak):
        raise ValueError(
            f"multimodal pilot: on {element.name} no gain keeps a stable loop with a phase margin of "
            f"{np.degrees(margin_rad):.1f}° and a gain margin of {GAIN_MARGIN_DB:g} dB"
        )
    low, high = peak, peak + np.log(1e3)
    if check(high):
        raise ValueError(f"multimodal pilot: on {element.name} the phase margin does not fall with gain")
    for _ in range(60):
        mid = (low + high) / 2
        low, high = (mid, high) if check(mid) else (low, mid)
    return float(np.exp(low))


def motion_fidelity(motion_at_crossover: complex) -> float:
    """How far the pilot trusts a motion whose describing function at the crossover is
    ``motion_at_crossover`` (M(jωc), platform over aircraft rate): 1 − |1 − M(jωc)|, at least 0 (ours,
    module doc). 1 for one-to-one motion; |M| for a cue in phase; 0 for a cue of opposite sign, or one
    off by 60° at full size."""
    return max(0.0, 1.0 - abs(1.0 - motion_at_crossover))


def multimodal_model(
    element: ControlledElement,
    motion: MotionResponse = no_motion,
    remnant_std: float = 0.0,
    canal: TransferFunction = ROLL_CANALS,
    visual_delay_s: float = VISUAL_DELAY_S,
    motion_delay_s: float = MOTION_DELAY_S,
    rate_threshold_radps: float = 0.0,
    disturbance: Lines | SumOfSines | None = None,
) -> MultimodalPilot:
    """The multimodal pilot for ``element`` with the motion ``motion`` the pilot has learnt (module doc).

    Visual-only (``no_motion``): Kv and TL from the crossover law (Kv lower where the law leaves less
    than ``GAIN_MARGIN_DB``). With motion of fidelity F (:func:`motion_fidelity` at ωc), for each
    weight w of ``MOTION_WEIGHTS`` and share of the visual lead of ``LEAD_SHARES``: Km at w·F times the
    visual rate term, that share of the lead, then the largest gain that keeps the margins with M and
    with |M|; the pilot whose loop leaves the least error against ``TASK_DISTURBANCE`` is kept (w = 0:
    the visual path alone).
    ``canal``: the canals of the task's axis (``ROLL_CANALS``, ``canals(CANAL_PITCH)``, ...).
    ``rate_threshold_radps``: the perception threshold on the felt rate (rad/s, e.g. the axis's of
    ``vestibular.ANGULAR_RATE_THRESHOLD_RADPS``; 0: none); each candidate then feels its motion through
    the dead zone's describing-function gain N at the felt RMS its own loop leaves against
    ``disturbance`` (the task's forcing at the element input, at its size: needed with a threshold),
    found as a fixed point; it makes up for N by 1/N on what it feels, keeps its margins with N (and a
    stable loop with ``GAIN_MARGIN_DB`` at N = 1: a large gust felt whole), and ranks by an error that
    counts the dead zone's distortion; a cue felt less than ``MIN_THRESHOLD_GAIN`` of the time is
    dropped.
    ValueError where the crossover law needs more lag than ``LAG_LEFT_OUT_RAD`` (an element like K)
    or no gain gives that margin."""
    omega_c, tau_e = CROSSOVER_RULES[element.integrators]
    margin = np.pi / 2 - omega_c * tau_e
    wc = np.array([omega_c])
    rest = (
        _visual_path(1.0, 0.0, visual_delay_s, 0.0).frequency_response(wc)[0]
        * element.frequency_response(wc)[0]
    )
    lead_phase = -np.pi / 2 - omega_c * tau_e - np.angle(rest)
    lead_phase = (lead_phase + np.pi) % (2 * np.pi) - np.pi
    if -LAG_LEFT_OUT_RAD <= lead_phase < 0:  # a little lag asked: no equalisation, a little more margin
        lead_phase = 0.0
    if not 0 <= lead_phase < np.pi / 2:
        raise ValueError(
            f"multimodal pilot: element {element.name} needs {np.degrees(lead_phase):.0f}° of equalisation "
            f"at {omega_c} rad/s; the visual path makes only lead (0–90°)"
        )
    lead0 = float(np.tan(lead_phase) / omega_c)
    at_crossover = complex(motion(wc)[0])
    fidelity = motion_fidelity(at_crossover)
    canal_gain = abs(_response(canal, wc)[0])
    hc, m = element.frequency_response(_W), motion(_W)

    if rate_threshold_radps > 0 and disturbance is None:
        raise ValueError(
            "multimodal pilot: a perception threshold needs the task's disturbance to size the motion"
        )

    def scaled(weight: float, lead_share: float, threshold_gain: float) -> MultimodalPilot:
        """The pilot using the motion with weight ``weight`` (0–1) and ``lead_share`` of its visual lead,
        its gain on what it feels raised by 1/N for the threshold's gain N = ``threshold_gain``; its
        overall gain the largest that keeps the margins of its describing function."""
        visual = _visual_path(1.0, lead_share * lead0, visual_delay_s, remnant_std)
        unit = MultimodalPilot(
            visual, weight * lead0 / canal_gain / threshold_gain, motion_delay_s, canal,
            rate_threshold_radps=rate_threshold_radps, threshold_gain=threshold_gain,
        )  # fmt: skip
        loops = (unit._open_loop(hc, m, _W), unit._open_loop(hc, np.abs(m).astype(complex), _W))
        large = dataclasses.replace(unit, threshold_gain=1.0)  # every felt rate far above the threshold
        large_loops = () if threshold_gain == 1.0 else (large._open_loop(hc, m, _W),)
        gain = _margin_gain(loops, margin, element, omega_c, large_loops)
        return dataclasses.replace(
            unit, visual=dataclasses.replace(visual, gain=gain), motion_gain=unit.motion_gain * gain
        )

    def design(weight: float, lead_share: float) -> MultimodalPilot:
        """``scaled`` at the threshold gain its own loop's felt motion gives (the fixed point)."""
        pilot = scaled(weight, lead_share, 1.0)
        if rate_threshold_radps == 0 or weight == 0:
            return pilot
        for _ in range(THRESHOLD_ITERATIONS):
            std = perceived_rate_std(pilot, element, motion, forcing_)
            n = dead_zone_gain(pilot.perceived_threshold_radps, std)
            if n < MIN_THRESHOLD_GAIN:
                raise ValueError(f"multimodal pilot: the motion is felt with a threshold gain of {n:.3g}")
            if abs(n - pilot.threshold_gain) < THRESHOLD_TOLERANCE:
                return pilot
            pilot = scaled(weight, lead_share, n)
        raise ValueError(
            f"multimodal pilot: the threshold's gain found no fixed point in {THRESHOLD_ITERATIONS} steps"
        )

    forcing_ = disturbance or TASK_DISTURBANCE
    lines = forcing_.omega_rad_s
    element_at_lines = element.frequency_response(lines)

    def error_variance(pilot: MultimodalPilot) -> float:
        """The error's variance the pilot's loop leaves against the disturbance at the element input, with
        the threshold's distortion (``dead_zone_distortion``) taken as a noise of the felt motion's
        spectrum at the dead zone's output."""
        sensitivity = element_at_lines / (1 + pilot.open_loop(element, motion, lines))
        variance = np.sum(np.abs(sensitivity * forcing_.amplitudes) ** 2) / 2
        if pilot.rate_threshold_radps > 0 and pilot.motion_gain > 0:
            std = perceived_rate_std(pilot, element, motion, forcing_)
            share = np.sqrt(dead_zone_distortion(pilot.perceived_threshold_radps, std)) / pilot.threshold_gain
            # the noise, share × the perceived rate at each line, through the vestibular path after the
            # canals (Hpm/(N·Hscc)): the canals' response cancels, Hpm·M·jω·y·share
            felt = (
                pilot.motion_response(lines) * motion(lines) * 1j * lines * sensitivity * forcing_.amplitudes
            )
            variance += np.sum(np.abs(sensitivity * felt * share) ** 2) / 2
        return float(variance)

    best = design(0.0, 1.0)
    if fidelity > 0:
        least = error_variance(best)
        for weight, lead_share in itertools.product(MOTION_WEIGHTS[1:], LEAD_SHARES):
            try:
                candidate = design(weight * fidelity, lead_share)
            except ValueError:  # no gain keeps the margins with this use of this motion
                continue
            if (error := error_variance(candidate)) < least:
                best, least = candidate, error
    return best


def multimodal_class_and_delay(
    element: ControlledElement, canal: TransferFunction = ROLL_CANALS
) -> tuple[ControlledElement, float]:
    """``element`` with the class whose crossover law the visual path can fly, and the visual delay τv (s)
    it flies it with: its own class at the first delay of :data:`VISUAL_DELAYS_S` that leaves a gain with
    the margins, else the other class either side of its gain slope
    (:func:`pilot_models.synthetic.neighbouring_classes`: McRuer's adjustment, ωc falls where the element
    needs more lead than the pilot gives), at the first delay that does. The F-16's pitch attitude (a
    slope of 1.69, taken as K/s by the crossover model with 52° of its lead) leaves no gain at K/s's 28°
    and 2 dB with τv 0.25 s; with 0.225 s it does. ``element`` as it is at :data:`VISUAL_DELAY_S` where
    no class can be flown (``multimodal_model`` then says why)."""
    classes = (element.integrators, *(k for k in neighbouring_classes(element) if k != element.integrators))
    for integrators, delay_s in itertools.product(classes, VISUAL_DELAYS_S):
        candidate = dataclasses.replace(element, integrators=integrators)
        try:
            multimodal_model(candidate, no_motion, canal=canal, visual_delay_s=delay_s)
        except ValueError:
            continue
        return candidate, delay_s
    return element, VISUAL_DELAY_S


def run_with_motion(
    pilot: MultimodalPilot,
    element: ControlledElement,
    disturbance: SumOfSines,
    platform: Callable[[float], float],
    target: SumOfSines | None = None,
    seed: int = 0,
    run_in_s: float = 5.0,
) -> tuple[TrackingRun, np.ndarray]:
    """A compensatory task (``tracking``'s loop) flown by ``pilot`` feeling the motion ``platform`` gives:
    ``platform(ẏ)`` is called once a sample with the element output's rate (rad/s, the backward
    difference of y over one sample: half a sample late) and returns the platform's angular rate about
    the task axis (rad/s), which the pilot feels the same sample. Returns the run and the platform's rates
    over its measurement window."""
    state = pilot.initial_state(element.dt_s, seed)
    felt: list[float] = []
    last = [0.0]

    def step(ft: float, y: float, dt: float) -> float:
        rate = platform((y - last[0]) / dt)
        last[0] = y
        felt.append(rate)
        return pilot.step(state, ft - y, rate, dt)

    run = _fly(step, element, target, disturbance, run_in_s, None)
    return run, np.asarray(felt[len(felt) - len(run.t_s) :])
