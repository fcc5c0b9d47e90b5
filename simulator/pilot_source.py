"""The sim's pilot source for ``fly --pilot``: a script's inputs plus its synthetic pilot, tick by tick.

:class:`ScriptedPilotSource` turns a :class:`~simulator.pilot_script.PilotPlan` into a
:class:`~simulator.messages.PilotInput` for each tick, from the tick's sim time and the State published
on the previous tick (``None`` on the first tick: the trim). The scripted inputs
(:func:`pilot_models.scripted.scripted_input`) and the synthetic pilots' sticks add on their axis; the
sum is clipped to −1..1; a throttle input is a change from the trim throttle, clipped to 0..1; the
brakes are the script's (0..1); a flaps input moves the flap lever from where the run starts them (deg, at
least 0). Height triggers read the State's ``h_msl_m`` (the runway and the ground
are at h = 0). The script's disturbance inputs (``disturbance = true``: a tracking task's forcing) add
in too, and stay in :attr:`ScriptedPilotSource.disturbance` for the sim to add to a human's input.
Everything is a function of the tick and the states before it, so the same script and seed give the
same run bit for bit (a multimodal pilot's design for air commanded on the bus, or after a live cueing
switch, is made at once in a fast run, the loop waiting; in real time in a child process while the loop
flies on, :meth:`ScriptedPilotSource.designs_made` taking it in). With the input come the script's
actions (autopilot requests, turbulence changes, gusts: :data:`~simulator.pilot_script.Action`) whose
trigger has fired by the tick, each once, for the sim to apply at that tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from pilot_models import scripted
from pilot_models.multimodal import MultimodalPilot
from simulator.aircraft import AircraftModel
from simulator.background_job import BackgroundJob, BackgroundJobError
from simulator.flaps import flap_deg, flaps_of
from simulator.messages import PilotInput, State, TurbulenceRequest
from simulator.pilot_script import Action, PilotPlan, PilotScriptError, load_pilot_script
from simulator.runway import Runway
from simulator.synthetic_pilot import (
    ControlsFor,
    Cueing,
    MotionFor,
    MultimodalDesigner,
    SyntheticPilot,
    design_all,
)
from simulator.trim import TrimResult
from simulator.turbulence import TurbulenceConfig
from simulator.turbulence_command import TurbulenceSwitch


@dataclass(frozen=True)
class _DesignJob:
    """Designs being made in the background: for ``pilots`` in the air ``turbulence``, the motion
    relearnt first when a cueing switch is pending (``ScriptedPilotSource._relearn``: a change of air or
    cueing cancels the job, so the two always agree)."""

    pilots: tuple[SyntheticPilot, ...]
    turbulence: TurbulenceConfig | None
    job: BackgroundJob


class ScriptedPilotSource:
    """The pilot input of a script (and its ``[pilot]`` task) for each tick of a run; PilotScriptError
    for a script that moves the flaps of an aircraft without them."""

    def __init__(
        self, plan: PilotPlan, model: AircraftModel, trim: TrimResult, controls_for: ControlsFor, dt_s: float,
        seed: int, motion: MotionFor | None = None, runway: Runway | None = None,
        turbulence: TurbulenceSwitch | None = None,
        wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:  # fmt: skip
        """``turbulence``: the run's turbulence switch (None: no turbulence ever), whose air, and that of
        each of the script's turbulence actions, a multimodal pilot designs against, in the mean wind
        ``wind_ned_mps`` at the trim (NED, m/s; :class:`simulator.synthetic_pilot.SyntheticPilot`)."""
        if flaps_of(model) is None and any(i.axis == "flaps" for i in plan.script.inputs):
            name = plan.script.name
            raise PilotScriptError(f"pilot script {name!r} moves the flaps; {model.name} has none")
        self.plan, self.dt_s = plan, dt_s
        self.trim_altitude_m = -trim.state[2]
        self.trim_throttle = trim.controls.throttle
        self.start_flaps_deg = flap_deg(model)
        tasks = [] if plan.task is None else [plan.task]
        if plan.task is not None and plan.task.wings_level:
            tasks.append(
                replace(plan.task, task="bank-hold", target=0.0, at_s=0.0, wings_level=False, gain=1.0)
            )
        if plan.task is not None and (plan.task.task == "heading-hold" or plan.task.hold_altitude):
            tasks.append(  # a level turn, or a bank held level: the altitude held too
                replace(plan.task, task="altitude-hold", target=0.0, at_s=0.0, gain=1.0, hold_altitude=False)
            )
        if plan.task is not None and plan.task.task == "glide-slope":  # an ILS: the localiser on roll
            tasks.append(replace(plan.task, task="localiser"))
        disturbances = tuple(i for i in plan.script.inputs if i.disturbance)
        air = None if turbulence is None else turbulence.config
        later = () if turbulence is None else _script_air(turbulence, plan.actions)
        pilot_args = (model, trim, controls_for, dt_s)
        run_args = (motion, runway, disturbances, air, later, wind_ned_mps)
        self.synthetic = tuple(
            SyntheticPilot(task, *pilot_args, seed + i, *run_args) for i, task in enumerate(tasks)
        )
        self.source_name = f"script:{plan.script.name}"[:64]
        self._job: _DesignJob | None = None
        """The designs being made in a child process, if any."""
        self._relearn: Cueing | None = None
        """The cueing a live switch has put in, until the multimodal pilots have relearnt its motion."""
        self.flies = bool(self.synthetic) or any(not i.disturbance for i in plan.script.inputs)
        """The script has a pilot (a synthetic one or inputs of its own), not only disturbances."""
        self.reset()

    def reset(self) -> None:
        """Start the script's timeline, its triggers and the synthetic pilot afresh (a reset of the run)."""
        self.state = scripted.initial_state(self.plan.script)
        self.disturbance = (0.0, 0.0, 0.0)
        """The script's disturbance inputs at the last tick, on (stick_pitch, stick_roll, pedal)."""
        self.sim_events: frozenset[str] = frozenset()
        """Kinds of the sim's Events since the timeline started (for ``on_event`` triggers)."""
        for pilot in self.synthetic:
            pilot.reset()

    def fly_in(self, turbulence: TurbulenceConfig | None, background: bool = False) -> str:
        """The run's air has switched to ``turbulence`` (None: calm): each synthetic pilot flies on in it
        (:meth:`SyntheticPilot.fly_in`); what they did, for the run's Event ('' if nothing). A multimodal
        pilot with no design for this air (a turbulence commanded on the bus) gets one: made here, the
        loop waiting for it (a fast run: the same command at the same tick flies the same), or with
        ``background`` in a child process while the pilot flies on in its design (real time: the loop
        does not wait; :meth:`designs_made` takes it in)."""
        failed = self._design(turbulence, background)
        return "; ".join(note for note in (failed, *(p.fly_in(turbulence) for p in self.synthetic)) if note)

    def feel(self, cueing: Cueing, turbulence: TurbulenceConfig | None, background: bool = False) -> str:
        """The run's cueing stage has switched algorithm live (``cueing``: what the platform now runs):
        each multimodal pilot relearns the motion it gives and is designed again for the air
        ``turbulence``, here or in the background as :meth:`fly_in` says. What they did, for the run's
        Event ('' if no pilot feels the motion)."""
        if not any(pilot.designer is not None for pilot in self.synthetic):
            return ""
        self._relearn = cueing
        if failed := self._design(turbulence, background):
            return failed
        if self._job is not None:
            return f"relearning the motion for {_pilots(self._job.pilots)} (until then: the design before)"
        return "; ".join(note for pilot in self.synthetic if (note := pilot.fly_in(turbulence)))

    def _design(self, turbulence: TurbulenceConfig | None, background: bool) -> str:
        """Make what the multimodal pilots need in the air ``turbulence``: the motion relearnt after a
        cueing switch (then every design again), or a design for this air where they have none. A job
        still running is cancelled first: what it makes is for the air or motion before this change.
        Returns why a design made here failed ('' if none did: the loop flies on either way)."""
        if self._job is not None:
            self._job.job.cancel()
            self._job = None
        relearn = self._relearn
        pilots = tuple(
            pilot for pilot in self.synthetic
            if pilot.designer is not None and (relearn is not None or pilot.needs_design(turbulence))
        )  # fmt: skip
        if not pilots:
            return ""
        args = (tuple(pilot.designer for pilot in pilots), turbulence, relearn)
        if background:
            self._job = _DesignJob(pilots, turbulence, BackgroundJob(design_all, *args))
            return ""
        try:
            made = design_all(*args)
        except Exception as error:  # a design that fails must not stop the sim: as a failed job
            return self._failed(pilots, turbulence, f"{type(error).__name__}: {error}")
        self._take(pilots, turbulence, made)
        return ""

    def _failed(
        self, pilots: tuple[SyntheticPilot, ...], turbulence: TurbulenceConfig | None, why: str
    ) -> str:
        """What the run's Event says of a design that failed (``why``); the motion is not relearnt."""
        what = _what(turbulence, self._relearn is not None)
        self._relearn = None
        return f"{what} failed ({why}): {_pilots(pilots)} flown in the design before"

    def _take(
        self, pilots: tuple[SyntheticPilot, ...], turbulence: TurbulenceConfig | None,
        made: list[tuple[MultimodalDesigner, MultimodalPilot, float]],
    ) -> None:  # fmt: skip
        """Give each of ``pilots`` what :func:`design_all` made for it in the air ``turbulence`` (with the
        motion relearnt, if a cueing switch was pending)."""
        for pilot, (designer, design, crossover) in zip(pilots, made, strict=True):
            if self._relearn is not None:
                pilot.learn(designer)
            pilot.take_design(turbulence, design, crossover)
        self._relearn = None

    def designs_made(self) -> str:
        """Take in what the background job made, if it has finished, and have its pilots fly it (the
        run's air is the job's: a change of air or cueing cancels a job). What they did, for the run's
        Event ('' if nothing finished). Never blocks: the loop asks every tick."""
        if self._job is None or not self._job.job.done():
            return ""
        done, self._job = self._job, None
        what = _what(done.turbulence, self._relearn is not None)
        try:
            made = done.job.result()
        except BackgroundJobError as error:
            return self._failed(done.pilots, done.turbulence, str(error))
        self._take(done.pilots, done.turbulence, made)
        notes = [note for pilot in done.pilots if (note := pilot.fly_in(done.turbulence))]
        return f"{what} made in {done.job.elapsed_s:.1f} s: " + "; ".join(notes or ["nothing changed"])

    def close(self) -> None:
        """Stop the design still being made (a run that ends does not wait for it)."""
        if self._job is not None:
            self._job.job.cancel()
            self._job = None

    def saw_event(self, kind: str) -> None:
        """The sim published an Event of ``kind``: ``on_event`` triggers on it fire from the next tick."""
        if kind not in self.sim_events:
            self.sim_events = self.sim_events | {kind}

    def pilot_input(
        self, t_s: float, last_state: State | None, platform_omega_radps: tuple[float, ...] | None = None
    ) -> tuple[PilotInput, tuple[Action, ...]]:
        """The pilot input for the tick at time ``t_s`` (s) on the script's timeline (since the start of
        the run or its last reset; also the input's ``t_ns``), seeing ``last_state`` (previous tick's)
        and the platform's last angular rate (rad/s, platform axes; None without one), and the script's
        actions that happen at this tick (in file order: autopilot, turbulence, gust)."""
        conditions = scripted.Conditions(
            t_s,
            0.0 if last_state is None else last_state.h_msl_m - self.trim_altitude_m,
            0.0 if last_state is None else last_state.tas_mps,
            math.inf if last_state is None else last_state.h_msl_m,
            sim_events=self.sim_events,
        )
        self.state, out = scripted.scripted_input(self.plan.script, self.state, conditions)
        self.disturbance = out.disturbance
        sticks = {"stick_pitch": out.stick_pitch, "stick_roll": out.stick_roll, "pedal": out.pedal}
        for pilot in self.synthetic:
            sticks[pilot.axis] += pilot.stick(t_s, last_state, platform_omega_radps)
            sticks["pedal"] += pilot.pedal(last_state)
        for axis, forcing in zip(scripted.DISTURBANCE_AXES, out.disturbance, strict=True):
            sticks[axis] += forcing
        throttle = None
        if out.throttle_delta is not None:
            throttle = min(1.0, max(0.0, self.trim_throttle + out.throttle_delta))
        flaps = None if out.flaps_delta_deg is None else max(0.0, self.start_flaps_deg + out.flaps_delta_deg)
        clipped = {axis: min(1.0, max(-1.0, value)) for axis, value in sticks.items()}
        t_ns, source = round(t_s * 1e9), self.source_name
        pilot = PilotInput(
            t_ns=t_ns, seq=0, throttle=throttle, brake=out.brake, flaps_deg=flaps, source=source, **clipped
        )
        return pilot, tuple(self.plan.actions[i] for i in out.markers)


def _pilots(pilots: tuple[SyntheticPilot, ...]) -> str:
    """The pilots in words: "the bank-hold pilot", "the pitch-hold and bank-hold pilots"."""
    return f"the {' and '.join(pilot.task.task for pilot in pilots)} pilot{'s' if len(pilots) > 1 else ''}"


def _what(turbulence: TurbulenceConfig | None, relearnt: bool) -> str:
    """What a design job makes, in words: "designs for calm air", "the motion relearnt and designs ..."."""
    return f"{'the motion relearnt and ' if relearnt else ''}designs for {_air(turbulence)}"


def _air(turbulence: TurbulenceConfig | None) -> str:
    """The air ``turbulence`` in words: "calm air", "moderate turbulence (dryden)"."""
    return "calm air" if turbulence is None else f"{turbulence.severity} turbulence ({turbulence.model})"


def _script_air(switch: TurbulenceSwitch, actions: tuple[Action, ...]) -> tuple[TurbulenceConfig | None, ...]:
    """The air each of the script's turbulence actions switches the run to, in file order (a request
    without a model keeps the model of the one before, as the switch does)."""
    model, airs = switch.model, []
    for action in actions:
        if isinstance(action, TurbulenceRequest):
            model = action.model or model
            airs.append(switch.config_for(action.severity, model))
    return tuple(airs)


def pilot_source(
    name_or_path: str,
    model: AircraftModel,
    trim: TrimResult,
    controls_for: ControlsFor,
    dt_s: float,
    seed: int,
    motion: MotionFor | None = None,
    runway: Runway | None = None,
    turbulence: TurbulenceSwitch | None = None,
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> ScriptedPilotSource:
    """Load the script ``name_or_path`` (path or shipped name) and make its pilot source; ``motion``:
    what the run's motion platform gives (a multimodal pilot's), None without one; ``runway``: the
    run's (the glide-slope task's; None: the default runway); ``turbulence``: the run's switch (None: no
    turbulence ever); ``wind_ned_mps``: the mean wind at the trim (NED, m/s)."""
    plan = load_pilot_script(name_or_path)
    return ScriptedPilotSource(
        plan, model, trim, controls_for, dt_s, seed, motion, runway, turbulence, wind_ned_mps
    )
