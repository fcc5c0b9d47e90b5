"""A synthetic pilot's gain adapted to the airspeed: the crossover law's gain kept as the speed changes.

A pilot keeps the crossover frequency of the loop it closes and adjusts its gain to the controlled
element's (McRuer's adjustment rule, the crossover law's ``Kp``). A synthetic pilot's model is designed
on the attitude element linearised at the run's trim; away from that speed the element's gain at the
design crossover changes with the dynamic pressure: on the Navion's bank, 1.36 times the trim's at 1.25
times its speed and 0.74 times at 0.8; on the F-16's bank 2.17 times at 1.4 times its speed
(``tests/simulator/test_speed_schedule.py``). Unadapted, the loop's crossover and margins move with it:
the Navion's bank-and-altitude hold at the trim throttle in moderate turbulence (the multimodal pilot,
seed 4, ``bench/bench_multimodal.py``) wandered over 44-76 m/s against its trim's 54, and its loops broke
into a roll and pitch oscillation (roll rate 15.4°/s RMS, up to 83°/s); adapted, 5.7°/s RMS, up to 20.3.
Only the gain adapts, not the lead: the loop's phase at crossover still moves with the speed (the
Navion's bank margin 21° at the trim, 25° at 1.23 times its speed). On the C172's pitch, whose gain
slope near crossover is about 0.5 (so ωc moves by twice the gain's error), the schedule over-corrects a
little: flown at 1.17 times its trim's speed, the pitch loop crossed over at 2.45 rad/s adapted and 2.79
at the trim's gain, against 2.58 at the trim (ad hoc, a pitch-hold with the autothrottle at 56 m/s CAS).
Where the element's gain has a feature near the pilot's crossover, its gain at one frequency does not
keep the crossover: the F-16's bank response carries its dutch roll at 2-3.5 rad/s, which moves with the
speed (at 0.8 times the trim's speed its gain over the trim's is 0.54 at 2.5 rad/s, 0.77 at 3 and 0.84
at 3.5), and the OCM's and the multimodal pilot's loops cross over there, and flat (the multimodal's
|L| 0.8-1.1 from 3 to 5 rad/s). Flown at 0.80 times the speed, the OCM adapted crossed over at 3.35
rad/s against 2.72 at the trim (1.94 at the trim's gain), the multimodal pilot (no platform) at 2.52
against 3.49 (1.90); at 1.14 times the multimodal pilot at 3.03 (4.52). On the Navion, and the OCM on
the F-16 at 1.14 times, both keep it (``tests/simulator/test_speed_schedule.py``). The element's gain
averaged over an octave either side of the crossover (tried) kept the loop's gain over that band better
but moved the crossover where the one frequency keeps it: the crossover model's on the F-16's bank at
0.8 times the speed to 4.31 rad/s from 4.00, on the Navion's at 1.17 times to 4.08 (linear).
The gain keeps the crossover, not the margin: flown at 0.80 times its speed the F-16's pitch loop kept
its crossover (4.06 rad/s against 4.05, the OCM's 2.79 against 2.78) and lost 8° and 17° of phase
margin (14° and 15° left).

:func:`speed_schedule` trims the aircraft as the run's trim was (its flight condition, at other true
airspeeds: ``SPEED_FACTORS`` times the trim's; beyond what the engine holds there, in a descent at up to
``DESCENT_LIMIT_RAD`` more) and takes the element's gain at the design crossover at each. The pilot's
stick is scaled by the trim's gain over the gain at the dynamic pressure now (interpolated in log q̄,
held at the ends of the schedule), q̄ low-passed over ``ADAPTATION_TIME_S`` (a pilot adapts over seconds,
not to each gust's q̄). Where the element's gain also depends on the power (a tail in the slipstream),
the schedule carries each trim's control dynamic pressure ratio
(:func:`simulator.airframe.control_dynamic_pressure_ratio`), so the pilot scales its stick by that ratio at
the schedule's trim over the ratio now. The outer loops' gains (altitude, heading, localiser) follow the
true airspeed, low-passed the same way, as the multi-loop rule sets them for a crossover kept
(:meth:`simulator.synthetic_pilot.SyntheticPilot._set_outer_gains`).
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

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


@dataclass(frozen=True)
class SpeedSchedule:
    """The attitude element's gain at the design crossover and the control dynamic pressure ratio over
    the natural logarithm of the dynamic pressure (Pa) of the schedule's trims, ascending;
    ``trim_qbar_pa`` the run's trim's."""

    log_qbar: tuple[float, ...]
    gain_ratio: tuple[float, ...]
    """The element's gain at each trim over its gain at the run's trim, at the design crossover."""
    control_pressure_ratio: tuple[float, ...]
    trim_qbar_pa: float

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

    def trim_pressure_ratio(self, qbar_pa: float) -> float:
        """The control dynamic pressure ratio of the schedule's trims at ``qbar_pa`` (Pa)."""
        return self._at(self.control_pressure_ratio, qbar_pa)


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
    element_gain: Callable[[TrimResult], float],
    factors: tuple[float, ...] = SPEED_FACTORS,
) -> SpeedSchedule:
    """The schedule of ``element_gain`` (the attitude element's gain at the design crossover, linearised
    at a trim) over the trims of :func:`schedule_trims`; ``factors`` (1.0,): a fixed gain, the run's
    trim's at every speed."""
    trims = schedule_trims(model, run_trim, factors)
    gains = [element_gain(t) for t in trims]
    outputs = [airframe.outputs(model, t.state, t.controls) for t in trims]
    trim_gain = gains[trims.index(run_trim)]
    return SpeedSchedule(
        tuple(math.log(o.qbar_pa) for o in outputs),
        tuple(g / trim_gain for g in gains),
        tuple(airframe.control_dynamic_pressure_ratio(model, o) for o in outputs),
        outputs[trims.index(run_trim)].qbar_pa,
    )
