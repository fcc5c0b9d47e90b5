"""A synthetic pilot adapted to the airspeed: the crossover law's gain and phase kept as the speed changes.

A pilot keeps the crossover frequency of the loop it closes and adjusts its gain and its lead to the
controlled element (McRuer's adjustment rules: the crossover law's ``Kp``, and lead where the element has
more lag near crossover). A synthetic pilot's model is designed on the attitude element linearised at the
run's trim; away from that speed the element's gain at the design crossover changes with the dynamic
pressure: on the Navion's bank, 1.36 times the trim's at 1.25 times its speed and 0.74 times at 0.8; on
the F-16's bank 2.17 times at 1.4 times its speed (``tests/simulator/test_speed_schedule.py``), and its
phase there moves too. Unadapted, the loop's crossover and margins move with them: the Navion's
bank-and-altitude hold at the trim throttle in moderate turbulence (the multimodal pilot, seed 4,
``bench/bench_multimodal.py``) wandered over 44-76 m/s against its trim's 54, and its loops broke into a
roll and pitch oscillation (roll rate 15.4°/s RMS, up to 83°/s); adapted, 5.65°/s RMS, up to 19.9
(5.70, up to 20.3, with the gain alone adapted).

**The gain** keeps the crossover. **The lead or lag** (:class:`PhaseCorrector`, unit gain at the
crossover, so it leaves the gain's schedule alone) keeps the phase there: the pilot adds the phase the
element has lost against the trim's (a lead; a lag where it has gained), up to
``MAX_PHASE_CORRECTION_RAD``. With the gain alone the margin moved with the speed: flown at 0.80 times
its speed the F-16's pitch loop kept its crossover (4.06 rad/s against 4.05 at the trim) but lost 8° of
phase margin, 17° with the OCM (22° to 14°, 31° to 15°), and the Navion's bank at 1.23 times its speed
gained 4°. With the lead the nine flown cases of the test keep their margin within 2.1° (F-16 pitch
21.9° at the trim, 22.3° adapted; OCM 31.5° and 33.6°; Navion's bank 21.1° and 21.2°), their crossover
within 1.1 %. On the C172's pitch, whose gain slope near crossover is about 0.5 (so ωc moves by twice the
gain's error), the schedule over-corrects a little: flown at 1.18 times its trim's speed (a pitch-hold
with the autothrottle at 56 m/s CAS), the crossover model's pitch loop crossed over at 2.45 rad/s
adapted and 2.79 at the trim's gain, against 2.58 at the trim (the OCM 3.51 and 3.77 against 3.57, the
multimodal pilot 2.19 and 2.61 against 2.34).

Where the element has a feature near the pilot's crossover, its response at one frequency does not keep
the crossover: the F-16's bank response carries its dutch roll at 2-3.5 rad/s, which moves with the
speed (at 0.8 times the trim's speed its gain over the trim's is 0.54 at 2.5 rad/s, 0.77 at 3 and 0.84
at 3.5), and the OCM's and the multimodal pilot's loops cross over there, and flat (the multimodal's
|L| 0.8-1.1 from 3 to 5 rad/s). Flown at 0.80 times the speed, the OCM adapted crossed over at 2.51
rad/s with 9° of margin, against 2.72 rad/s and 19° at the trim (1.94 and 23° at the trim's gain; 3.35
and 13° with the gain alone adapted: there the element's phase at 2.69 rad/s leads the trim's by 14°, and
the lag that takes it back takes the margin down), the multimodal pilot (no platform) at 2.60 against
3.49 (1.90; the gain alone 2.52); at 1.14 times the speed the multimodal pilot at 3.04 (4.52). On the
Navion, and the OCM on the F-16 at 1.14 times, both keep it (``tests/simulator/test_speed_schedule.py``).
The element's gain averaged over an octave either side of the crossover (tried, gain alone) kept the
loop's gain over that band better but moved the crossover where the one frequency keeps it: the
crossover model's on the F-16's bank at 0.8 times the speed to 4.31 rad/s from 4.00, on the Navion's at
1.17 times to 4.08 (linear).

:func:`speed_schedule` trims the aircraft as the run's trim was (its flight condition, at other true
airspeeds: ``SPEED_FACTORS`` times the trim's; beyond what the engine holds there, in a descent at up to
``DESCENT_LIMIT_RAD`` more) and takes the element's gain and phase at the design crossover at each. The
pilot's stick goes through the lead or lag for the phase lost at the dynamic pressure now and is scaled
by the trim's gain over the gain there (both interpolated in log q̄, held at the ends of the schedule),
q̄ low-passed over ``ADAPTATION_TIME_S`` (a pilot adapts over seconds, not to each gust's q̄). Where the
element's gain also depends on the power (a tail in the slipstream), the schedule carries each trim's
control dynamic pressure ratio (:func:`simulator.airframe.control_dynamic_pressure_ratio`), so the pilot
scales its stick by that ratio at the schedule's trim over the ratio now. The outer loops' gains
(altitude, heading, localiser) follow the true airspeed, low-passed the same way, as the multi-loop rule
sets them for a crossover kept (:meth:`simulator.synthetic_pilot.SyntheticPilot._set_outer_gains`).
"""

from __future__ import annotations

import bisect
import cmath
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from simulator import airframe
from simulator.aircraft import AircraftModel
from simulator.trim import FlightCondition, TrimError, TrimResult, trim

SPEED_FACTORS = (0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.4, 1.6)
"""True airspeeds of the schedule's trims, times the run's trim's (those the aircraft cannot be trimmed
at, below its stall or above its dive, are left out)."""

DESCENT_STEP_RAD = math.radians(3.0)
DESCENT_LIMIT_RAD = math.radians(15.0)
"""A speed the engine cannot hold in the run's flight condition is trimmed in a steeper descent, in steps
of ``DESCENT_STEP_RAD`` down to ``DESCENT_LIMIT_RAD`` below the run's flight-path angle."""

ADAPTATION_TIME_S = 3.0
"""Time constant (s) of the low-pass on the dynamic pressure and airspeed the pilot's gains follow (ours:
a few seconds, as a pilot re-adapts; it passes the slow part of the turbulence's q̄, which does move the
element's gain, the longitudinal gust's spectrum breaking at V/L_u, 0.1 rad/s on the Navion at 1000 m,
and cuts its quick part)."""


MAX_PHASE_CORRECTION_RAD = math.radians(30.0)
"""Most phase (rad) the pilot's lead or lag adds at the crossover for the speed (ours: McRuer's adjustment
rules let a pilot make lead, at a cost in workload; a third of the 90° of a whole lead)."""


@dataclass(frozen=True)
class SpeedSchedule:
    """The attitude element's response at the design crossover ``crossover_rad_s`` (rad/s), as its gain
    and phase against the run's trim's, and the control dynamic pressure ratio, over the natural
    logarithm of the dynamic pressure (Pa) of the schedule's trims, ascending; ``trim_qbar_pa`` the run's
    trim's."""

    log_qbar: tuple[float, ...]
    gain_ratio: tuple[float, ...]
    """The element's gain at each trim over its gain at the run's trim, at the design crossover."""
    phase_change_rad: tuple[float, ...]
    """The element's phase at each trim less its phase at the run's trim, at the design crossover (rad,
    within ±π)."""
    control_pressure_ratio: tuple[float, ...]
    trim_qbar_pa: float
    crossover_rad_s: float

    def _at(self, values: tuple[float, ...], qbar_pa: float) -> float:
        """``values`` interpolated at ``qbar_pa`` (Pa) in log q̄, held beyond the schedule's ends (floats
        and a bisection: it runs in the loop's tick)."""
        x, xs = math.log(max(qbar_pa, 1e-9)), self.log_qbar
        if x <= xs[0]:
            return values[0]
        if x >= xs[-1]:
            return values[-1]
        i = bisect.bisect_right(xs, x)
        share = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
        return values[i - 1] + share * (values[i] - values[i - 1])

    def stick_scale(self, qbar_pa: float) -> float:
        """The factor on the pilot's stick at dynamic pressure ``qbar_pa`` (Pa): the trim's gain over the
        gain there (1 at the trim's q̄)."""
        return 1.0 / self._at(self.gain_ratio, qbar_pa)

    def phase_correction_rad(self, qbar_pa: float) -> float:
        """The phase (rad, at the crossover; > 0 a lead) the pilot adds at dynamic pressure ``qbar_pa``
        (Pa): the element's phase lost against the trim's, within ±``MAX_PHASE_CORRECTION_RAD``."""
        correction = -self._at(self.phase_change_rad, qbar_pa)
        return max(-MAX_PHASE_CORRECTION_RAD, min(MAX_PHASE_CORRECTION_RAD, correction))

    def trim_pressure_ratio(self, qbar_pa: float) -> float:
        """The control dynamic pressure ratio of the schedule's trims at ``qbar_pa`` (Pa)."""
        return self._at(self.control_pressure_ratio, qbar_pa)


class PhaseCorrector:
    """The pilot's lead or lag for the speed: C(s) = (T1 s + 1)/(√a·(T2 s + 1)), T1 = a·T2, placed so its
    phase peaks at the crossover ωc (T2 = 1/(ωc√a)) with unit gain there, a = (1 + sin φ)/(1 − sin φ)
    for the phase φ asked for; stepped as y = (a·u + (1 − a)·x)/√a, x a first-order low-pass of u over
    T2 (exact for a step's constant input; y takes x's mean over the step, which its half-sample lag
    needs), so φ and ωc may change from one tick to the next. φ = 0 is the identity."""

    def __init__(self) -> None:
        self.x = 0.0

    @staticmethod
    def ratio(phase_rad: float) -> float:
        """a = T1/T2 for the phase ``phase_rad`` (rad, |φ| < π/2) at the peak: (1 + sin φ)/(1 − sin φ)."""
        sine = math.sin(phase_rad)
        return (1.0 + sine) / (1.0 - sine)

    @staticmethod
    def frequency_response(phase_rad: float, crossover_rad_s: float, omega_rad_s: np.ndarray) -> np.ndarray:
        """C(jω) of the continuous corrector for ``phase_rad`` (rad) at ``crossover_rad_s`` (rad/s)."""
        a = PhaseCorrector.ratio(phase_rad)
        t2 = 1.0 / (crossover_rad_s * math.sqrt(a))
        s = 1j * np.asarray(omega_rad_s, dtype=float)
        return (a * t2 * s + 1.0) / (math.sqrt(a) * (t2 * s + 1.0))

    def step(self, u: float, phase_rad: float, crossover_rad_s: float, dt_s: float) -> float:
        """The corrected ``u`` for this tick; ``phase_rad`` (rad, |φ| < π/2) at ``crossover_rad_s``
        (rad/s), time step ``dt_s`` (s)."""
        a = self.ratio(phase_rad)
        root = math.sqrt(a)
        before = self.x
        self.x += (1.0 - math.exp(-dt_s * crossover_rad_s * root)) * (u - before)
        return (a * u + (1.0 - a) * 0.5 * (before + self.x)) / root


def schedule_trims(
    model: AircraftModel, run_trim: TrimResult, factors: tuple[float, ...] = SPEED_FACTORS
) -> list[TrimResult]:
    """The run's trim and the trims at the other ``factors`` times its speed (module doc), ascending."""
    base = run_trim.condition or FlightCondition(-run_trim.state[2], math.hypot(*run_trim.state[3:6]))
    trims = []
    for factor in factors:
        if factor == 1.0:
            trims.append(run_trim)
            continue
        gamma = base.gamma_rad
        while gamma >= base.gamma_rad - DESCENT_LIMIT_RAD:
            condition = dataclasses.replace(base, tas_mps=factor * base.tas_mps, gamma_rad=gamma)
            try:
                trims.append(trim(model, condition))
                break
            except TrimError as error:  # only a lack of thrust is helped by descending
                if factor < 1.0 or "throttle would exceed 1" not in str(error):
                    break
                gamma -= DESCENT_STEP_RAD
    return trims


def speed_schedule(
    model: AircraftModel,
    run_trim: TrimResult,
    element_response: Callable[[float, TrimResult], complex],
    crossover_rad_s: float,
    factors: tuple[float, ...] = SPEED_FACTORS,
) -> SpeedSchedule:
    """The schedule of ``element_response`` (the attitude element's response at a frequency in rad/s,
    linearised at a trim) at the design crossover ``crossover_rad_s`` (rad/s), over the trims of
    :func:`schedule_trims`; ``factors`` (1.0,): the run's trim's gain and phase at every speed."""
    trims = schedule_trims(model, run_trim, factors)
    responses = [element_response(crossover_rad_s, t) for t in trims]
    outputs = [airframe.outputs(model, t.state, t.controls) for t in trims]
    at_trim = responses[trims.index(run_trim)]
    return SpeedSchedule(
        tuple(math.log(o.qbar_pa) for o in outputs),
        tuple(abs(r) / abs(at_trim) for r in responses),
        tuple(cmath.phase(r / at_trim) for r in responses),
        tuple(airframe.control_dynamic_pressure_ratio(model, o) for o in outputs),
        outputs[trims.index(run_trim)].qbar_pa,
        crossover_rad_s,
    )
