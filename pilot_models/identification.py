"""Identification of the pilot and the open loop at the forcing frequencies of a tracking run.

(Pursuit runs, where the pilot has a target path beside the error path: ``identify_pursuit``.)

Fourier coefficients over exactly the measurement time T put each forcing sine in one bin. For a
compensatory task with the disturbance at the element input and the target on the error (the forcing
frequencies of the two sets are distinct):

* at disturbance frequencies (no target power): Hp = U/E and Hol = −U/(U + Fd) = −U/Ut;
* at target frequencies (no disturbance power): Hp = U/E and Hol = Y/E.

With one realisation these ratios are the instrumental-variable estimates with the forcing as instrument
(the cross-spectra with the forcing divided). Remnant power at the forcing frequencies biases them; its
share is small where the forcing dominates, which is why the forcing concentrates power in few bins.
Crossover: where |Hol| passes 1, interpolated linearly in log|H| against log ω between the excited
frequencies; phase margin from the unwrapped phase interpolated the same way; effective delay by least
squares on the phase of the crossover model ωc e^(−jωτe)/(jω) over [ωc/2, 2ωc].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pilot_models.forcing import SumOfSines


@dataclass(frozen=True)
class FrequencyResponse:
    """Complex response at angular frequencies (rad/s), sorted by frequency."""

    omega_rad_s: np.ndarray
    values: np.ndarray

    @property
    def gain_db(self) -> np.ndarray:
        """20 log10 |H|."""
        return 20 * np.log10(np.abs(self.values))

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase (deg), starting in (−180°, 180°]."""
        return np.degrees(np.unwrap(np.angle(self.values)))


@dataclass(frozen=True)
class Identification:
    """Pilot describing function and open loop at the forcing frequencies."""

    pilot: FrequencyResponse
    open_loop: FrequencyResponse


@dataclass(frozen=True)
class CrossoverFigures:
    """Crossover frequency ωc (rad/s), phase margin (deg) and effective delay τe (s)."""

    omega_c_rad_s: float
    phase_margin_deg: float
    tau_e_s: float


def fourier_at(x: np.ndarray, multiples: tuple[int, ...]) -> np.ndarray:
    """Fourier coefficients of ``x`` (one measurement time of samples) at the bins ``multiples``."""
    x = np.asarray(x, dtype=float)
    return np.fft.rfft(x)[np.asarray(multiples)]


def identify_compensatory(
    error: np.ndarray,
    control: np.ndarray,
    element_input: np.ndarray,
    output: np.ndarray,
    target: SumOfSines | None = None,
    disturbance: SumOfSines | None = None,
) -> Identification:
    """Hp and Hol from the histories of one compensatory run (exactly one measurement time long)."""
    parts = []
    if disturbance is not None:
        m = disturbance.multiples
        e_, u_, ut_ = (fourier_at(s, m) for s in (error, control, element_input))
        parts.append((disturbance.omega_rad_s, u_ / e_, -u_ / ut_))
    if target is not None:
        m = target.multiples
        e_, u_, y_ = (fourier_at(s, m) for s in (error, control, output))
        parts.append((target.omega_rad_s, u_ / e_, y_ / e_))
    if not parts:
        raise ValueError("identification needs the target or the disturbance forcing of the run")
    omega = np.concatenate([p[0] for p in parts])
    order = np.argsort(omega)
    hp = np.concatenate([p[1] for p in parts])[order]
    hol = np.concatenate([p[2] for p in parts])[order]
    return Identification(FrequencyResponse(omega[order], hp), FrequencyResponse(omega[order], hol))


def crossover(open_loop: FrequencyResponse, near_rad_s: float | None = None) -> CrossoverFigures:
    """ωc, phase margin and τe of an identified open loop at its first gain crossover (|Hol| passing 1
    going down), or with ``near_rad_s`` (rad/s) at the one nearest that frequency in log: an aircraft's
    pitch attitude loop, flat between its phugoid and its short period, may pass 1 there too, below the
    crossover the pilot closes (the F-16's at 0.73 rad/s, flown, where the pilot's is at 3.9); ValueError
    if |Hol| never passes 1."""
    w, h = open_loop.omega_rad_s, open_loop.values
    mag = np.log(np.abs(h))
    phase = np.unwrap(np.angle(h))
    # the branch of the unwrapped phase nearest the crossover model's −90° at low frequency
    phase -= 2 * np.pi * np.round((phase[0] + np.pi / 2) / (2 * np.pi))
    down = np.nonzero((mag[:-1] >= 0) & (mag[1:] < 0))[0]
    if not len(down):
        raise ValueError(
            f"open loop gain does not pass 1 between {w[0]:.3g} and {w[-1]:.3g} rad/s "
            f"(|Hol| from {np.exp(mag[0]):.3g} to {np.exp(mag[-1]):.3g})"
        )
    lw = np.log(w)
    fractions = mag[down] / (mag[down] - mag[down + 1])
    crossings = lw[down] + fractions * (lw[down + 1] - lw[down])
    k = 0 if near_rad_s is None else int(np.argmin(np.abs(crossings - np.log(near_rad_s))))
    i, frac = down[k], fractions[k]
    omega_c = float(np.exp(crossings[k]))
    phase_c = phase[i] + frac * (phase[i + 1] - phase[i])
    band = (w >= omega_c / 2) & (w <= 2 * omega_c)
    if band.sum() < 2:
        raise ValueError(
            f"fewer than two forcing frequencies within [ωc/2, 2ωc] around ωc = {omega_c:.3g} rad/s"
        )
    wb, residual = w[band], phase[band] + np.pi / 2
    tau_e = float(-np.sum(wb * residual) / np.sum(wb**2))
    return CrossoverFigures(omega_c, float(np.degrees(np.pi + phase_c)), tau_e)


@dataclass(frozen=True)
class PursuitIdentification:
    """A pursuit pilot's two paths: the error path Yp,e at the disturbance frequencies and the target
    path Yp,t at the target frequencies."""

    feedback: FrequencyResponse
    feedforward: FrequencyResponse


def interpolate(response: FrequencyResponse, omega_rad_s: np.ndarray) -> np.ndarray:
    """The response at ``omega_rad_s``, log-magnitude and unwrapped phase interpolated linearly in log ω
    (held at the end values outside the measured range)."""
    lw = np.log(response.omega_rad_s)
    mag = np.interp(np.log(omega_rad_s), lw, np.log(np.abs(response.values)))
    phase = np.interp(np.log(omega_rad_s), lw, np.unwrap(np.angle(response.values)))
    return np.exp(mag + 1j * phase)


def identify_pursuit(
    error: np.ndarray,
    control: np.ndarray,
    target_signal: np.ndarray,
    target: SumOfSines,
    disturbance: SumOfSines,
) -> PursuitIdentification:
    """Yp,e and Yp,t of a pursuit run, u = Yp,t·ft + Yp,e·e, from its histories (one measurement time).

    At the disturbance frequencies the target has no power, so Yp,e = U/E there. At the target
    frequencies U = Yp,t·Ft + Yp,e·E has two unknowns: Yp,e is interpolated there from the disturbance
    frequencies (``interpolate``; the TU Delft sets interleave, so the nearest lines are close) and
    Yp,t = (U − Yp,e·E)/Ft, Ft those of the displayed target ``target_signal``."""
    e_d, u_d = (fourier_at(s, disturbance.multiples) for s in (error, control))
    feedback = FrequencyResponse(disturbance.omega_rad_s, u_d / e_d)
    m = target.multiples
    e_t, u_t, f_t = (fourier_at(s, m) for s in (error, control, target_signal))
    hp_e = interpolate(feedback, target.omega_rad_s)
    return PursuitIdentification(feedback, FrequencyResponse(target.omega_rad_s, (u_t - hp_e * e_t) / f_t))
