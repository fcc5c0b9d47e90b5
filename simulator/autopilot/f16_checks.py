"""The F-16 reference autopilot's verification: trim hold and the four manoeuvres of NASA's F-16 autopilot
check cases, flown by the ``f16_daveml`` law on the nonlinear airframe, with their step-response figures.

The condition is the design point of ``F16_control.dml``: 10,013 ft (3052 m), Mach 0.525, wings level,
heading north, CG 25 % MAC, on aircraft ``f16_checkcase`` (the check cases' surfaces). The autopilot
is engaged at t = 0 holding the trim; each manoeuvre then commands, at its time: +100 ft of altitude
(t = 5 s), −5 KEAS (t = 5 s; the issue gives no time for it, we take the altitude step's), +15° of
heading (t = 15 s), the capture of a course line 2000 ft to the right of the flight path (t = 20 s).
Flown with :func:`simulator.autopilot.simulate.fly` (State message of the tick → law → ``airframe.step``,
RK4), hands off, in still air unless turbulence is asked for.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simulator.aircraft import AircraftModel
from simulator.atmosphere import RHO0_KGPM3, isa
from simulator.autopilot import simulate
from simulator.autopilot.f16_reference import F16DaveMLLaw
from simulator.autopilot.law import ControlLaw
from simulator.daveml.aircraft import FT_M
from simulator.messages import AutopilotRequest, State
from simulator.sim_node import state_message
from simulator.trim import FlightCondition, TrimResult, trim
from simulator.turbulence import KT_MPS

ALTITUDE_M = 10_013.0 * FT_M
MACH = 0.525


def verification_trim(model: AircraftModel) -> TrimResult:
    """Level trim of the F-16 ``model`` at the file's design point (10,013 ft, Mach 0.525)."""
    return trim(model, FlightCondition(ALTITUDE_M, MACH * isa(ALTITUDE_M).speed_of_sound_mps))


@dataclass(frozen=True)
class History:
    """Time histories of a flight (one sample per tick, before the tick's step), in the check cases'
    units."""

    t_s: np.ndarray
    altitude_ft: np.ndarray
    keas: np.ndarray
    heading_deg: np.ndarray
    cross_track_ft: np.ndarray
    """Distance to the right of the initial track line through the start point, ft."""
    bank_deg: np.ndarray
    throttle: np.ndarray

    def signal(self, name: str) -> np.ndarray:
        """One of the histories by field name."""
        return getattr(self, name)


@dataclass(frozen=True)
class Manoeuvre:
    """A command at ``t_command_s`` changing ``signal`` by ``step`` (the signal's unit); settled when
    within ``band`` of the target for good."""

    name: str
    t_command_s: float
    duration_s: float
    signal: str
    step: float
    band: float

    def request(self, start: State) -> AutopilotRequest:
        """The autopilot request that makes this manoeuvre: ``step`` from the flight's first State
        ``start`` (the trim), a course line ``step`` to the right of its track through its position."""
        if self.signal == "altitude_ft":
            return AutopilotRequest(targets={"altitude_m": start.h_msl_m + self.step * FT_M})
        if self.signal == "keas":
            return AutopilotRequest(targets={"eas_mps": start.eas_mps + self.step * KT_MPS})
        if self.signal == "heading_deg":
            return AutopilotRequest(targets={"heading_rad": start.euler_rad[2] + math.radians(self.step)})
        course = start.euler_rad[2]
        right = self.step * FT_M
        north, east = start.position_ned_m[0], start.position_ned_m[1]
        return AutopilotRequest(
            engage=("course",),
            targets={
                "course_rad": course,
                "course_north_m": north - right * math.sin(course),
                "course_east_m": east + right * math.cos(course),
            },
        )


MANOEUVRES = (
    Manoeuvre("altitude +100 ft", 5.0, 60.0, "altitude_ft", 100.0, 2.0),
    Manoeuvre("airspeed -5 KEAS", 5.0, 60.0, "keas", -5.0, 0.1),
    Manoeuvre("heading +15 deg", 15.0, 60.0, "heading_deg", 15.0, 0.3),
    Manoeuvre("lateral offset 2000 ft", 20.0, 100.0, "cross_track_ft", 2000.0, 40.0),
)
"""The four verification manoeuvres; bands are 2 % of the step."""


@dataclass(frozen=True)
class StepFigures:
    """How a step was followed (the signal's unit; times s from the command)."""

    target: float
    final_error: float
    overshoot: float
    """Largest excursion beyond the target in the step's direction (0 if none)."""
    settling_time_s: float
    """From the command until the signal stays within the band (inf if it never does)."""
    max_bank_deg: float


def fly(
    law: F16DaveMLLaw,
    model: AircraftModel,
    trimmed: TrimResult,
    dt_s: float,
    duration_s: float,
    events: Sequence[tuple[float, Manoeuvre]] = (),
    turbulence: str | None = None,
    seed: int = 0,
    x0: tuple[float, ...] | None = None,
) -> History:
    """Fly ``model`` for ``duration_s`` (hands off: the pilot at the trim) with ``law``'s autopilot
    engaged at t = 0 holding the trim ``trimmed``, from the airframe state ``x0`` (default: the trim's);
    each event's manoeuvre is requested at the first tick at or after its time. ``turbulence``,
    ``seed``: as :func:`simulator.autopilot.simulate.fly`."""
    dt_ns = round(dt_s * 1e9)
    start = state_message(model, trimmed.state, trimmed.controls, 0, dt_ns)
    law.disengage_all("new flight")
    law.request(AutopilotRequest(engage=("autopilot",)), start)
    pending = sorted(((round(t / dt_s), m) for t, m in events), key=lambda e: e[0])

    def command(tick: int, state: State, flown: ControlLaw) -> None:
        while pending and pending[0][0] <= tick:
            flown.request(pending.pop(0)[1].request(start), state)

    x = trimmed.state if x0 is None else x0
    flight = simulate.fly(model, x, law, trimmed.controls, dt_s, duration_s, command, turbulence, seed)
    course = start.euler_rad[2]
    position = np.array([state[:2] for state in flight.states]) - np.array(start.position_ned_m[:2])
    density = np.array([isa(h).density_kgm3 for h in flight.h_m])
    return History(
        t_s=flight.t_s,
        altitude_ft=flight.h_m / FT_M,
        keas=flight.tas_mps * np.sqrt(density / RHO0_KGPM3) / KT_MPS,
        heading_deg=np.degrees(flight.euler_rad[:, 2]),
        cross_track_ft=(position[:, 1] * math.cos(course) - position[:, 0] * math.sin(course)) / FT_M,
        bank_deg=np.degrees(flight.euler_rad[:, 0]),
        throttle=flight.controls[:, 3],
    )


def step_figures(history: History, manoeuvre: Manoeuvre) -> StepFigures:
    """Overshoot, settling time and final error of ``manoeuvre`` in ``history``."""
    t, y = history.t_s, history.signal(manoeuvre.signal)
    k0 = int(np.searchsorted(t, manoeuvre.t_command_s - 1e-9))
    target = float(y[k0] + manoeuvre.step)
    direction = 1.0 if manoeuvre.step > 0.0 else -1.0
    outside = np.flatnonzero(np.abs(y[k0:] - target) > manoeuvre.band)
    if outside.size == 0:
        settling = 0.0
    elif k0 + outside[-1] == len(t) - 1:
        settling = math.inf  # outside the band at the end
    else:
        settling = float(t[k0 + outside[-1] + 1] - t[k0])
    return StepFigures(
        target=target,
        final_error=float(y[-1] - target),
        overshoot=max(0.0, float(np.max(direction * (y[k0:] - target)))),
        settling_time_s=settling,
        max_bank_deg=float(np.max(np.abs(history.bank_deg))),
    )
