"""The sim's autopilot stage: the control law the loop flies, its requests, status and pilot override.

Each tick the sim node calls :meth:`AutopilotStage.on_tick` between the pilot's controls and the
airframe step, in the loop's thread:

1. requests queued by the ``autopilot`` command (Zenoh's threads) or by the run's configuration are
   applied, in order, from the tick's State (all or nothing each; the command's reply reports the
   outcome: the modes and targets after it, or the law's error naming the refused part and its range);
2. pilot override: a stick or pedal deflection beyond :data:`OVERRIDE_DEFLECTION` disengages the modes
   of that axis (:data:`AXIS_MODES`, or the law's own ``axes``), with an Event saying so, as an
   autopilot disconnects when the pilot fights it;
3. the law's controls for the tick, with the wheel brakes and the flaps of ``controls`` (the pilot's
   and the sim's: a law flies the surfaces and the throttle only);
4. ``AutopilotStatus`` on topic ``autopilot`` when the modes or targets change and every
   :data:`STATUS_PERIOD_S` of sim time while any mode is engaged; an Event on every change, and an
   ``autopilot_capture`` Event (with a status) for what the law did by itself, its ``notices`` (ours:
   captures, and its speed protection taking over and letting go).

The law is built on first use (designing ours takes a few seconds: the first ``autopilot`` command
waits for it, so give that command a timeout of some seconds); a run with ``SimConfig.autopilot``
requests builds it before its first tick. Without any request the stage costs one attribute test
per tick.

Laws are registered in :data:`LAWS` by name: ``"module:function"`` of a factory
``(model, trim, dt_s, runway) -> ControlLaw``, imported when the law is built.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import msgspec
import zenoh

from simulator import messages
from simulator.aircraft import AircraftModel
from simulator.autopilot.law import AutopilotError, ControlLaw
from simulator.bus import key
from simulator.messages import AutopilotRequest, AutopilotStatus, CommandReply, Controls, PilotInput, State
from simulator.runway import Runway
from simulator.trim import TrimResult

LAWS: dict[str, str] = {
    "flightloop": "simulator.autopilot.flightloop_law:make_law",
    "f16_daveml": "simulator.autopilot.f16_reference:make_f16_daveml",
    "lqr": "simulator.autopilot.lqr:make_law",
    "ndi": "simulator.autopilot.ndi:make_law",
}
"""Law name -> ``"module:function"`` of its factory ``(model, trim, dt_s, runway) -> ControlLaw``."""

OVERRIDE_DEFLECTION = 0.1
"""|stick_pitch|, |stick_roll| or |pedal| (normalised) beyond which the pilot overrides that axis."""
AXIS_MODES: dict[str, tuple[str, ...]] = {
    "pitch": ("pitch_hold", "vertical_speed", "altitude_hold", "altitude_acquire", "glide_slope",
              "glide_slope_armed"),
    "roll": ("roll_hold", "heading_hold", "course", "localiser", "localiser_armed"),
    "yaw": ("turn_coordination",),
}  # fmt: skip
"""Modes each pilot axis overrides (stick_pitch: pitch, stick_roll: roll, pedal: yaw), for laws that
do not give their own ``axes``."""
STATUS_PERIOD_S = 0.5
REQUEST_WAIT_S = 2.0
"""How long a command waits for the loop to take its request before applying it itself (a paused or
finished run has no ticks)."""

EventSink = Callable[[int, str, str], None]


def law_factory(name: str) -> Callable[[AircraftModel, TrimResult, float, Runway], ControlLaw]:
    """The factory of the law registered as ``name``; ValueError naming the known laws otherwise."""
    if name not in LAWS:
        raise ValueError(f"unknown autopilot law {name!r}; the laws are {', '.join(sorted(LAWS))}")
    module, _, function = LAWS[name].partition(":")
    return getattr(importlib.import_module(module), function)


@dataclass
class _Pending:
    """A request waiting for the loop, and its outcome."""

    request: AutopilotRequest
    reason: str
    done: threading.Event = field(default_factory=threading.Event)
    raise_error: bool = False
    """Nobody waits for the reply (the run's configuration): a refusal raises in the loop."""
    error: str | None = None
    status: AutopilotStatus | None = None


class AutopilotStage:
    """One run's control law, fed by the ``autopilot`` command and the run's configuration (module doc).

    ``event(tick, kind, text)`` publishes an Event (the sim node's). ``lossless``: the status publisher
    blocks rather than drops (the sim's fast mode).
    """

    def __init__(
        self,
        law: str,
        model: AircraftModel,
        trim: TrimResult,
        dt_ns: int,
        runway: Runway,
        session: zenoh.Session,
        run: str,
        event: EventSink,
        lossless: bool = False,
    ) -> None:
        self._factory = law_factory(law)
        self.law_name = law
        self._args = (model, trim, dt_ns * 1e-9, runway)
        self.dt_ns = dt_ns
        self.law: ControlLaw | None = None
        self._build_lock = threading.Lock()
        self._lock = threading.Lock()
        self._queue: list[_Pending] = []
        self._scheduled: list[tuple[int, AutopilotRequest]] = []
        self._event = event
        self._status_every = max(1, round(STATUS_PERIOD_S * 1e9 / dt_ns))
        self._published: tuple[tuple[str, ...], dict[str, float]] | None = None
        self._seq = 0
        self._tick = 0
        self._last_state: State | None = None
        congestion = zenoh.CongestionControl.BLOCK if lossless else zenoh.CongestionControl.DROP
        self._pub = session.declare_publisher(key(run, "autopilot"), congestion_control=congestion)

    # -- Zenoh's threads ---------------------------------------------------------------------------

    def build(self) -> ControlLaw:
        """The law, built now if it is not yet (thread-safe)."""
        with self._build_lock:
            if self.law is None:
                self.law = self._factory(*self._args)
            return self.law

    def handle_request(self, request: AutopilotRequest | None) -> CommandReply:
        """The ``autopilot`` command: queue the request for the loop and reply with its outcome."""
        assert request is not None  # serve_commands validates the payload as an AutopilotRequest
        self.build()
        pending = _Pending(request, "command")
        with self._lock:
            self._queue.append(pending)
        if not pending.done.wait(REQUEST_WAIT_S):
            with self._lock:  # no tick took it: apply it here, the loop is not stepping the law
                if not pending.done.is_set() and self._last_state is not None:
                    self._apply_queue(self._tick, self._last_state)
        if not pending.done.is_set():
            with self._lock:
                self._queue.remove(pending)
            raise AutopilotError("autopilot: the run has not flown a tick yet; try again")
        if pending.error is not None:
            raise AutopilotError(pending.error)
        return CommandReply(ok=True, t_s=self._tick * self.dt_ns / 1e9, autopilot=pending.status)

    # -- the loop's thread -------------------------------------------------------------------------

    def queue(
        self, requests: tuple[AutopilotRequest, ...], reason: str, refusal_ends_run: bool = True
    ) -> None:
        """Queue requests for the next tick: the run configuration's (a refusal raises
        :class:`AutopilotError` there, ending the run with the law's message) or, with
        ``refusal_ends_run`` False, a pilot script's (a refusal is an ``autopilot_refused`` Event)."""
        if requests:
            self.build()
            with self._lock:
                self._queue.extend(_Pending(r, reason, raise_error=refusal_ends_run) for r in requests)

    def schedule(self, requests: tuple[tuple[float, AutopilotRequest], ...], from_tick: int = 0) -> None:
        """Requests to apply when sim time reaches their time (s after ``from_tick``), in order (a
        scenario's); a refusal raises :class:`AutopilotError` in the loop."""
        if requests:
            self.build()
            ticks = ((from_tick + round(t_s * 1e9 / self.dt_ns), r) for t_s, r in requests)
            self._scheduled = sorted(ticks, key=_first)

    def rebind(self, law_name: str, law: ControlLaw, args: tuple, tick: int) -> None:
        """Fly ``law`` (named ``law_name``, built from ``args`` = (model, trim, dt_s, runway)) from now
        on, in place of the present one: its modes dropped and published, its queue and schedule gone
        (the run loaded another aircraft or scenario; loop thread)."""
        with self._lock:
            if self.law is not None:
                self.law.disengage_all("another aircraft or scenario loaded")
                self._publish(tick, "another aircraft or scenario loaded")
            self._factory, self.law_name, self._args, self.law = law_factory(law_name), law_name, args, law
            self._queue, self._scheduled, self._published = [], [], None

    def reset(self, tick: int) -> None:
        """The run was reset: drop every mode (the configuration's requests are queued again after)."""
        if self.law is None:
            return
        with self._lock:
            self.law.disengage_all("reset")
            self._publish(tick, "reset")

    def on_tick(self, tick: int, state: State, pilot: PilotInput | None, controls: Controls) -> Controls:
        """This tick's controls: ``controls`` (trim + the pilot's) where no mode flies (module doc)."""
        law = self.law
        if law is None:
            return controls
        with self._lock:
            self._tick, self._last_state = tick, state
            while self._scheduled and self._scheduled[0][0] <= tick:
                self._queue.append(_Pending(self._scheduled.pop(0)[1], "scheduled", raise_error=True))
            if self._queue:
                self._apply_queue(tick, state)
            engaged = law.engaged()
            if pilot is not None and engaged:
                self._override(tick, state, pilot)
                engaged = law.engaged()
            out = law.update(state, controls) if engaged else controls
            if out is not controls and (out.brake, out.flap_rad) != (controls.brake, controls.flap_rad):
                out = msgspec.structs.replace(out, brake=controls.brake, flap_rad=controls.flap_rad)
            notices = getattr(law, "notices", None)
            if notices:
                text = "; ".join(notices)
                notices.clear()
                self._event(tick, "autopilot_capture", text)
                self._publish(tick, text)
            elif engaged and tick % self._status_every == 0:
                self._publish(tick, "", force=True)
            elif (engaged or self._published_engaged()) and self._changed(law):
                self._event(tick, "autopilot", _describe(self._publish(tick, "the law changed its modes")))
        return out

    def _apply_queue(self, tick: int, state: State) -> None:
        """Apply the queued requests in order (under the lock)."""
        law = self.law
        assert law is not None
        queue, self._queue = self._queue, []
        for pending in queue:
            try:
                law.request(pending.request, state)
            except AutopilotError as error:
                pending.error = str(error)
                self._event(tick, "autopilot_refused", str(error))
                if pending.raise_error:
                    raise AutopilotError(f"the run's autopilot request {pending.request}: {error}") from None
            else:
                pending.status = self._publish(tick, pending.reason)
                self._event(tick, "autopilot", _describe(pending.status))
            pending.done.set()

    def _override(self, tick: int, state: State, pilot: PilotInput) -> None:
        law = self.law
        assert law is not None
        axes = getattr(law, "axes", AXIS_MODES)
        for axis, deflection in (
            ("pitch", pilot.stick_pitch),
            ("roll", pilot.stick_roll),
            ("yaw", pilot.pedal),
        ):
            if abs(deflection) <= OVERRIDE_DEFLECTION:
                continue
            dropped = tuple(m for m in law.engaged() if m in axes[axis])
            if not dropped:
                continue
            law.request(AutopilotRequest(disengage=dropped), state)
            text = (
                f"pilot override on the {axis} axis ({abs(deflection):.2f} of full deflection): "
                f"disengaged {', '.join(dropped)}"
            )
            self._event(tick, "autopilot_disconnect", text)
            self._publish(tick, text)

    def _published_engaged(self) -> bool:
        return self._published is not None and bool(self._published[0])

    def _changed(self, law: ControlLaw) -> bool:
        return self._published != (law.engaged(), law.targets())

    def _publish(self, tick: int, reason: str, force: bool = False) -> AutopilotStatus:
        law = self.law
        assert law is not None
        engaged, targets = law.engaged(), law.targets()
        status = AutopilotStatus(
            t_ns=tick * self.dt_ns,
            seq=self._seq,
            engaged=engaged,
            targets=targets,
            law=law.name,
            reason=reason,
        )
        if force or self._published != (engaged, targets) or reason:
            self._pub.put(messages.encode(status))
            self._seq += 1
            self._published = (engaged, targets)
        return status

    def close(self) -> None:
        """Undeclare the publisher."""
        self._pub.undeclare()


def _first(item: tuple[int, AutopilotRequest]) -> int:
    return item[0]


def _describe(status: AutopilotStatus) -> str:
    engaged = ", ".join(status.engaged) or "no mode"
    targets = ", ".join(f"{k} {v:.6g}" for k, v in status.targets.items())
    return f"{engaged} engaged" + (f"; targets {targets}" if targets else "")
