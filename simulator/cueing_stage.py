"""The sim's motion-cueing stage: aircraft motion at the pilot's head → washout → safety stage → platform.

Run by the sim node every ``every_ticks`` ticks (the platform host's rate: 60 Hz for the Moog, so every
8 ticks at 500 Hz, i.e. 62.5 Hz; the period actually used is ``every_ticks * dt``, exact, and says so in
each :class:`~simulator.messages.PlatformCommand`). Per cueing step, from the tick's State (the motion
at the CG):

1. specific force and angular rate at the pilot's head (:func:`cueing.washout.head_specific_force`;
   the angular acceleration is the backward difference of the rates over one cueing period);
2. the washout algorithm's pose command; an exception inside its ``step`` (or a NaN it returns) is a
   *fault*: the safety stage returns the platform to neutral within its limits, an Event
   ``cueing_fault`` says why, and the sim flies on;
3. the safety stage (:class:`cueing.safety.SafetyStage`): leg lengths inside stroke, speed,
   acceleration and jerk limits; forward kinematics gives the pose they make;
4. publish ``platform`` (PlatformCommand) and ``cueing`` (CueingState).

**Run end** (:meth:`CueingStage.finish`, called by the sim node when the run ends: duration flown,
stop, Ctrl-C). The stage stops its safety stage and goes on publishing PlatformCommands every cueing
period, ``mode`` "stopping" and ``fault_reason`` "run ended: ...", the legs coming home inside all
their limits, until they are at rest in neutral; then an Event ``cueing_stopped`` says so, and only
then does the run end. This is what a motion-base host expects: the command stream at the host rate
never just stops with the platform at its last pose (a stale stream trips the platform's own watchdog,
whose response is the platform's, not a cue), the return is the same limited motion as the flight's,
it is in the log, and the last commands say "neutral, at rest" explicitly. In real time the commands
are paced at the cueing period (wall time); in fast mode they go out at once, losslessly.

A live switch (run-control command ``cueing``) builds the new algorithm in the command's thread (the
loop never waits for a Riccati design) and hands it to the loop, which cross-fades from the old
algorithm's command to the new one's over :data:`SWITCH_BLEND_S` (raised cosine), both running meanwhile;
the safety stage still limits the legs. A switch also clears a latched fault. A switch to the run's own
algorithm flies the run's parameters (a scenario's ``[cueing.parameters]``); to any other, its defaults.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import zenoh

from cueing.kinematics import euler_rate_matrix, rotation_matrix
from cueing.manoeuvres import G_NED
from cueing.platform import PlatformGeometry, load_platform
from cueing.safety import FAULT, SafetyStage, SafetyState
from cueing.washout import WashoutAlgorithm, head_specific_force, make_algorithm
from simulator import messages
from simulator.bus import key
from simulator.messages import CommandReply, CueingRequest, CueingState, PlatformCommand, State

DEFAULT_HEAD_FROM_CG_BODY_M = (1.0, 0.0, -0.6)
"""The pilot's head relative to the CG, body FRD, m, for aircraft whose file gives none (none does yet):
1.0 m ahead of and 0.6 m above the CG, a light aircraft's front seat (the Navion's pilot sits about a
metre ahead of the CG, the eyes some 0.6 m above the wing's reference line)."""
DEFAULT_CUEING_RATE_HZ = 60.0
"""The Moog 6DOF2000E host's command rate (REFERENCES: 60 Hz UDP)."""
SWITCH_BLEND_S = 1.0
"""Cross-fade time of a live algorithm switch, s."""
PLATFORM_ALIASES = {"moog": "moog_6dof2000e"}
"""Short names of the platform presets of :mod:`cueing.platform` accepted on the command line."""


def platform_geometry(name: str) -> PlatformGeometry:
    """The platform preset ``name`` (a preset of :mod:`cueing.platform` or an alias such as ``moog``)."""
    try:
        return load_platform(PLATFORM_ALIASES.get(name, name))
    except ValueError:
        known = ", ".join(f"{alias} ({preset})" for alias, preset in PLATFORM_ALIASES.items())
        raise ValueError(f"unknown platform {name!r}; known: {known}") from None


def cueing_every_ticks(dt_ns: int, cueing_rate_hz: float) -> int:
    """Ticks per cueing step: the loop rate over the cueing rate, rounded, at least 1."""
    if not (math.isfinite(cueing_rate_hz) and cueing_rate_hz > 0.0):
        raise ValueError(f"cueing rate must be a positive number of Hz, not {cueing_rate_hz!r}")
    return max(1, round(1e9 / cueing_rate_hz / dt_ns))


@dataclass
class _Running:
    """An algorithm with its state."""

    algorithm: WashoutAlgorithm
    state: Any


def _vec(values: np.ndarray) -> tuple[float, ...]:
    """A vector as a message's tuple of floats."""
    return tuple(np.asarray(values, dtype=float).tolist())


class CueingStage:
    """Washout + safety stage for one run, publishing on ``platform`` and ``cueing`` (module doc).

    ``parameters``: fields of ``algorithm``'s parameter dataclass replaced
    (:func:`cueing.washout.make_algorithm`); a live switch back to ``algorithm`` flies them again.

    ``event(tick, kind, text)`` publishes an Event (the sim node's). :meth:`on_tick` runs in the loop's
    thread; :meth:`handle_request` (the ``cueing`` command) in Zenoh's. ``lossless``: publishers block
    rather than drop (the sim's fast mode, like its State publisher).
    """

    def __init__(
        self,
        algorithm: str,
        platform: str,
        dt_ns: int,
        every_ticks: int,
        session: zenoh.Session,
        run: str,
        event: Callable[[int, str, str], None],
        head_from_cg_body_m: tuple[float, float, float] = DEFAULT_HEAD_FROM_CG_BODY_M,
        lossless: bool = False,
        parameters: Mapping[str, Any] | None = None,
    ) -> None:
        self.geometry = platform_geometry(platform)
        self.safety = SafetyStage(self.geometry)
        self.safety_state: SafetyState = self.safety.initial_state()
        self.parameters = {algorithm: dict(parameters or {})}
        """The parameters a switch to the run's own algorithm flies (others: their defaults)."""
        washout = make_algorithm(algorithm, parameters)
        self.current = _Running(washout, washout.initial_state())
        self.fading: _Running | None = None
        self.fade_s = 0.0
        self._pending: _Running | None = None
        self.every_ticks = every_ticks
        self.dt_ns = dt_ns
        self.period_ns = every_ticks * dt_ns
        self.head_m = np.asarray(head_from_cg_body_m, dtype=float)
        self._event = event
        self._last_omega: np.ndarray | None = None
        self._last_f_head = np.array([0.0, 0.0, -G_NED[2]])  # the head's motion at the last cueing step
        self._poses = [np.zeros(6)] * 3
        self.platform_omega_radps = (0.0, 0.0, 0.0)
        """The platform's angular rate at the last cueing step, platform axes, rad/s (a pilot feels it)."""
        self._switched_to: str | None = None
        """The algorithm a live switch has put in since the sim last took it (:meth:`take_switched`)."""
        self._seq = 0
        self._stop_reason = ""
        self._window_ns: list[int] = []
        congestion = zenoh.CongestionControl.BLOCK if lossless else zenoh.CongestionControl.DROP
        self._platform_pub = session.declare_publisher(key(run, "platform"), congestion_control=congestion)
        self._cueing_pub = session.declare_publisher(key(run, "cueing"), congestion_control=congestion)

    def handle_request(self, request: CueingRequest | None) -> CommandReply:
        """The ``cueing`` command: build the requested algorithm; the loop switches to it smoothly."""
        assert request is not None  # serve_commands validates the payload as a CueingRequest
        name = request.algorithm  # ValueError: answered as an error by serve_commands
        washout = make_algorithm(name, self.parameters.get(name))
        self._pending = _Running(washout, washout.initial_state())
        return CommandReply(ok=True, algorithm=washout.name)

    @staticmethod
    def _pose(running: _Running, f: np.ndarray, w: np.ndarray, dt_s: float) -> np.ndarray | str:
        """The running algorithm's pose command, or why it failed (the exception it raised)."""
        try:
            return running.algorithm.step(running.state, f, w, dt_s).pose
        except Exception as error:  # any failure of an algorithm must not stop the sim
            return f"{running.algorithm.name} raised {type(error).__name__}: {error}"

    def _take_switch(self, tick: int) -> None:
        pending, self._pending = self._pending, None
        if pending is None:
            return
        faulted = self.safety_state.mode == FAULT
        self.fading = None if faulted else self.current
        self.fade_s = 0.0
        self.current = pending
        self.safety.reset(self.safety_state)
        how = "from neutral after a fault" if faulted else f"cross-faded over {SWITCH_BLEND_S:g} s"
        self._event(tick, "cueing_switched", f"cueing algorithm now {pending.algorithm.name}, {how}")
        self._switched_to = pending.algorithm.name

    def take_switched(self) -> tuple[str, dict[str, Any]] | None:
        """The algorithm (name, the parameters it flies: the run's for its own algorithm, otherwise none)
        a live switch has put in since the last call, None if none: what a multimodal pilot relearns."""
        name, self._switched_to = self._switched_to, None
        return None if name is None else (name, self.parameters.get(name, {}))

    def on_tick(self, tick: int, state: State) -> None:
        """Run a cueing step if ``tick`` is a cueing tick, from the motion of ``state`` (at the CG)."""
        if tick % self.every_ticks:
            return
        start = time.perf_counter_ns()
        self._take_switch(tick)
        dt_s = self.period_ns * 1e-9
        omega = np.asarray(state.omega_body_radps, dtype=float)
        omega_dot = np.zeros(3) if self._last_omega is None else (omega - self._last_omega) / dt_s
        self._last_omega = omega
        f_head = head_specific_force(state.specific_force_body_mps2, omega, omega_dot, self.head_m)
        self._last_f_head = f_head
        pose = self._pose(self.current, f_head, omega, dt_s)
        if self.fading is not None:
            old = self._pose(self.fading, f_head, omega, dt_s)
            self.fade_s += dt_s
            if isinstance(old, str) or self.fade_s >= SWITCH_BLEND_S:
                self.fading = None  # a failing old algorithm is dropped: the safety stage smooths the rest
            elif not isinstance(pose, str):
                weight = 0.5 - 0.5 * math.cos(math.pi * self.fade_s / SWITCH_BLEND_S)
                pose = weight * pose + (1.0 - weight) * old
        was_faulted = self.safety_state.mode == FAULT
        if isinstance(pose, str):
            self.safety.fault(self.safety_state, pose)
            pose = None
        hits = self.safety_state.limit_hits
        legs = self.safety.step(self.safety_state, pose, dt_s)
        if self.safety_state.mode == FAULT and not was_faulted:
            reason = self.safety_state.fault_reason
            self._event(tick, "cueing_fault", f"{reason}; the platform returns to neutral, the sim flies on")
        achieved = self.safety.achieved_pose(self.safety_state)
        requested = pose if pose is not None and np.all(np.isfinite(pose)) else None
        self._publish(
            tick, dt_s, f_head, omega, requested, legs, achieved, self.safety_state.limit_hits > hits
        )
        self._window_ns.append(time.perf_counter_ns() - start)

    def _publish(
        self,
        tick: int,
        dt_s: float,
        f_head: np.ndarray,
        omega: np.ndarray,
        requested: np.ndarray | None,
        legs: np.ndarray,
        achieved: np.ndarray,
        limited: bool,
    ) -> None:
        s = self.safety_state
        t_ns = tick * self.dt_ns
        command = PlatformCommand(
            t_ns=t_ns, seq=self._seq, algorithm=self.current.algorithm.name, platform=self.geometry.name,
            period_ns=self.period_ns, position_m=_vec(achieved[:3]), euler_rad=_vec(achieved[3:]),
            leg_lengths_m=_vec(legs), leg_speeds_mps=_vec(s.leg_speed_mps),
            requested_position_m=None if requested is None else _vec(requested[:3]),
            requested_euler_rad=None if requested is None else _vec(requested[3:]),
            mode=s.mode, limited=limited, limit_hits_total=s.limit_hits,
            fault_reason=s.fault_reason or self._stop_reason,
        )  # fmt: skip
        self._poses = [*self._poses[1:], achieved]
        f_platform, omega_platform = _platform_motion(self._poses, dt_s)
        self.platform_omega_radps = _vec(omega_platform)
        cueing_state = CueingState(
            t_ns=t_ns, seq=self._seq, algorithm=command.algorithm, head_from_cg_body_m=_vec(self.head_m),
            specific_force_head_body_mps2=_vec(f_head), omega_head_body_radps=_vec(omega),
            platform_specific_force_mps2=_vec(f_platform), platform_omega_radps=_vec(omega_platform),
        )  # fmt: skip
        self._platform_pub.put(messages.encode(command))
        self._cueing_pub.put(messages.encode(cueing_state))
        self._seq += 1

    def finish(self, tick: int, reason: str, paced: bool, max_s: float = 10.0) -> int:
        """Bring the platform home at the end of the run (module docstring): stopping commands every
        cueing period after ``tick`` until the legs rest in neutral (at most ``max_s`` of them, s), then
        the Event ``cueing_stopped``. ``paced``: one command per cueing period of wall time (real time).
        Returns the number of stopping commands published."""
        self.safety.stop(self.safety_state)
        self._stop_reason = f"run ended: {reason}"
        dt_s = self.period_ns * 1e-9
        tick += -tick % self.every_ticks  # the next cueing tick
        sent, deadline = 0, time.monotonic()
        while sent * dt_s < max_s and not (sent and self.safety.at_rest_in_neutral(self.safety_state)):
            legs = self.safety.step(self.safety_state, None, dt_s)
            achieved = self.safety.achieved_pose(self.safety_state)
            omega = np.zeros(3) if self._last_omega is None else self._last_omega
            self._publish(tick, dt_s, self._last_f_head, omega, None, legs, achieved, False)
            sent, tick = sent + 1, tick + self.every_ticks
            if paced:
                deadline += dt_s
                time.sleep(max(0.0, deadline - time.monotonic()))
        at_rest = self.safety.at_rest_in_neutral(self.safety_state)
        where = "at rest in neutral" if at_rest else f"NOT at rest in neutral after {max_s:g} s"
        self._event(tick, "cueing_stopped", f"{self._stop_reason}; platform {where} after {sent} commands")
        return sent

    def window_figures(self) -> dict[str, float]:
        """``cueing_mean_us`` and ``cueing_max_us`` of the cueing steps since the last call (LoopStats)."""
        times, self._window_ns = self._window_ns, []
        if not times:
            return {"cueing_mean_us": 0.0, "cueing_max_us": 0.0}
        return {"cueing_mean_us": sum(times) / len(times) / 1e3, "cueing_max_us": max(times) / 1e3}

    def close(self) -> None:
        """Undeclare the publishers."""
        self._platform_pub.undeclare()
        self._cueing_pub.undeclare()


def _platform_motion(poses: list[np.ndarray], dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Specific force and angular rate, platform axes, at the newest of three poses (backward differences)."""
    old, previous, pose = poses
    acceleration = (pose[:3] - 2.0 * previous[:3] + old[:3]) / (dt_s * dt_s)
    euler_rate = (pose[3:] - previous[3:]) / dt_s
    R = rotation_matrix(*pose[3:])
    return R.T @ (acceleration - G_NED), R.T @ euler_rate_matrix(*pose[3:]) @ euler_rate


def cueing_handler(stage: CueingStage | None) -> Callable[[CueingRequest | None], CommandReply]:
    """The sim's ``cueing`` command: the stage's, or an error for a run without a motion platform."""
    if stage is not None:
        return stage.handle_request
    return lambda _request: CommandReply(
        ok=False, error="cueing: this run has no motion platform (fly it with --cueing ALGORITHM)"
    )
