"""Identify the pilot of a recorded tracking run: ``flightloop log identify LOG --script SCRIPT``.

A disturbance-rejection task in the sim is a pilot script with a sum-of-sines input on a stick axis
(``disturbance = true`` for a human: the sim then adds it to the human's input, see
:mod:`simulator.sim_node`; a synthetic pilot's script may give it as a plain input) while the pilot,
human or synthetic, holds the attitude. The element the pilot controls is the aircraft's attitude
over the stick; the forcing enters at the element input. From the log's States this module takes, on
a uniform grid over one measurement time after a run-in:

* the attitude θ (pitch) or φ (roll), rad; the displayed error e = −attitude (the task holds the
  attitude it started the forcing at; a constant offset does not change the Fourier lines);
* the element input u_t, the stick the airframe got, normalised: −elevator/elevator_max (or
  −aileron/aileron_max), as :func:`simulator.sim_node.controls_from_pilot` maps it (up to the trim, a
  constant);
* the pilot's own stick u = u_t − d, d the script's forcing re-evaluated at the same times;

and identifies Hp = U/E and the disturbance open loop Hol = −U/Ut at the forcing's lines
(:func:`pilot_models.identification.identify_compensatory`), with its crossover frequency, phase margin
and effective delay. The forcing's frequencies must be whole multiples of 2π over the measurement time
(81.92 s by default, the TU Delft forcing's), so each completes whole periods in the window.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from pilot_models import identification
from pilot_models.forcing import MEASUREMENT_TIME_S, SumOfSines
from pilot_models.scripted import ControlInput
from recordings import dataset

AXES = {
    "pitch": ("stick_pitch", "elevator", "theta"),
    "roll": ("stick_roll", "aileron", "phi"),
}
"""Task axis → (stick axis of the forcing, control surface, Euler angle column)."""
RUN_IN_S = 5.0
"""Time from the start of the forcing to the start of the measurement window, s (default)."""
MULTIPLE_TOLERANCE = 1e-6
"""How far ω·T/2π may be from a whole number (relative) for a forcing line to count as a multiple."""
BACKGROUND_BINS = 4
"""Fourier bins on each side of a forcing line (lines and the mean excepted) that are its background."""
LINE_TO_BACKGROUND_MIN = 10.0
"""Smallest ratio of a signal's power at the forcing's lines to its background's there (the mean power of
the lines' neighbouring bins, summed over the lines) for the signal to respond to the forcing: 10 dB.
Ours: the crossover pilot's element input 33 dB, its error 31 dB (tests/recordings/test_identify.py's
run); the same pilot holding pitch in moderate turbulence without the forcing, at its lines, −5.6 dB."""
AMPLITUDE_FLOOR = 1e-9
"""RMS over the forcing's lines of a signal's sine amplitudes (stick, or rad) below which the signal has
no power there at all (a surface held still: rounding)."""


@dataclass(frozen=True)
class RunIdentification:
    """What :func:`identify_log` found: the pilot's describing function and the loop's crossover."""

    aircraft: str
    axis: str
    window_s: tuple[float, float]
    """Sim time of the measurement window, s (start, end)."""
    forcing: SumOfSines
    """The forcing's lines, normalised stick (its phases as the script gives them, from its start)."""
    identification: identification.Identification
    crossover: identification.CrossoverFigures | None
    """None where |Hol| does not pass 1 at the forcing's lines (``no_crossover`` says how it ran)."""
    no_crossover: str = ""


def script_forcing(
    script: str, axis: str, measurement_time_s: float
) -> tuple[ControlInput, float, SumOfSines]:
    """The script's one sum-of-sines input on the task axis's stick, its start (s, a time trigger) and
    its lines as a :class:`SumOfSines` over ``measurement_time_s``; ValueError saying what is wrong."""
    from simulator.pilot_script import load_pilot_script

    if axis not in AXES:
        raise ValueError(f"axis {axis!r}: choose from {', '.join(AXES)}")
    stick = AXES[axis][0]
    plan = load_pilot_script(script)
    inputs = [i for i in plan.script.inputs if i.axis == stick and i.shape == "sum-of-sines"]
    if len(inputs) != 1:
        raise ValueError(f"{script}: needs one sum-of-sines input on {stick}, has {len(inputs)}")
    forcing = inputs[0]
    if forcing.start.kind != "time":
        raise ValueError(
            f"{script}: the sum-of-sines input must start at a time (at_s), not {forcing.start.kind}"
        )
    if not (math.isfinite(measurement_time_s) and measurement_time_s > 0):
        raise ValueError(f"measurement time must be a positive number of seconds, got {measurement_time_s}")
    multiples = []
    for omega in forcing.omegas_rad_s:
        n = omega * measurement_time_s / (2 * math.pi)
        if round(n) < 1 or abs(n - round(n)) > MULTIPLE_TOLERANCE * max(1.0, n):
            raise ValueError(
                f"{script}: {omega:g} rad/s is not a whole multiple of 2π/{measurement_time_s:g} s "
                f"({n:.6f}): give the measurement time the forcing was designed for"
            )
        multiples.append(round(n))
    lines = SumOfSines(
        tuple(multiples),
        forcing.amplitude * np.asarray(forcing.amplitudes, dtype=float),
        np.asarray(forcing.phases_rad, dtype=float),
        measurement_time_s,
    )
    return forcing, float(forcing.start.value) + forcing.start.delay_s, lines


def identify_log(
    path: str | os.PathLike[str],
    script: str,
    axis: str = "pitch",
    run_in_s: float = RUN_IN_S,
    measurement_time_s: float = MEASUREMENT_TIME_S,
) -> RunIdentification:
    """Identify the pilot of the recording ``path`` flying the forcing of ``script`` (module doc);
    ValueError (RecordingError for the file) naming what is missing."""
    from simulator.aircraft import load_aircraft

    forcing, start_s, lines = script_forcing(script, axis, measurement_time_s)
    recording = dataset.load(path)
    states = recording["state"]
    if not run_in_s >= 0:
        raise ValueError(f"run-in must be ≥ 0 s, got {run_in_s}")
    t0 = start_s + run_in_s
    t1 = t0 + measurement_time_s
    if forcing.duration_s is not None and start_s + forcing.duration_s < t1 - 1e-9:
        raise ValueError(
            f"{script}: the forcing lasts {forcing.duration_s:g} s from {start_s:g} s, the window needs "
            f"{t1 - start_s:g} s (run-in {run_in_s:g} s + {measurement_time_s:g} s)"
        )
    step = float(np.median(np.diff(states.t_s))) if len(states) >= 2 else math.nan
    # the window's samples run from t0 to a step before t1: a run flown to t1 has its last State there
    if not (len(states) >= 2 and states.t_s[0] <= t0 + 1e-9 and states.t_s[-1] >= t1 - step - 1e-9):
        span = f"{states.t_s[0]:.2f}-{states.t_s[-1]:.2f} s" if len(states) else "no States"
        raise ValueError(f"{path}: the window {t0:g}-{t1:g} s is not all in the log ({span})")
    aircraft = str(recording.run_at(t0, t1)["aircraft"])
    _, surface, angle_column = AXES[axis]
    samples = round(measurement_time_s / step)
    t = t0 + np.arange(samples) * (measurement_time_s / samples)
    angle = np.interp(t, states.t_s, np.unwrap(states[f"euler_rad.{angle_column}"]))
    limit = getattr(load_aircraft(aircraft), f"{surface}_max_rad")
    element_input = -np.interp(t, states.t_s, states[f"controls.{surface}_rad"]) / limit
    d = np.array([forcing.value(time - start_s) for time in t])
    if np.sqrt(np.mean((element_input - d - np.mean(element_input - d)) ** 2)) < 1e-9:
        raise ValueError(
            f"{path}: no pilot flew in the window {t0:g}-{t1:g} s: the stick is the forcing alone (a human "
            "must fly the run, e.g. touch a control on the cockpit page)"
        )
    for signal, what in ((element_input, f"control ({surface})"), (-angle, f"error ({angle_column})")):
        ratio = line_to_background(signal, lines.multiples)
        if not ratio >= LINE_TO_BACKGROUND_MIN:
            level = "none" if ratio == 0 else f"{10 * math.log10(ratio):.1f} dB over the bins beside them"
            raise ValueError(
                f"{path}: the {what} has no power at the forcing frequencies in the window {t0:g}-{t1:g} s "
                f"({level}, {10 * math.log10(LINE_TO_BACKGROUND_MIN):g} dB needed): the forcing of {script} "
                "did not reach the aircraft (was the run flown with it?)"
            )
    ident = identification.identify_compensatory(
        -angle, element_input - d, element_input, angle, disturbance=lines
    )
    responses = (ident.pilot.values, ident.open_loop.values)
    if not all(np.all(np.isfinite(values)) for values in responses):  # the checks above should prevent it
        raise ValueError(f"{path}: the identification is not finite at the forcing frequencies")
    try:
        figures, why = identification.crossover(ident.open_loop), ""
    except ValueError as error:  # a loop that never crosses over at the lines: still the pilot's Hp
        figures, why = None, str(error)
    return RunIdentification(aircraft, axis, (t0, t1), lines, ident, figures, why)


def line_to_background(signal: np.ndarray, multiples: tuple[int, ...]) -> float:
    """The power of ``signal`` (one measurement time of samples) at the Fourier bins ``multiples`` over
    that of their backgrounds (:data:`BACKGROUND_BINS` beside each line), summed over the lines; 0 where
    its RMS amplitude at the lines is below :data:`AMPLITUDE_FLOOR`, inf where only the lines have power."""
    spectrum = np.abs(np.fft.rfft(np.asarray(signal, dtype=float))) ** 2
    amplitude_rms = 2 * np.sqrt(np.mean(spectrum[list(multiples)])) / len(signal)
    if not amplitude_rms >= AMPLITUDE_FLOOR:
        return 0.0
    line_set = set(multiples)
    background = 0.0
    for k in multiples:
        beside = [
            j for j in range(k - BACKGROUND_BINS, k + BACKGROUND_BINS + 1)
            if 0 < j < len(spectrum) and j not in line_set
        ]  # fmt: skip
        background += float(np.mean(spectrum[beside])) if beside else 0.0
    line_power = float(np.sum(spectrum[list(multiples)]))
    return line_power / background if background > 0 else math.inf


def table(result: RunIdentification) -> str:
    """The identified lines and the crossover as text (dB and degrees)."""
    hp, hol = result.identification.pilot, result.identification.open_loop
    c = result.crossover
    lines = [
        f"{result.aircraft}, {result.axis} disturbance task, window "
        f"{result.window_s[0]:g}-{result.window_s[1]:g} s",
        f"{'ω rad/s':>8s} {'|Hp| dB':>8s} {'∠Hp °':>7s} {'|Hol| dB':>9s} {'∠Hol °':>7s}",
    ]
    for w, p, o in zip(hp.omega_rad_s, hp.values, hol.values, strict=True):
        lines.append(
            f"{w:8.3f} {20 * np.log10(abs(p)):8.2f} {np.degrees(np.angle(p)):7.1f} "
            f"{20 * np.log10(abs(o)):9.2f} {np.degrees(np.angle(o)):7.1f}"
        )
    if c is None:
        lines.append(f"no crossover: {result.no_crossover}")
    else:
        lines.append(
            f"crossover {c.omega_c_rad_s:.2f} rad/s, phase margin {c.phase_margin_deg:.1f}°, "
            f"effective delay {c.tau_e_s:.3f} s"
        )
    return "\n".join(lines)


def as_dict(result: RunIdentification) -> dict:
    """The result as plain values (SI, complex responses as real and imaginary parts)."""
    hp, hol = result.identification.pilot, result.identification.open_loop
    c = result.crossover
    return {
        "aircraft": result.aircraft,
        "axis": result.axis,
        "window_s": list(result.window_s),
        "omega_rad_s": hp.omega_rad_s.tolist(),
        "pilot": {"re": hp.values.real.tolist(), "im": hp.values.imag.tolist()},
        "open_loop": {"re": hol.values.real.tolist(), "im": hol.values.imag.tolist()},
        "crossover_rad_s": None if c is None else c.omega_c_rad_s,
        "phase_margin_deg": None if c is None else c.phase_margin_deg,
        "tau_e_s": None if c is None else c.tau_e_s,
        "no_crossover": result.no_crossover,
    }
