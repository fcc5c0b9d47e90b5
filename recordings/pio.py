"""PIO in a recorded flight: ``flightloop log pio LOG [--axis pitch|roll] [--from S] [--to S]``.

Any flight, a human's at the cockpit page or a synthetic pilot's, is searched for a pilot-induced
oscillation with :func:`pilot_models.handling_qualities.detect_pio` (its windows, dominance, amplitude
and phase tests). From the log's States, on a uniform grid at the log's step over the window asked for:

* the response: the attitude θ (pitch) or φ (roll), rad;
* the input: the pilot's, as the surface command it became, in the sense of the attitude (−δe, −δa,
  rad): the command the airframe got ``control_delay_s`` (RunInfo, :mod:`simulator.control_delay`)
  later, which is the pilot's stick as mapped to the surface (:func:`simulator.sim_node.
  controls_from_pilot`, up to the trim) while no autopilot mode flies the axis, the autopilot's command
  while one does;
* the surface itself and when its actuator was rate limited: re-simulated from the commands with the
  aircraft's actuator (:class:`simulator.actuators.Actuator`; its dynamics are deterministic in the
  command, so this is what the airframe's actuator did, up to the integration: Euler substeps of at
  most a tenth of its time constant). An aircraft whose surfaces follow their commands at once (the
  derivative models) has no rate limit: its PIOs are category I;
* the aircraft's response from surface to attitude, the loop's neutral-stability test of
  ``detect_pio``: the short-term pitch (θ/δe at constant speed) or the lateral φ/δa of the linear model
  about level flight at the run's trim altitude and airspeed (RunInfo), as ``flightloop hq`` takes them,
  with the actuator's linear lag taken out (the re-simulated surface carries the actuator, rate limit
  included). A run that started on the ground has no flight trim (its RunInfo's is the aircraft at
  rest, 0 m/s): its linear aircraft is at the window's flight condition, the median altitude and true
  airspeed of the window's States in the air. While a wheel is on the ground (a landing-gear leg's
  point below the runway, :mod:`simulator.gear`'s contact) the linear aircraft does not hold: there the
  time-history tests decide alone, and a window on the ground throughout is refused.

A PIO is category II when the rate limit was active over ≥ 10 % of it (``detect_pio``).

The loop test needs the aircraft near its linearisation, and a severe PIO takes it far away: a pure-gain
pilot at 1.5× the critical gain on the F-16 (a bus "human" answering each State, 100 Hz, real time; our
measurement) drives the elevator rate limited into full-deflection oscillations, θ ±30° and α from −33°
to +34° about its 2.7° trim, where the linear aircraft predicts 1.5–2.2 times the attitude and 20–60°
of lead it does not have (the crossover pilot at 3× its gain, tests/recordings/test_pio.py, likewise).
In the 8 s windows where α leaves its trim by more than :data:`ALPHA_LINEAR_DEG`, the time-history
tests decide alone (at their ±40° about 180° behind the input, a synchronous pilot's; the loop test's
windows take ±60°, a pilot with lag), and the result says over how much of the PIO each decided: a PIO
that grows out of the linear range is found from its start, by the loop test, and followed after.
The time-history tests alone also find oscillations the loop test rejects (a pilot rejecting
turbulence: the crossover model on the Navion in severe turbulence, at a 0.5° threshold); the result
keeps them (``oscillation``) and says why they are not a PIO.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass

import numpy as np

from pilot_models.handling_qualities import PioDetection, detect_pio
from recordings import dataset
from simulator.actuators import Actuator
from simulator.aircraft import AircraftModel

AXES = {"pitch": ("elevator", "theta"), "roll": ("aileron", "phi")}
"""Axis → (control surface, Euler angle column)."""
AMPLITUDE_THRESHOLD_DEG = 2.0
"""Smallest oscillation of the attitude taken as a PIO, deg (``detect_pio``'s default)."""
PIO_WINDOW_S = 8.0
"""``detect_pio``'s window and shortest PIO, s: the shortest window searched."""
ALPHA_LINEAR_DEG = 15.0
"""Largest departure of α from its trim (deg) over which the loop test's linear aircraft is trusted. Ours:
severe turbulence moves α by 8° (Navion) and 11° (F-16) with the crossover pilot holding pitch, where the
loop test is what tells the pilot's disturbance rejection from a PIO; the PIOs it misjudged went 30° and
more."""


@dataclass(frozen=True)
class LogPio:
    """What :func:`find_pio` found in a log: the detection (its ``start_s`` in sim time) and what it
    was searched with."""

    aircraft: str
    axis: str
    window_s: tuple[float, float]
    """Sim time searched, s (start, end)."""
    detection: PioDetection
    oscillation: PioDetection
    """What the time-history tests alone find (no loop test)."""
    loop_test: bool
    """Whether the loop test applied over the whole window (α within :data:`ALPHA_LINEAR_DEG` of its
    trim throughout); where it did not, the windows with α beyond were judged by the time-history tests
    alone (``detection.loop_test_share``)."""
    alpha_excursion_deg: float
    """Largest |α − α_trim| in the window, deg."""
    rate_limit_radps: float
    """The surface's rate limit, rad/s (inf: none)."""
    amplitude_threshold_deg: float
    flight_condition: tuple[float, float] = (math.nan, math.nan)
    """Altitude (m) and true airspeed (m/s) the loop test's linear aircraft is trimmed at (module doc)."""
    on_ground_s: float = 0.0
    """Time in the window with a wheel on the ground, s (the time-history tests alone there)."""


def surface_history(
    actuator: Actuator | None, commands_rad: np.ndarray, dt_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The surface position (rad) under ``commands_rad`` held over each step ``dt_s`` from rest on the
    first, and whether the actuator's rate limit was active in the step (bool); no actuator: the
    command as it is, never rate limited."""
    commands = np.asarray(commands_rad, dtype=float)
    if actuator is None or actuator.order == 0:
        return commands.copy(), np.zeros(len(commands), bool)
    substeps = max(1, math.ceil(dt_s / (0.1 * _fastest_time_constant_s(actuator))))
    h = dt_s / substeps
    state = actuator.equilibrium(commands[0])
    positions, limited = np.empty(len(commands)), np.zeros(len(commands), bool)
    bound = actuator.rate_max_radps * (1 - 1e-9)
    for k, command in enumerate(commands):
        positions[k] = actuator.position(state, command)
        for _ in range(substeps):
            rates = actuator.rates(state, command)
            rate = rates[0] if actuator.order == 1 else state[1]
            limited[k] |= abs(rate) >= bound
            state = tuple(x + h * r for x, r in zip(state, rates, strict=True))
    return positions, limited


def _fastest_time_constant_s(actuator: Actuator) -> float:
    return actuator.time_constant_s if actuator.order == 1 else 1.0 / actuator.natural_frequency_radps


def _actuator_lag(actuator: Actuator | None) -> tuple[list[float], list[float]]:
    """(numerator, denominator) of the actuator's linear position/command response."""
    if actuator is None or actuator.order == 0:
        return [1.0], [1.0]
    if actuator.order == 1:
        return [1.0], [actuator.time_constant_s, 1.0]
    wn, zeta = actuator.natural_frequency_radps, actuator.damping_nd
    return [wn * wn], [1.0, 2 * zeta * wn, wn * wn]


def linear_aircraft(
    model: AircraftModel, axis: str, altitude_m: float, tas_mps: float
) -> tuple[tuple[np.ndarray, np.ndarray], float]:
    """((numerator, denominator) in s of the attitude over the surface, in the attitude's sense: θ per
    −δe, φ per −δa; the trim α, rad) about level flight at ``altitude_m`` and ``tas_mps`` (module doc)."""
    from simulator.hq_command import responses
    from simulator.linearise import linearise
    from simulator.trim import FlightCondition, trim

    result = trim(model, FlightCondition(altitude_m=altitude_m, tas_mps=tas_mps))
    num, den = getattr(responses(linearise(model, result, "stability")), axis)
    lag_num, lag_den = _actuator_lag(getattr(model, AXES[axis][0], None))
    return (np.polymul(num, lag_den), np.polymul(den, lag_num)), result.alpha_rad


def on_ground(model: AircraftModel, states: dataset.Topic) -> np.ndarray:
    """Per State, whether a leg of ``model``'s landing gear is in contact with the runway (its point
    below h = 0, :func:`simulator.gear.point_height_m`, as the gear's forces take it); an aircraft
    without gear never is."""
    from simulator.airframe import landing_gear
    from simulator.gear import point_height_m

    gear = landing_gear(model)
    contact = np.zeros(len(states), bool)
    if gear is None:
        return contact
    quaternion = [states[f"q_body_to_ned.{c}"].astype(float) for c in "wxyz"]
    x = (0.0, 0.0, states["position_ned_m.d"].astype(float), 0.0, 0.0, 0.0, *quaternion)  # arrays per State
    for leg in gear.legs:
        contact |= point_height_m(x, leg.position_body_m) < 0.0  # type: ignore[arg-type]
    return contact


def _log_span_s(recording: dataset.Recording) -> tuple[float, float]:
    """Sim time of the recording's first and last message, s (the span ``flightloop log info`` says)."""
    times = [topic.t_s for topic in recording.topics.values() if len(topic)]
    return float(min(t[0] for t in times)), float(max(t[-1] for t in times))


def find_pio(
    path: str | os.PathLike[str],
    axis: str = "pitch",
    start_s: float | None = None,
    end_s: float | None = None,
    amplitude_threshold_deg: float = AMPLITUDE_THRESHOLD_DEG,
    phase_tolerance_deg: float | None = None,
) -> LogPio:
    """Search the recording ``path`` for a PIO on ``axis`` between ``start_s`` and ``end_s`` (sim time,
    s; None: the log's first or last State), the attitude at least ``amplitude_threshold_deg`` and
    within ``phase_tolerance_deg`` of 180° behind the pilot's input (None: ``detect_pio``'s defaults,
    40° for the time-history tests alone and 60° with the loop test, which then tells a PIO of a pilot
    with lag from a disturbance rejected); ValueError (RecordingError for the file) naming what is wrong."""
    from simulator.aircraft import load_aircraft
    from simulator.flaps import configured

    if axis not in AXES:
        raise ValueError(f"axis {axis!r}: choose from {', '.join(AXES)}")
    if phase_tolerance_deg is not None and not (
        math.isfinite(phase_tolerance_deg) and 0 < phase_tolerance_deg <= 90
    ):
        raise ValueError(f"phase tolerance must be a number of degrees in (0, 90], got {phase_tolerance_deg}")
    if not (math.isfinite(amplitude_threshold_deg) and amplitude_threshold_deg > 0):
        raise ValueError(
            f"amplitude threshold must be a positive number of degrees, got {amplitude_threshold_deg}"
        )
    recording = dataset.load(path)
    states = recording["state"]
    if len(states) < 2:
        raise ValueError(f"{path}: {len(states)} State(s): nothing to search")
    t0 = float(states.t_s[0]) if start_s is None else start_s
    t1 = float(states.t_s[-1]) if end_s is None else end_s
    first_s, last_s = _log_span_s(recording)  # the last State is a tick before the log's end
    if not (first_s - 1e-9 <= t0 < t1 <= last_s + 1e-9):
        span = f"{first_s:.2f}-{last_s:.2f} s"
        raise ValueError(f"{path}: the window {t0:g}-{t1:g} s is not within the log ({span})")
    if t1 - t0 < PIO_WINDOW_S:
        raise ValueError(
            f"{path}: the window {t0:g}-{t1:g} s is shorter than the {PIO_WINDOW_S:g} s a PIO needs"
        )
    run = recording.run_at(t0, t1)
    aircraft = str(run["aircraft"])
    surface, angle_column = AXES[axis]
    step = float(np.median(np.diff(states.t_s)))
    t = np.arange(t0, t1 + 1e-9, step)
    delay_s = float(run.get("control_delay_s", 0.0))
    delay_s = delay_s if math.isfinite(delay_s) else 0.0  # a log from before RunInfo had it: none
    t = t[(t >= states.t_s[0] - 1e-9) & (t + delay_s <= states.t_s[-1] + 1e-9)]
    angle = np.interp(t, states.t_s, np.unwrap(states[f"euler_rad.{angle_column}"]))
    command = recording.interpolate("state", f"controls.{surface}_rad", t)
    stick = -recording.interpolate("state", f"controls.{surface}_rad", t + delay_s)
    alpha = recording.interpolate("state", "alpha_rad", t)
    model = configured(load_aircraft(aircraft), float(run.get("flap_deg", 0.0)))
    actuator = getattr(model, surface, None)
    position, limited = surface_history(actuator, command, step)
    threshold = math.radians(amplitude_threshold_deg)
    tests = {"amplitude_threshold": threshold, "phase_tolerance_deg": phase_tolerance_deg}
    oscillation = detect_pio(step, stick, angle, limited, **tests)
    grounded = on_ground(model, states)
    flown = ~grounded & (states.t_s >= t0 - 1e-9) & (states.t_s <= t1 + 1e-9)
    if not flown.any():
        airborne = states.t_s[~grounded]
        later = f"it leaves the ground at {airborne[0]:.2f} s" if len(airborne) else "it never leaves it"
        raise ValueError(
            f"{path}: the aircraft is on the ground throughout the window {t0:g}-{t1:g} s ({later}): "
            "no flight condition to linearise the loop test's aircraft at"
        )
    condition, where = (float(run["trim_altitude_m"]), float(run["trim_tas_mps"])), "the run's trim"
    started = min(int(np.searchsorted(states.t_s, float(run.get("t_ns", 0)) * 1e-9 - 1e-9)), len(states) - 1)
    if grounded[started] or not (math.isfinite(condition[1]) and condition[1] > 0):  # trimmed at rest
        condition = (float(np.median(states["h_msl_m"][flown])), float(np.median(states["tas_mps"][flown])))
        where = "the window's flight condition"
    try:
        response, alpha_trim = linear_aircraft(model, axis, *condition)
    except ValueError as error:
        raise ValueError(
            f"{path}: cannot linearise the loop test's aircraft at {where} ({condition[0]:.0f} m, "
            f"{condition[1]:.1f} m/s): {error}"
        ) from None
    in_air = np.interp(t, states.t_s, (~grounded).astype(float)) > 0.5
    departure = np.abs(alpha - alpha_trim)
    excursion_deg = math.degrees(float(np.max(departure, where=in_air, initial=0.0)))
    linear = (departure <= math.radians(ALPHA_LINEAR_DEG)) & in_air
    found = detect_pio(
        step, stick, angle, limited, **tests, aircraft=response, aircraft_input=-position, linear=linear,
    )  # fmt: skip
    found, oscillation = (_in_sim_time(d, t0) for d in (found, oscillation))
    limit = math.inf if actuator is None else actuator.rate_max_radps
    return LogPio(
        aircraft,
        axis,
        (t0, t1),
        found,
        oscillation,
        bool(linear.all()),
        excursion_deg,
        limit,
        amplitude_threshold_deg,
        condition,
        float(np.count_nonzero(~in_air)) * step,
    )


def _in_sim_time(detection: PioDetection, t0_s: float) -> PioDetection:
    """``detection`` with its start in sim time (it counts from the window's first sample)."""
    if not detection.detected:
        return detection
    return PioDetection(**{**asdict(detection), "start_s": t0_s + detection.start_s})


def _describe(d: PioDetection) -> str:
    return (
        f"category {d.category} at {d.frequency_rad_s:.2f} rad/s "
        f"(period {2 * math.pi / d.frequency_rad_s:.2f} s) from {d.start_s:.1f} s for {d.sustained_s:.1f} s: "
        f"attitude ±{math.degrees(d.amplitude):.1f}°, "
        f"{abs(d.phase_deg):.0f}° behind the pilot's input"
    )


def text(result: LogPio) -> str:
    """What was found, in a line or two (degrees, rad/s, s)."""
    d, o = result.detection, result.oscillation
    where = f"{result.aircraft}, {result.axis}, {result.window_s[0]:g}-{result.window_s[1]:g} s"
    limit = (
        "surfaces without a rate limit"
        if math.isinf(result.rate_limit_radps)
        else f"rate limit {math.degrees(result.rate_limit_radps):g} deg/s"
    )
    excursion = f"α up to {result.alpha_excursion_deg:.1f}° from its trim"
    ground = (
        f"\non the ground for {result.on_ground_s:.1f} s of the window: the time-history tests alone there"
        if result.on_ground_s > 0
        else ""
    )
    if d.detected:
        beyond = f"beyond the {ALPHA_LINEAR_DEG:g}° the linear aircraft of the loop test is trusted over"
        if d.loop_test_share >= 1.0:
            how = f"loop test passed ({excursion})"
        elif d.loop_test_share > 0.0:
            how = (
                f"loop test passed over {100 * d.loop_test_share:.0f} % of it, the time-history tests "
                f"alone over the rest ({excursion}, {beyond})"
            )
        else:
            how = f"time-history tests alone: {excursion}, {beyond}"
        if not math.isinf(result.rate_limit_radps):
            limit += f", active {100 * d.rate_limited_share:.0f} % of it"
        return f"{where}: PIO {_describe(d)}; {limit}\n{how}{ground}"
    line = f"{where}: no PIO (attitude oscillation ≥ {result.amplitude_threshold_deg:g}° held 8 s; {limit})"
    if o.detected:
        line += (
            f"\nan oscillation passes the time-history tests ({_describe(o)}) but not the loop test: the "
            f"linear aircraft does not put the loop at neutral stability there, as when a pilot rejects a "
            f"disturbance ({excursion})"
        )
    return line + ground


def _as_dict(d: PioDetection) -> dict:
    return {
        "detected": d.detected,
        "category": d.category,
        "frequency_rad_s": d.frequency_rad_s,
        "phase_deg": d.phase_deg,
        "amplitude_rad": d.amplitude,
        "start_s": d.start_s,
        "sustained_s": d.sustained_s,
        "rate_limited_share": d.rate_limited_share,
        "loop_test_share": d.loop_test_share,
    }


def as_dict(result: LogPio) -> dict:
    """The result as plain values (SI; ``rate_limit_radps`` None for no rate limit)."""
    return {
        "aircraft": result.aircraft,
        "axis": result.axis,
        "window_s": list(result.window_s),
        "pio": _as_dict(result.detection),
        "oscillation": _as_dict(result.oscillation),
        "loop_test": result.loop_test,
        "alpha_excursion_deg": result.alpha_excursion_deg,
        "rate_limit_radps": None if math.isinf(result.rate_limit_radps) else result.rate_limit_radps,
        "amplitude_threshold_deg": result.amplitude_threshold_deg,
        "flight_condition": {"altitude_m": result.flight_condition[0], "tas_mps": result.flight_condition[1]},
        "on_ground_s": result.on_ground_s,
    }
