"""A variable-stability aircraft: the short period degraded by feeding α and q back to the elevator.

In-flight simulators (the NT-33 and Calspan's Learjet of the Neal–Smith and LAHOS series) degrade an
aircraft's short period the way this module does: a feedback δe += kα·(α − α_trim) + kq·(q − q_trim)
around the bare airframe, so that the pilot flies the degraded aircraft and not the real one. The gains
put the short period where ``flightloop hq --sp-damping-scale`` puts it (:func:`simulator.hq_command.
scale_short_period_damping`): its damping ratio times the scale at the same natural frequency, on the
short-term pitch model (constant speed) about the run's trim. With a single input the closed loop's
characteristic equation is 1 = kα·Gα(s) + kq·Gq(s) (G: α and q over the elevator command), linear in the
gains: one complex equation at the target root, solved exactly for the two real gains. The feedback
acts on the controls the airframe gets, after the pilot's and the autopilot's (it is the aircraft), and
is what the published State's controls carry; a synthetic pilot adjusts itself to the bare aircraft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import msgspec
import numpy as np

from simulator.aircraft import AircraftModel
from simulator.messages import Controls, State
from simulator.trim import TrimResult

MAX_SP_DAMPING_SCALE = 3.0
"""Largest damping scale taken (0 gives an undamped short period; the damping must stay below 1)."""
MIN_SPEED_MPS = 5.0
"""Slowest start the feedback is designed about, m/s (a start on the ground has no short period)."""


@dataclass(frozen=True)
class ShortPeriodFeedback:
    """δe += k_alpha·(α − alpha_trim) + k_q·(q − q_trim) (rad per rad, rad per rad/s); the short period
    it gives (``target``, rad/s, Im > 0) and the bare one (``bare``)."""

    k_alpha: float
    k_q: float
    alpha_trim_rad: float
    q_trim_radps: float
    bare: complex
    target: complex

    def apply(self, controls: Controls, state: State) -> Controls:
        """``controls`` with the feedback added to the elevator, from ``state``'s α and body q."""
        extra = self.k_alpha * (state.alpha_rad - self.alpha_trim_rad) + self.k_q * (
            state.omega_body_radps[1] - self.q_trim_radps
        )
        return msgspec.structs.replace(controls, elevator_rad=controls.elevator_rad + extra)


def short_period_feedback(model: AircraftModel, trim: TrimResult, scale: float) -> ShortPeriodFeedback:
    """The feedback that scales the short period's damping ratio by ``scale`` at its natural frequency
    about ``trim``; ValueError for a start on the ground, an aircraft with no oscillatory short period
    there or a damping that would leave (−1, 1)."""
    from simulator.hq_command import scale_short_period_damping, short_term_pitch
    from simulator.linearise import linearise

    speed_mps = math.hypot(*trim.state[3:6])
    if speed_mps < MIN_SPEED_MPS:
        raise ValueError(
            f"short-period damping scale {scale:g}: the feedback is designed about a trim in flight; this "
            f"start moves at {speed_mps:.1f} m/s (on the ground)"
        )
    short = short_term_pitch(linearise(model, trim, "stability"))
    _, bare = scale_short_period_damping(short, 1.0)
    _, target = scale_short_period_damping(short, scale)
    n = short.a.shape[0]
    x = np.linalg.solve(target * np.eye(n) - short.a, short.b[:, 0])  # (sI − A)⁻¹ B at the target root
    g_alpha, g_q = x[short.states.index("alpha")], x[short.states.index("q")]
    rows = np.array([[g_alpha.real, g_q.real], [g_alpha.imag, g_q.imag]])
    k_alpha, k_q = np.linalg.solve(rows, [1.0, 0.0])
    return ShortPeriodFeedback(
        float(k_alpha), float(k_q), trim.alpha_rad, float(trim.state[11]), complex(bare), complex(target)
    )
