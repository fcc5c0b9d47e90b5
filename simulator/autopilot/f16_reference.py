"""The F-16's own SAS and autopilot, evaluated from NASA's DAVE-ML files: the F-16's reference law.

**Which file.** ``F16_control.dml`` (Revision F) is the control law: an LQR stability augmentation
(longitudinal states ΔKEAS, Δα, q, Δθ → stick and throttle; lateral-directional φ − φcmd, β, p, r →
lateral stick and pedal) and a three-axis autopilot closed around it (altitude error → pitch-attitude
command, ±5°; KEAS command → the LQR's speed reference; track-angle error → bank command, ±30°, with
an intercept angle of −0.01 °/ft of lateral offset, ±30°). ``F16_gnc.dml`` (Revision C) is the same
law, variable for variable (compare the two files: only the header and the navigation differ), with
``latOffset`` and ``baseChiCmd`` computed by one of two navigators instead of given: a 3 nmi
counter-clockwise circle around the North Pole (``circlePoleSW`` = 1) or around the intersection of
the equator and the date line (``circlePoleSW`` = 0), from the ownship's latitude and longitude. We fly
``F16_control`` for SAS, autopilot, heading and course (the loop gives the lateral offset from the
course line), and ``F16_gnc`` for the ``circle`` mode with the equator/date-line navigator: its
position inputs are made from the flat-Earth NED position by the inverse of the file's own conversion
(60 nmi per degree, 6076.12 ft per nmi, longitude scaled by cos latitude), with the navigator's target
point at the circle's centre, so the file's navigator flies a 3 nmi circle around that point. The
polar navigator needs a position near the pole on a round Earth, which a flat-Earth State cannot give:
it is not offered.

**Units at the edge** (State SI → the files' units, once per tick): altitude ft (``altMsl`` =
``h_msl_m``), equivalent airspeed kt (``Vequiv`` = ``eas_mps``, KEAS as the file says), α, β, φ, θ, ψ
deg, body rates rad/s. Outputs: elevator, aileron and rudder deg (the aero file's ``el`` +TED, ``ail``
+left roll, ``rdr`` +TEL: the same signs as :class:`simulator.messages.Controls`, so only deg → rad)
and the power lever angle ``PWR`` % (throttle = PWR/100, the F-16 airframe's gearing).

**Pilot inputs.** The pilot's controls (trim plus input, airframe units) pass through the file's
surface mixer backwards: stick = −δe/25°, lateral stick = −δa/21.5°, pedal = (0.008 δa − δr)/30°
(undoing the aileron-rudder interconnect), throttle as is. With the autopilot off, the file adds the
trim stick and throttle to the pilot's; we give the pilot's absolute positions with zero trims (the same
sum, and the file's throttle input cannot be below 0, so a pilot could not pull the throttle below trim
otherwise). With the autopilot on, the file ignores the pilot and flies from ``longStkTrim`` and
``throttleTrim``, which are set from the trim the law is built on (the file invites it: its
modification D). The LQR's design point (``trimmedAlpha``, ``trimmedTheta``, ``trimmedKEAS``) is set
from the same trim, so the SAS holds that trim exactly; the gains stay the file's, designed at
10,013 ft and Mach 0.525.

**The airframe it flies.** The file's gains are high (79° of elevator per degree of pitch error, 98°
of aileron per rad/s of roll rate; the roll loop closes near 70 rad/s) and were designed for surfaces
that follow their commands: the DAVE-ML F-16 has no actuator model (there is no actuator file among
``F16_*.dml``). With the Stevens & Lewis actuators of ``f16.toml`` (first order, 20.2 rad/s, rate
limits 60-120 °/s) the closed loop is unstable whatever the loop rate (measured: SAS alone, a 0.01 rad/s
roll-rate disturbance grows to a ±60° bank oscillation within 5 s; with the lag alone the boundary is
τ ≈ 0.025 s; a 10 rad/s rate limit alone makes a limit cycle of ±8° of bank in a turn). So the law
flies the F-16 as NASA's check cases do: aircraft ``f16_checkcase`` is the F-16 with surfaces that
follow the commands (a 5 ms first-order lag, a rate limit that never binds: as close to none as RK4
integrates at 100 Hz), and the law refuses an F-16 whose surfaces lag more than
:data:`MAX_TIME_CONSTANT_S` or whose rate limit can bind.
The engine keeps its Stevens & Lewis power lag (the autopilot flies well with it). The loop must run
at 100 Hz or faster (:data:`MAX_DT_S`).

The file's law is static (no integrators, no filters): ``update`` is one call of the compiled
evaluator. Engagement at the trim is bumpless; elsewhere the LQR's output jumps to what the file
computes for the state (the file has no fader), less so because a mode engaged without targets holds
the present altitude, speed and track.
"""

from __future__ import annotations

import math
from typing import ClassVar

from simulator.actuators import Actuator
from simulator.aircraft import AircraftModel
from simulator.airframe import outputs
from simulator.autopilot.law import AutopilotError
from simulator.daveml import load_daveml
from simulator.daveml.aircraft import DEG, FT_M, DaveMLAircraft
from simulator.messages import AutopilotRequest, Controls, State
from simulator.runway import Runway
from simulator.trim import TrimResult
from simulator.turbulence import KT_MPS

NAME = "f16_daveml"

_COMMON_INPUTS = (
    "throttle", "longStk", "latStk", "pedal", "sasOn", "apOn", "keasCmd", "altCmd",
    "altMsl", "Vequiv", "alpha", "beta", "phi", "theta", "psi", "pb", "qb", "rb",
    "throttleTrim", "longStkTrim", "trimmedAlpha", "trimmedTheta", "trimmedKEAS",
)  # fmt: skip
CONTROL_INPUTS = (*_COMMON_INPUTS, "latOffset", "baseChiCmd")
"""Inputs of ``F16_control.dml`` we set, in the compiled function's order."""
GNC_INPUTS = (*_COMMON_INPUTS, "circlePoleSW", "ownshipN_deg", "ownshipE_deg")
"""Inputs of ``F16_gnc.dml`` we set (the equator/date-line navigator: ``circlePoleSW`` = 0)."""
OUTPUTS = ("el", "ail", "rdr", "PWR")
"""Elevator, aileron, rudder (deg) and power lever angle (%)."""

ELEVATOR_GEARING_DEG = -25.0
AILERON_GEARING_DEG = -21.5
RUDDER_GEARING_DEG = -30.0
AILERON_TO_RUDDER = 0.008
"""The file's surface mixer: el = −25 stick, ail = −21.5 lateral stick, rdr = −30 pedal + 0.008 ail."""

DEG_TO_FT = 60.0 * 6076.12
"""F16_gnc.dml's ``deg_to_ft``: feet per degree of latitude (and of longitude at the equator)."""
CIRCLE_RADIUS_M = 3.0 * 6076.12 * FT_M
"""F16_gnc.dml's ``circleRadius_ft`` (3 nmi), m."""

MODES = {
    "sas": "LQR stability augmentation about the trim (stick and throttle from ΔKEAS, Δα, q, Δθ; "
    "lateral stick and pedal from φ, β, p, r); the pilot flies through it",
    "autopilot": "three-axis autopilot (engages the SAS, ignores the pilot): holds altitude_m "
    "(pitch command ±5°), eas_mps (KEAS) and heading_rad (track angle ψ + β, bank command ±30°)",
    "course": "the autopilot tracks a course line: course_rad through (course_north_m, "
    "course_east_m), intercept −0.01 °/ft of lateral offset, ±30° (engages the autopilot)",
    "circle": "the autopilot flies F16_gnc.dml's navigator: a 3 nmi counter-clockwise circle around "
    "(circle_north_m, circle_east_m) (engages the autopilot)",
}
_ORDER = tuple(MODES)
_LATERAL = ("course", "circle")
_AUTOPILOT_MODES = ("autopilot", *_LATERAL)

CHECKCASE_AIRCRAFT = "f16_checkcase"
"""The library F-16 with the check cases' surfaces (``data/aircraft/f16_checkcase.toml``)."""
MAX_TIME_CONSTANT_S = 0.01
"""The slowest surface lag the law is flown on, s (unstable beyond about 0.025 s, see the module)."""
MAX_DT_S = 0.01
"""The longest loop step the law is flown at, s (100 Hz: the roll loop closes near 70 rad/s, and the
check-case surfaces' lag needs it)."""

_POSITION_LIMIT_M = 1.0e7
TARGET_RANGES: dict[str, tuple[str, float, float, str]] = {
    "altitude_m": ("autopilot", 500.0, 9000.0, "m (captured exactly from 10,013 ft, measured)"),
    "eas_mps": ("autopilot", 120.0, 200.0, "m/s EAS (233-389 KEAS; the design is 148 m/s)"),
    "heading_rad": ("autopilot", -2.0 * math.pi, 2.0 * math.pi, "rad true track"),
    "course_rad": ("course", -2.0 * math.pi, 2.0 * math.pi, "rad true"),
    "course_north_m": ("course", -_POSITION_LIMIT_M, _POSITION_LIMIT_M, "m NED"),
    "course_east_m": ("course", -_POSITION_LIMIT_M, _POSITION_LIMIT_M, "m NED"),
    "circle_north_m": ("circle", -_POSITION_LIMIT_M, _POSITION_LIMIT_M, "m NED"),
    "circle_east_m": ("circle", -_POSITION_LIMIT_M, _POSITION_LIMIT_M, "m NED"),
}
"""Target → (the mode it belongs to, lowest, highest, unit and why). Measured from the design point
(100 Hz): altitude commands of 500 m and 9000 m are captured exactly (the climb at the ±5° pitch
limit); the file's proportional loops hold a speed command with a standing altitude error (−14 m at
120 m/s EAS, +12 m at 200 m/s; −15 m at 100 m/s and still sinking after 180 s, so not offered)."""


def _wrap_pi(angle_rad: float) -> float:
    """The angle in (−π, π] (the file unwraps a track error only once)."""
    return math.pi - (math.pi - angle_rad) % (2.0 * math.pi)


def is_f16(model: AircraftModel) -> bool:
    """True for an aircraft flown from the F-16's DAVE-ML aero file (the law's gains are the F-16's)."""
    return isinstance(model, DaveMLAircraft) and model.aero.name.startswith("F-16")


def navigator_position_deg(north_m: float, east_m: float) -> tuple[float, float]:
    """(latitude, longitude) deg for F16_gnc.dml's equator/date-line navigator of a point ``north_m``,
    ``east_m`` from the circle's centre: the inverse of the file's own conversion to feet
    (``ownshipN_ft = lat deg_to_ft``, ``ownshipE_ft = (lon ∓ 180) deg_to_ft cos(lat)``)."""
    lat_deg = north_m / FT_M / DEG_TO_FT
    east_of_date_line = east_m / FT_M / (DEG_TO_FT * math.cos(math.radians(lat_deg)))
    return lat_deg, east_of_date_line - 180.0 if east_of_date_line >= 0.0 else east_of_date_line + 180.0


def _surfaces_problem(model: DaveMLAircraft) -> str:
    """Why the law cannot fly this F-16's surfaces, or "" (see the module docstring)."""
    for name in ("elevator", "aileron", "rudder"):
        actuator: Actuator = getattr(model, name)
        lag = actuator.time_constant_s  # a DAVE-ML aircraft's actuators are first order
        never_binds = 2.0 * actuator.max_rad / lag if lag > 0.0 else 0.0  # full travel in one lag
        if lag > MAX_TIME_CONSTANT_S or actuator.rate_max_radps < never_binds:
            return (
                f"its {name} actuator (time constant {lag:g} s, rate limit "
                f"{math.degrees(actuator.rate_max_radps):g} deg/s) is too slow for the file's gains, "
                f"which were designed for surfaces that follow their commands (time constant <= "
                f"{MAX_TIME_CONSTANT_S:g} s and a rate limit that never binds; the closed loop is "
                f"unstable otherwise): fly aircraft {CHECKCASE_AIRCRAFT!r}, the F-16 of NASA's check cases"
            )
    return ""


class F16DaveMLLaw:
    """The :class:`simulator.autopilot.law.ControlLaw` ``"f16_daveml"``: NASA's F-16 SAS and autopilot.

    Built on a trim of the F-16 (``trim``: its state and controls); see the module docstring for how the
    State and the pilot's controls enter the files and how the outputs come back.
    """

    name = NAME
    axes: ClassVar[dict[str, tuple[str, ...]]] = {
        "pitch": _AUTOPILOT_MODES,
        "roll": _AUTOPILOT_MODES,
        "yaw": _AUTOPILOT_MODES,
    }
    """Modes a pilot's input on each axis overrides (the stage's pilot override): the file's autopilot
    ignores the pilot on every axis, so any axis drops it; the SAS stays, the pilot flies through it."""

    def __init__(self, model: AircraftModel, trim: TrimResult) -> None:
        if not is_f16(model):
            raise AutopilotError(
                f"the {NAME} law flies only the F-16 (its gains and surface gearing are the F-16's "
                f"DAVE-ML model's); aircraft {getattr(model, 'key', model)!r} is not"
            )
        assert isinstance(model, DaveMLAircraft)
        problem = _surfaces_problem(model)
        if problem:
            raise AutopilotError(f"the {NAME} law cannot fly this F-16: {problem}")
        self._control = load_daveml("F16_control.dml").compile(CONTROL_INPUTS, OUTPUTS)
        self._gnc = load_daveml("F16_gnc.dml").compile(GNC_INPUTS, OUTPUTS)
        c = trim.controls
        alpha_deg, theta_deg = math.degrees(trim.alpha_rad), math.degrees(trim.theta_rad)
        x = trim.state
        keas = outputs(model, x, c).eas_mps / KT_MPS
        self._trim_stick = c.elevator_rad / DEG / ELEVATOR_GEARING_DEG
        self._trim_throttle = c.throttle
        self.design_point = (alpha_deg, theta_deg, keas)
        """The LQR's reference, the trim's: (``trimmedAlpha``, ``trimmedTheta`` deg, ``trimmedKEAS`` kt)."""
        self._sas = False
        self._ap = False
        self._lateral = ""  # "", "course" or "circle"
        self._targets: dict[str, float] = {}

    # ------------------------------------------------------------------------------------------------
    # modes and targets
    # ------------------------------------------------------------------------------------------------

    def modes(self) -> dict[str, str]:
        """Every mode the law offers -> what it does."""
        return dict(MODES)

    def engaged(self) -> tuple[str, ...]:
        """The engaged modes, in :data:`MODES` order (the SAS is on whenever the autopilot is)."""
        on = {"sas": self._sas, "autopilot": self._ap, self._lateral: bool(self._lateral)}
        return tuple(mode for mode in _ORDER if on.get(mode))

    def targets(self) -> dict[str, float]:
        """The engaged modes' targets, SI (altitude m, EAS m/s, angles rad, NED positions m)."""
        return dict(self._targets)

    def disengage_all(self, reason: str) -> None:
        """Drop every mode; the next update flies the pilot through the unaugmented mixer."""
        self._sas = self._ap = False
        self._lateral = ""
        self._targets = {}

    def request(self, request: AutopilotRequest, state: State) -> None:
        """Disengage, engage, then set targets, all or nothing (see :data:`MODES`, :data:`TARGET_RANGES`).

        A mode engaged without targets holds the present altitude, equivalent airspeed and track
        (ψ + β, the file's track estimate), a course line along the present track through the present
        position, a circle whose centre is 3 nmi to the left of the present track (already on it).
        """
        for name in (*request.disengage, *request.engage):
            if name not in MODES and not (name == "all" and name in request.disengage):
                raise AutopilotError(f"unknown mode {name!r}; the {NAME} law offers {', '.join(MODES)}")
        sas, ap, lateral = self._sas, self._ap, self._lateral
        targets = dict(self._targets)
        drop = set(MODES) if "all" in request.disengage else set(request.disengage)
        if "sas" in drop and ap and "autopilot" not in drop:
            raise AutopilotError("the autopilot needs the SAS: disengage the autopilot with it")
        if "sas" in drop:
            sas = False
        if "autopilot" in drop:
            ap, lateral = False, ""
        if lateral in drop:
            lateral = ""
        engage = set(request.engage)
        lateral_engage = [mode for mode in _LATERAL if mode in engage]
        if len(lateral_engage) > 1:
            raise AutopilotError("course and circle both steer the lateral axis: engage one of them")
        if "sas" in engage:
            sas = True
        if not ap and ("autopilot" in engage or lateral_engage):
            ap, sas, targets = True, True, self._hold(state)
        if lateral_engage:
            lateral = lateral_engage[0]
        if ap:
            targets = {k: v for k, v in targets.items() if TARGET_RANGES[k][0] in ("autopilot", lateral)}
            if lateral:
                targets.pop("heading_rad", None)
                if not any(TARGET_RANGES[k][0] == lateral for k in targets):
                    targets.update(self._hold_lateral(lateral, state))
            else:
                targets.setdefault("heading_rad", self._track_rad(state))
        else:
            targets = {}
        active = ("autopilot", lateral) if ap else ()
        for key, value in request.targets.items():
            if key not in TARGET_RANGES:
                raise AutopilotError(
                    f"unknown target {key!r}; the {NAME} law takes {', '.join(TARGET_RANGES)}"
                )
            mode, low, high, unit = TARGET_RANGES[key]
            if mode not in active or (key == "heading_rad" and lateral):
                needs = "autopilot without course or circle" if key == "heading_rad" else mode
                raise AutopilotError(f"target {key!r} needs the {needs} mode engaged")
            if not (math.isfinite(value) and low <= value <= high):
                raise AutopilotError(f"target {key} = {value!r} is outside {low:g}..{high:g} {unit}")
            targets[key] = value
        self._sas, self._ap, self._lateral, self._targets = sas, ap, lateral, targets

    @staticmethod
    def _track_rad(state: State) -> float:
        return _wrap_pi(state.euler_rad[2] + state.beta_rad)

    def _hold(self, state: State) -> dict[str, float]:
        return {"altitude_m": state.h_msl_m, "eas_mps": state.eas_mps, "heading_rad": self._track_rad(state)}

    def _hold_lateral(self, lateral: str, state: State) -> dict[str, float]:
        north, east = state.position_ned_m[0], state.position_ned_m[1]
        track = self._track_rad(state)
        if lateral == "course":
            return {"course_rad": track, "course_north_m": north, "course_east_m": east}
        left = track - 0.5 * math.pi
        return {
            "circle_north_m": north + CIRCLE_RADIUS_M * math.cos(left),
            "circle_east_m": east + CIRCLE_RADIUS_M * math.sin(left),
        }

    # ------------------------------------------------------------------------------------------------
    # the tick
    # ------------------------------------------------------------------------------------------------

    def update(self, state: State, pilot: Controls) -> Controls:
        """The surface and throttle commands of the file for this tick (see the module docstring)."""
        ap = self._ap
        t = self._targets
        ail_pilot_deg = pilot.aileron_rad / DEG
        stick = pilot.elevator_rad / DEG / ELEVATOR_GEARING_DEG
        lat_stick = ail_pilot_deg / AILERON_GEARING_DEG
        pedal = (pilot.rudder_rad / DEG - AILERON_TO_RUDDER * ail_pilot_deg) / RUDDER_GEARING_DEG
        if ap:  # the file ignores the pilot and flies from the trim
            stick_trim, throttle_trim = self._trim_stick, self._trim_throttle
            alt_cmd_ft, keas_cmd = t["altitude_m"] / FT_M, t["eas_mps"] / KT_MPS
        else:  # the pilot's absolute positions, zero trims: the file's sum is the pilot's
            stick_trim = throttle_trim = alt_cmd_ft = keas_cmd = 0.0
        phi, theta, psi = state.euler_rad
        common = (
            pilot.throttle - throttle_trim, stick - stick_trim, lat_stick, pedal,
            1.0 if self._sas else 0.0, 1.0 if ap else 0.0,
            keas_cmd, alt_cmd_ft, state.h_msl_m / FT_M,
            state.eas_mps / KT_MPS,
            state.alpha_rad / DEG, state.beta_rad / DEG, phi / DEG, theta / DEG, psi / DEG,
            *state.omega_body_radps, throttle_trim, stick_trim, *self.design_point,
        )  # fmt: skip
        lateral = self._lateral
        north, east = state.position_ned_m[0], state.position_ned_m[1]
        if lateral == "circle":
            lat_deg, lon_deg = navigator_position_deg(north - t["circle_north_m"], east - t["circle_east_m"])
            el, ail, rdr, pwr = self._gnc(*common, 0.0, lat_deg, lon_deg)
        else:
            if lateral == "course":
                course = t["course_rad"]
                dn, de = north - t["course_north_m"], east - t["course_east_m"]
                offset_ft = (de * math.cos(course) - dn * math.sin(course)) / FT_M  # + right of the line
            else:
                course = t["heading_rad"] if ap else 0.0
                offset_ft = 0.0
            el, ail, rdr, pwr = self._control(*common, offset_ft, _wrap_pi(course) / DEG)
        return Controls(
            elevator_rad=el * DEG, aileron_rad=ail * DEG, rudder_rad=rdr * DEG, throttle=pwr * 0.01
        )


def make_f16_daveml(model: AircraftModel, trim: TrimResult, dt_s: float, runway: Runway) -> F16DaveMLLaw:
    """The ``"f16_daveml"`` law for the loop's registry (``dt_s`` and ``runway`` are the registry's
    common arguments: the file's law is static and flies no approach). Raises
    :class:`simulator.autopilot.law.AutopilotError` for any aircraft but the F-16."""
    if not 0.0 < dt_s <= MAX_DT_S:
        raise AutopilotError(
            f"the {NAME} law needs a loop step in (0, {MAX_DT_S:g}] s (100 Hz or faster), got {dt_s!r} s"
        )
    return F16DaveMLLaw(model, trim)
