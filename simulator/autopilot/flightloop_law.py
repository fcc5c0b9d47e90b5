"""Our autopilot, "flightloop": the loops of :mod:`simulator.autopilot.design` flown as discrete elements
with their limits, a mode state machine and bumpless engagement.

Modes (one per axis group; engaging a mode of a group drops the other of that group):

* SAS, each on its own: ``pitch_damper`` (δe += k_q q on the pilot's elevator), ``roll_damper``
  (δa += k_p p), ``yaw_damper`` (δr += k_r washout(r)), ``turn_coordination`` (sideslip to zero by
  rudder, PI on β). A pitch-axis mode flies its pitch damper as its inner loop, a roll-axis mode its
  roll damper; a roll-axis mode also engages the yaw damper (its loops were designed with it closed).
* pitch axis: ``pitch_hold`` (``pitch_rad``), ``vertical_speed`` (``vertical_speed_mps``),
  ``altitude_hold`` (``altitude_m``; acquires the altitude at ``vertical_speed_mps``, the select rate,
  then holds it: engaged shows ``altitude_acquire`` until the capture, then ``altitude_hold``),
* roll axis: ``roll_hold`` (``bank_rad``), ``heading_hold`` (``heading_rad``: turns the short way,
  bank within ``bank_limit_rad``), ``course`` (``course_rad``: captures and tracks the line of that
  course through ``course_north_m``, ``course_east_m``, intercepting at up to 30 deg),
* speed: ``cas_hold`` (``cas_mps``, by throttle),
* approach to the run's runway: ``localiser`` and ``glide_slope`` arm (engaged shows
  ``localiser_armed``/``glide_slope_armed``; the roll or pitch mode engaged meanwhile keeps flying,
  heading hold or altitude hold at the present value if none is) and capture the centre line when the
  lateral deviation is within the course loop's intercept range, the glide slope when within
  ``0.5 · select rate / k_h`` of it; then track them. The deviations are linear (m), from
  :class:`simulator.runway.Runway`, so the loop gain does not grow as the runway nears.

A mode engaged without a target holds the value the aircraft has when it engages. Every element starts
where its surface (or command) is at engagement, its integral holding the difference, so a mode
engaged at the present value moves nothing and a new target moves the surface by the loop's
proportional part, no more; a mode changing within an axis (vertical speed to altitude, altitude to
glide slope) keeps the inner loops' states. The course and localiser loops start their integral at
zero (the intercept follows from the deviation; the bank command is rate limited).

Targets out of their range are refused with the range (:class:`~simulator.autopilot.law.AutopilotError`), via
:class:`~simulator.autopilot.modeset.ModeSet`; cas_mps is limited to the design points' range, altitude
to ±3000 m of the design altitude.

Beyond the linear design (nonlinear, inactive in small motions): pitch-attitude commands move at most
3 deg/s and bank commands 5 deg/s; the roll loop weights its command by 0.5 in the proportional term;
the course loops integrate only near the line; the vertical-speed modes have a speed protection above
1.2 Vs1 (:meth:`FlightloopLaw._speed_protection`).

When the power is not enough for the vertical speed asked (level trims at full power 30 m up: the C172
climbs 2.6 m/s at 30 m/s, 3.5 m/s from 34 m/s, at most 4.8 m/s; the Navion at most 3.3 m/s), the modes
trade speed, as a real autopilot's: the pitch loop holds the vertical speed and the speed decays until
the speed protection takes the climb command down, (V/g) ω_p (CAS − 1.2 Vs1). The aircraft then climbs
at what its power gives near its best-angle-of-climb speed, and captures the target once it is there or
the power is added; it never asks for a descent above 1.2 Vs1, the bottom of the normal envelope, and
below it trades height for speed. The law announces it (a notice, the stage's ``autopilot_capture``
Event) when the protection starts limiting the climb and when it lets go.

Gains come from :func:`simulator.autopilot.design.design_gains`, scheduled over the tick's q̄.
"""

from __future__ import annotations

import math

from simulator.aircraft import AircraftModel
from simulator.atmosphere import calibrated_airspeed_mps, isa
from simulator.autopilot.design import WASHOUT_TAU_S, design_gains, gain_schedule, stall_speed_mps
from simulator.autopilot.elements import PID, RateLimiter, Washout, clamp
from simulator.autopilot.modeset import ModeSet, ModeSpec
from simulator.messages import AutopilotRequest, Controls, State
from simulator.rigid_body import G0_MPS2
from simulator.runway import Runway
from simulator.trim import TrimError, TrimResult

INTERCEPT_MAX_RAD = math.radians(30.0)
"""Largest intercept angle of the course and localiser loops, rad."""
COURSE_INTEGRATE_RAD = math.radians(3.0)
"""The course and localiser loops integrate the deviation only once their proportional term asks for
less than this intercept: an intercept from afar then does not wind the integral up (no overshoot)."""
BANK_LIMIT_DEFAULT_RAD = math.radians(25.0)
SPEED_PROTECTION_RADPS = 0.1
"""Bandwidth of the speed protection of the vertical-speed modes (:meth:`FlightloopLaw._speed_protection`),
1/s: at least 3 times below every vertical-speed loop's crossover (Navion 0.31 rad/s, C172 0.52, at their
slowest design points), so the two loops do not fight; and a power-limited climb, where the protection's
climb command meets what the power gives, settles near the best-angle-of-climb speed (from the trims at
full power 30 m up: C172 39 m/s, its steepest climb 6.4 deg at 38-40 m/s; Navion 40 m/s, steepest 4.1
deg at 42-44 m/s). With 0.2 1/s the C172 engaged at 3.5 m/s just after lift-off stayed at 32 m/s,
climbing 3.0 m/s, and never reached its target."""
PROTECTION_STALL_FACTOR = 1.2
"""The speed protection's floor, CAS, as a multiple of the stall speed Vs1
(:func:`~simulator.autopilot.design.stall_speed_mps`): the bottom of the normal envelope (the take-off
safety speed's margin, FAR 25.107), where the protection asks for level flight and below which it asks
for a descent."""
PROTECTION_RELEASE_S = 5.0
"""The speed protection is announced off once its limit has stayed above the climb asked for this long, s
(in turbulence near the limit: one notice pair per 5 s at most, not one per tick)."""
PITCH_COMMAND_RATE_RADPS = math.radians(3.0)
"""Pitch-attitude commands move at most this fast (a new target pitches the aircraft smoothly), rad/s."""
ROLL_SETPOINT_WEIGHT = 0.5
"""The roll loop's proportional term acts on φ − 0.5 φ_c (its integral on φ − φ_c): the loop gain and
margins are those designed, the bank overshoots its command (and so the bank limit) less."""
ROLL_COMMAND_RATE_RADPS = math.radians(5.0)
"""Bank-angle commands move at most this fast (a comfortable roll-in, and no roll-loop overshoot of the
bank limit from a step command), rad/s."""
PITCH_RANGE_RAD = (math.radians(-15.0), math.radians(20.0))
ALTITUDE_SPAN_M = 3000.0
VS_MAX_PER_TAS = 0.12
"""Largest vertical speed command, as a fraction of the design trim's TAS (Navion 6.4 m/s)."""
VS_SELECT_PER_TAS = 0.05
"""Default altitude-acquire rate, fraction of the design trim's TAS (Navion 2.7 m/s, F-16 8.6 m/s)."""

PITCH_MODES = ("pitch_hold", "vertical_speed", "altitude_hold", "glide_slope")
ROLL_MODES = ("roll_hold", "heading_hold", "course", "localiser")
_PHASE_NAMES = {"altitude_acquire": "altitude_hold", "glide_slope_armed": "glide_slope",
                "localiser_armed": "localiser"}  # fmt: skip
"""Names engaged() shows for a mode's phase -> the mode's name (accepted in requests too)."""


def wrap_pi(angle_rad: float) -> float:
    """``angle_rad`` wrapped to [−π, π)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def _mode_set(trim: TrimResult, cas_range: tuple[float, float]) -> ModeSet:
    """The modes and their target ranges around the design trim ``trim``."""
    v0 = math.hypot(*trim.state[3:6])
    h0 = -trim.state[2]
    vs_max = VS_MAX_PER_TAS * v0
    vs = {"vertical_speed_mps": (-vs_max, vs_max)}
    select = {"vertical_speed_mps": (0.1 * vs_max, vs_max)}
    altitude = {"altitude_m": (max(30.0, h0 - ALTITUDE_SPAN_M), h0 + ALTITUDE_SPAN_M)}
    bank_limit = {"bank_limit_rad": (math.radians(5.0), math.radians(30.0))}
    angle = (-2.0 * math.pi, 2.0 * math.pi)
    far = (-1e7, 1e7)
    spec = ModeSpec
    return ModeSet({
        "pitch_damper": spec("pitch damper: q feedback on the pilot's elevator", {}, "pitch_damper"),
        "roll_damper": spec("roll damper: p feedback on the pilot's aileron", {}, "roll_damper"),
        "yaw_damper": spec("yaw damper: washed-out r feedback on the rudder", {}, "yaw_damper"),
        "turn_coordination": spec("sideslip to zero by rudder (PI on beta)", {}, "turn_coordination"),
        "pitch_hold": spec("hold pitch attitude pitch_rad", {"pitch_rad": PITCH_RANGE_RAD}, "pitch"),
        "vertical_speed": spec("hold vertical speed vertical_speed_mps (+ up)", vs, "pitch"),
        "altitude_hold": spec(
            "acquire altitude_m at the select rate vertical_speed_mps, then hold it", {**altitude, **select},
            "pitch",
        ),
        "glide_slope": spec("arm, capture and track the runway's glide slope", {}, "approach_pitch"),
        "roll_hold": spec("hold bank angle bank_rad", {"bank_rad": (-0.6, 0.6)}, "roll"),
        "heading_hold": spec(
            "turn the short way to heading_rad and hold it, bank within bank_limit_rad",
            {"heading_rad": angle, **bank_limit}, "roll",
        ),
        "course": spec(
            "capture and track the course_rad line through (course_north_m, course_east_m)",
            {"course_rad": angle, "course_north_m": far, "course_east_m": far, **bank_limit}, "roll",
        ),
        "localiser": spec("arm, capture and track the runway's centre line", bank_limit, "approach_roll"),
        "cas_hold": spec("hold calibrated airspeed cas_mps by throttle", {"cas_mps": cas_range}, "speed"),
    })  # fmt: skip


class FlightloopLaw:
    """The "flightloop" control law for one aircraft, loop step ``dt_s`` (s), runway ``runway``.

    ``trim`` is the run's start: the design points are spread around its airspeed at its altitude (or
    around the aircraft file's trim when none trims there, e.g. a start on the ground).
    """

    name = "flightloop"

    def __init__(self, model: AircraftModel, trim: TrimResult, dt_s: float, runway: Runway) -> None:
        try:
            points = design_gains(model, -trim.state[2], math.hypot(*trim.state[3:6]))
        except TrimError:  # the run starts where no design point trims (on the ground): the file's
            points = design_gains(model)
        self.schedule = gain_schedule(points)
        centre = points[len(points) // 2].trim
        self.runway = runway
        cas_range = (min(p.cas_mps for p in points), max(p.cas_mps for p in points))
        h_design = -centre.state[2]
        self.cas_protection = PROTECTION_STALL_FACTOR * calibrated_airspeed_mps(
            stall_speed_mps(model, h_design, math.hypot(*centre.state[3:6])), isa(h_design)
        )
        """The speed protection's floor, CAS m/s (:data:`PROTECTION_STALL_FACTOR` Vs1)."""
        self.modeset = _mode_set(centre, cas_range)
        v0 = math.hypot(*centre.state[3:6])
        self.vs_max = VS_MAX_PER_TAS * v0
        self.vs_select_default = VS_SELECT_PER_TAS * v0
        de, da = model.elevator_max_rad, model.aileron_max_rad
        self.theta_pid = PID(0.0, 0.0, 0.0, dt_s, out_min=-de, out_max=de)
        self.vs_pid = PID(0.0, 0.0, 0.0, dt_s, out_min=PITCH_RANGE_RAD[0], out_max=PITCH_RANGE_RAD[1])
        self.roll_pid = PID(0.0, 0.0, 0.0, dt_s, out_min=-da, out_max=da)
        self.course_pid = PID(0.0, 0.0, 0.0, dt_s, out_min=-INTERCEPT_MAX_RAD, out_max=INTERCEPT_MAX_RAD)
        dr = model.rudder_max_rad
        self.beta_pid = PID(0.0, 0.0, 0.0, dt_s, out_min=-dr, out_max=dr)
        self.cas_pid = PID(0.0, 0.0, 0.0, dt_s, out_min=0.0, out_max=1.0)
        self.washout = Washout(WASHOUT_TAU_S, dt_s)
        self.bank_rate = RateLimiter(ROLL_COMMAND_RATE_RADPS, dt_s)
        self.pitch_rate = RateLimiter(PITCH_COMMAND_RATE_RADPS, dt_s)
        self._engaged: tuple[str, ...] = ()
        self._targets: dict[str, float] = {}
        self.captured: set[str] = set()
        """Modes past their acquire/armed phase (altitude_hold, glide_slope, localiser)."""
        self.notices: list[str] = []
        """What the law did by itself since the stage last looked (captures, the speed protection); the
        stage drains it."""
        self._theta_cmd = 0.0
        self.protecting = False
        """The speed protection limits the climb command now (announced in :attr:`notices`)."""
        self._release_ticks = max(1, round(PROTECTION_RELEASE_S / dt_s))
        self._clear_ticks = 0
        """Ticks since the protection's limit last cut the climb command."""

    # -- the ControlLaw protocol ---------------------------------------------------------------

    def modes(self) -> dict[str, str]:
        """Every mode -> what it does."""
        return self.modeset.descriptions()

    def engaged(self) -> tuple[str, ...]:
        """The engaged modes; a mode in its acquire/armed phase shows the phase's name."""
        shown = []
        for mode in self._engaged:
            if mode == "altitude_hold" and mode not in self.captured:
                shown.append("altitude_acquire")
            elif mode in ("glide_slope", "localiser") and mode not in self.captured:
                shown.append(f"{mode}_armed")
            else:
                shown.append(mode)
        return tuple(shown)

    def targets(self) -> dict[str, float]:
        """The engaged modes' targets, SI."""
        return dict(self._targets)

    def disengage_all(self, reason: str) -> None:
        """Drop every mode; the next update flies the pilot."""
        self._engaged, self._targets = (), {}
        self.captured.clear()
        self.protecting = False

    def request(self, request: AutopilotRequest, state: State) -> None:
        """Apply ``request`` from ``state`` (the last published State), all or nothing (module doc)."""
        request = AutopilotRequest(
            engage=tuple(_PHASE_NAMES.get(m, m) for m in request.engage),
            disengage=tuple(_PHASE_NAMES.get(m, m) for m in request.disengage),
            targets=request.targets,
        )
        before = set(self._engaged)
        engage = list(request.engage)
        if any(m in ROLL_MODES for m in engage) and "yaw_damper" not in before:
            engage.append("yaw_damper")
        if "glide_slope" in engage and not (before - set(request.disengage)) & set(PITCH_MODES[:3]):
            if not set(engage) & set(PITCH_MODES[:3]):
                engage.append("altitude_hold")
        if "localiser" in engage and not (before - set(request.disengage)) & set(ROLL_MODES[:3]):
            if not set(engage) & set(ROLL_MODES[:3]):
                engage.append("heading_hold")
        request = AutopilotRequest(engage=tuple(engage), disengage=request.disengage, targets=request.targets)
        outcome = self.modeset.plan(request, self._engaged)
        targets = {t: v for t, v in self._targets.items() if self._owner_engaged(t, outcome.engaged)}
        for mode in outcome.newly_engaged:
            for target, value in self._present(mode, state).items():
                targets.setdefault(target, value)  # one another engaged mode holds (bank limit) is kept
        targets.update(outcome.targets)
        for name in ("heading_rad", "course_rad"):
            if name in targets:
                targets[name] = wrap_pi(targets[name])
        self._engage(outcome.engaged, targets, before, state, set(request.targets))

    def update(self, state: State, pilot: Controls) -> Controls:
        """This tick's controls (module docstring)."""
        if not self._engaged:
            return pilot
        g = self.schedule(state.qbar_pa)
        engaged, t = self._engaged, self._targets
        p, q, r = state.omega_body_radps
        phi, theta, psi = state.euler_rad
        elevator, aileron, rudder, throttle = (
            pilot.elevator_rad,
            pilot.aileron_rad,
            pilot.rudder_rad,
            pilot.throttle,
        )
        pitch_mode = next(self._pitch_flying(), None)
        if pitch_mode is not None:
            if pitch_mode == "pitch_hold":
                theta_cmd = t["pitch_rad"]
            else:
                self.vs_pid.set_gains(g["k_vs"], g["k_vs"] * g["wi_vs"], 0.0)
                h_dot_cmd = self._protected(self._h_dot_cmd(pitch_mode, state, g), state)
                theta_cmd = self.vs_pid.update(h_dot_cmd + state.v_ned_mps[2]) + g["k_ff"] * h_dot_cmd
            theta_cmd = self.pitch_rate.update(theta_cmd)
            self._theta_cmd = theta_cmd
            self.theta_pid.set_gains(g["k_theta"], g["k_theta"] * g["wi_theta"], 0.0)
            elevator = self.theta_pid.update(theta - theta_cmd) + g["k_q"] * q
        elif "pitch_damper" in engaged:
            elevator += g["k_q"] * q
        self._check_glide_slope_capture(state, g)
        roll_mode = next(self._roll_flying(), None)
        if roll_mode is not None:
            if roll_mode == "roll_hold":
                phi_cmd = t["bank_rad"]
            else:
                psi_cmd = t.get("heading_rad", psi)
                if roll_mode in ("course", "localiser"):
                    course, across = self._course_line(roll_mode, state)
                    near = g["k_y"] * abs(across) < COURSE_INTEGRATE_RAD  # integrate on the line only
                    self.course_pid.set_gains(g["k_y"], g["k_y"] * g["wi_y"] if near else 0.0, 0.0)
                    psi_cmd = course + self.course_pid.update(-across)
                limit = t.get("bank_limit_rad", BANK_LIMIT_DEFAULT_RAD)
                phi_cmd = clamp(g["k_psi"] * wrap_pi(psi_cmd - psi), -limit, limit)
            phi_cmd = self.bank_rate.update(phi_cmd)
            self.roll_pid.set_gains(g["k_phi"], g["k_phi"] * g["wi_phi"], 0.0)
            aileron = self.roll_pid.update(phi - phi_cmd, phi - ROLL_SETPOINT_WEIGHT * phi_cmd) + g["k_p"] * p
        elif "roll_damper" in engaged:
            aileron += g["k_p"] * p
        self._check_localiser_capture(state, g)
        if "yaw_damper" in engaged:
            rudder += g["k_r"] * self.washout.update(r)
        if "turn_coordination" in engaged:
            self.beta_pid.set_gains(g["k_beta"], g["k_beta"] * g["wi_beta"], 0.0)
            rudder += self.beta_pid.update(-state.beta_rad)
        if "cas_hold" in engaged:
            self.cas_pid.set_gains(g["k_v"], g["k_v"] * g["wi_v"], 0.0)
            throttle = self.cas_pid.update(t["cas_mps"] - _cas(state))
        return Controls(elevator_rad=elevator, aileron_rad=aileron, rudder_rad=rudder, throttle=throttle)

    # -- modes -----------------------------------------------------------------------------------

    def _pitch_flying(self):
        """The pitch-axis mode that flies the elevator now (an armed glide slope leaves it to the other)."""
        for mode in self._engaged:
            if mode in PITCH_MODES and (mode != "glide_slope" or mode in self.captured):
                yield mode

    def _roll_flying(self):
        for mode in self._engaged:
            if mode in ROLL_MODES and (mode != "localiser" or mode in self.captured):
                yield mode

    def _owner_engaged(self, target: str, engaged: tuple[str, ...]) -> bool:
        return any(target in self.modeset.specs[m].targets for m in engaged)

    def _present(self, mode: str, state: State) -> dict[str, float]:
        """The targets a newly engaged ``mode`` holds: the aircraft's present values (within range)."""
        spec = self.modeset.specs[mode].targets

        def held(name: str, value: float) -> float:
            low, high = spec[name]
            return clamp(value, low, high)

        phi, theta, psi = state.euler_rad
        vn, ve, vd = state.v_ned_mps
        if mode == "pitch_hold":
            return {"pitch_rad": held("pitch_rad", theta)}
        if mode == "vertical_speed":
            return {"vertical_speed_mps": held("vertical_speed_mps", -vd)}
        if mode == "altitude_hold":
            return {
                "altitude_m": held("altitude_m", state.h_msl_m),
                "vertical_speed_mps": self.vs_select_default,
            }
        if mode == "roll_hold":
            return {"bank_rad": held("bank_rad", phi)}
        if mode == "heading_hold":
            return {"heading_rad": psi, "bank_limit_rad": BANK_LIMIT_DEFAULT_RAD}
        if mode == "course":
            n, e, _ = state.position_ned_m
            return {"course_rad": math.atan2(ve, vn), "course_north_m": n, "course_east_m": e,
                    "bank_limit_rad": BANK_LIMIT_DEFAULT_RAD}  # fmt: skip
        if mode == "localiser":
            return {"bank_limit_rad": BANK_LIMIT_DEFAULT_RAD}
        if mode == "cas_hold":
            return {"cas_mps": held("cas_mps", _cas(state))}
        return {}

    def _engage(
        self,
        engaged: tuple[str, ...],
        targets: dict[str, float],
        before: set[str],
        state: State,
        asked: set[str],
    ) -> None:
        """Take the new modes and targets; start every newly flying element from the present value."""
        g = self.schedule(state.qbar_pa)
        old_pitch = next(self._pitch_flying(), None)
        old_roll = next(self._roll_flying(), None)
        new = set(engaged) - before
        self.captured = {m for m in self.captured if m in engaged and m not in new}
        if "altitude_m" in asked:
            self.captured.discard("altitude_hold")  # a new altitude is acquired again
        self._engaged, self._targets = engaged, targets
        p, q, r = state.omega_body_radps
        theta = state.euler_rad[1]
        controls = state.controls
        pitch = next(self._pitch_flying(), None)
        if pitch is not None and (pitch != old_pitch or pitch in new):
            self.protecting = False
            theta_cmd = theta if old_pitch is None else self._theta_cmd
            if old_pitch is None:
                self.theta_pid.reset(controls.elevator_rad - g["k_q"] * q, 0.0)
                self.pitch_rate.reset(theta)
            if pitch != "pitch_hold" and old_pitch in (None, "pitch_hold"):
                # θ_c stays where it is for ḣ_c = ḣ: the vertical-speed loop's integral takes the rest
                self.vs_pid.reset(theta_cmd + g["k_ff"] * state.v_ned_mps[2], 0.0)
            self._theta_cmd = theta_cmd
        roll = next(self._roll_flying(), None)
        if roll is not None and old_roll is None:
            phi = state.euler_rad[0]
            self.roll_pid.reset(controls.aileron_rad - g["k_p"] * p, 0.0, (1.0 - ROLL_SETPOINT_WEIGHT) * phi)
            self.bank_rate.reset(state.euler_rad[0])
        if roll in ("course", "localiser") and (roll != old_roll or roll in new):
            self.course_pid.reset(0.0, 0.0)  # the intercept starts from the deviation alone
        if "yaw_damper" in new:
            self.washout.reset(0.0, r)
        if "turn_coordination" in new:
            self.beta_pid.reset(0.0, 0.0)
        if "cas_hold" in new:
            self.cas_pid.reset(controls.throttle, 0.0)

    def _h_dot_cmd(self, mode: str, state: State, g: dict[str, float]) -> float:
        """The vertical speed the pitch mode asks for, m/s (+ up); altitude captures happen here."""
        t = self._targets
        if mode == "vertical_speed":
            return t["vertical_speed_mps"]
        select = max(abs(t["vertical_speed_mps"]), 0.1 * self.vs_max)
        if mode == "altitude_hold":
            wanted = g["k_h"] * (t["altitude_m"] - state.h_msl_m)
            if "altitude_hold" not in self.captured and abs(wanted) <= select:
                self.captured.add("altitude_hold")
                off = state.h_msl_m - t["altitude_m"]  # the capture's start: the climb asked for is in reach
                self.notices.append(f"altitude {t['altitude_m']:.1f} m captured {off:+.1f} m from it")
            return clamp(wanted, -select, select)
        deviation, descent = self._glide_slope(state)
        return clamp(-descent - g["k_h"] * deviation, -self.vs_max, self.vs_max)

    def _speed_protection(self, state: State) -> float:
        """The largest vertical speed the speed protection allows, m/s: (V/g) ω_p (CAS − 1.2 Vs1), the
        speed error over the time 1/ω_p as a climb rate of the same energy (the energy rate is
        ḣ + V V̇/g): it trades height for speed as the CAS nears 1.2 Vs1 (a climb asked for beyond the
        power, or a sustained downdraft at full throttle, would otherwise have the pitch loop pitch up
        until the speed is gone), and asks for level flight at 1.2 Vs1 (module docstring)."""
        return state.tas_mps / G0_MPS2 * SPEED_PROTECTION_RADPS * (_cas(state) - self.cas_protection)

    def _protected(self, h_dot_cmd: float, state: State) -> float:
        """``h_dot_cmd`` (m/s, + up) within the speed protection's limit; a notice when the protection
        starts limiting it and when it has not for :data:`PROTECTION_RELEASE_S`."""
        limit = self._speed_protection(state)
        self._clear_ticks = 0 if limit < h_dot_cmd else self._clear_ticks + 1
        if not self.protecting and limit < h_dot_cmd:
            self.protecting = True
            self.notices.append(
                f"speed protection: climb limited to {limit:.1f} m/s (asked {h_dot_cmd:.1f}) at CAS "
                f"{_cas(state):.1f} m/s, trading climb for speed above {self.cas_protection:.1f} m/s"
            )
        elif self.protecting and self._clear_ticks >= self._release_ticks:
            self.protecting = False
            self.notices.append(f"speed protection off at CAS {_cas(state):.1f} m/s")
        return min(h_dot_cmd, limit)

    def _glide_slope(self, state: State) -> tuple[float, float]:
        """(height above the glide slope, m; the descent rate that follows it at this ground speed, m/s)."""
        rw = self.runway
        deviation = rw.height_above_glide_slope_m(state.position_ned_m)
        return deviation, rw.glide_slope_descent_mps(state.v_ned_mps)

    def _course_line(self, mode: str, state: State) -> tuple[float, float]:
        """(course of the line, rad; lateral deviation from it, m, + right of it looking along it)."""
        if mode == "localiser":
            line = self.runway
        else:
            t = self._targets
            line = Runway(
                threshold_ned_m=(t["course_north_m"], t["course_east_m"], 0.0), heading_rad=t["course_rad"]
            )
        return line.heading_rad, line.along_across_m(state.position_ned_m)[1]

    def _check_glide_slope_capture(self, state: State, g: dict[str, float]) -> None:
        if "glide_slope" not in self._engaged or "glide_slope" in self.captured:
            return
        deviation, _ = self._glide_slope(state)
        if abs(deviation) <= 0.5 * self.vs_select_default / g["k_h"]:
            self.captured.add("glide_slope")
            self._engaged = tuple(m for m in self._engaged if m not in PITCH_MODES[:3])
            self._targets.pop("altitude_m", None)
            self._targets.pop("pitch_rad", None)
            self.notices.append(f"glide slope captured {deviation:+.1f} m from it")

    def _check_localiser_capture(self, state: State, g: dict[str, float]) -> None:
        if "localiser" not in self._engaged or "localiser" in self.captured:
            return
        _, across = self._course_line("localiser", state)
        if g["k_y"] * abs(across) <= INTERCEPT_MAX_RAD:
            self.captured.add("localiser")
            self._engaged = tuple(m for m in self._engaged if m not in ROLL_MODES[:3])
            for name in ("heading_rad", "bank_rad", "course_rad", "course_north_m", "course_east_m"):
                self._targets.pop(name, None)
            self.course_pid.reset(0.0, 0.0)
            self.notices.append(f"localiser captured {across:+.1f} m from the centre line")


def _cas(state: State) -> float:
    """The State's calibrated airspeed, m/s."""
    return calibrated_airspeed_mps(state.tas_mps, isa(state.h_msl_m))


def make_law(model: AircraftModel, trim: TrimResult, dt_s: float, runway: Runway) -> FlightloopLaw:
    """The stage's factory for "flightloop"."""
    return FlightloopLaw(model, trim, dt_s, runway)
