"""Judge motion cueing by how the multimodal pilot flies with it: a disturbance-rejection task three ways.

The task: compensatory roll (or pitch) attitude tracking on a controlled element (4/s² by default, a
roll-attitude-like double integrator), the disturbance forcing of :mod:`pilot_models.forcing` at the
element input, flown by :func:`pilot_models.multimodal.multimodal_model`'s pilot with

* **no motion**: the platform stands still, the pilot is visual-only;
* **one-to-one**: the platform rotates with the element's attitude exactly (an unlimited platform);
* **a washout** (``classical`` by default, any of :func:`cueing.washout.make_algorithm`'s): the
  aircraft's angular rate about the task axis (the other rates zero, the specific force that of level,
  coordinated flight, (0, 0, −g): a coordinated roll has no lateral force) goes through the algorithm
  and the platform's safety stage at the cueing rate, as the sim's cueing stage commands them; the
  pilot feels the angular rate of the pose the legs achieve (backward differences of the achieved
  pose, body axes of the platform), held between cueing steps.

For each the pilot adapts to the motion it gets (the rule of :mod:`pilot_models.multimodal`): its
describing function M(jω) is measured first, by running the platform open loop on the aircraft rate of
the no-motion run (Fourier ratios at the disturbance frequencies, :func:`identification.interpolate`d).
Then the run is flown and identified: the disturbance open loop Hol = −U/Ut at the disturbance
frequencies (:func:`pilot_models.identification.identify_compensatory`), its crossover, phase margin and
effective delay; the RMS tracking error; how much of the aircraft's rate the platform gave.

The pilot feels the motion through the axis's perception threshold (``thresholds``, on by default:
3.0°/s in roll, 3.6°/s in pitch [recalled], :mod:`pilot_models.multimodal`'s dead zone). The task's
rates are near it (3.2°/s of perceived rate RMS with one-to-one motion), so how much motion is worth
here depends on it.

What it shows (``bench/bench_multimodal.py``, default delays 0.25/0.15 s, Moog preset, identified
crossover and RMS error). **With the thresholds**: one-to-one motion raises the crossover from 2.76 to
3.01 rad/s in roll (2.97 in pitch), a rise of 0.25 rad/s, and lowers the RMS error from 3.88° to 3.77°;
the pilot feels it 36 % of the time in roll (N 0.357; 27 % in pitch) and keeps its visual lead, adding a
little motion feedback (Km 0.18 s/rad). Of the washouts only the one made for the task
(:data:`TASK_WASHOUT`, "hp 0.3 1:1": the rate 1:1 above a 0.3 rad/s break) is felt, in
roll (2.95 rad/s, 3.84°, N 0.33); the classical (5 % of the roll rate, 0.39 of the pitch rate), the
optimal and the MPC washouts' cues are felt less than a quarter of the time and the pilot flies as
with no motion, as it does with the task's washout in pitch (threshold 3.6°/s). **Without them**:
one-to-one motion raises the crossover to 3.13 rad/s in roll (3.17 in pitch), a rise of 0.37 rad/s,
below the recalled 0.5–1 (the rise depends on the delays: 1.19 rad/s at 0.25/0.10 s), and lowers the
RMS error to 3.68°. The washouts fall in between, in the order of how much of the rate they give near
crossover and how true: in roll the classical one (fidelity 0.04) 2.76 rad/s and 3.87°, the MPC (0.56
of the rate, 14° ahead) 2.85 and 3.84°, the task's washout 2.93 and 3.84°; in pitch the classical one
(0.49 of the rate 46° ahead, fidelity 0.25) 2.83 and 3.84°. The optimal washout's cue (10 % of the rate,
lagging) is ignored. With a washout the pilot keeps its visual lead and adds a little motion feedback
(Km 0.03–0.08 s/rad against 0.73 for one-to-one): its cue leads the rate at the disturbance's strongest,
lowest lines (0.38–0.84 rad/s: 75–60° for the 0.3 rad/s break) and so feeds the attitude back with the
wrong sign there, which more motion feedback would pay for (:mod:`pilot_models.multimodal`: why the
rule keeps the least error, not the highest crossover).

A coordinated roll or pitch of the element here has no other motion (the specific force stays that of
level flight, the head at the CG); in the sim the pilot learns the washout fed the aircraft's whole
motion (``learnt_motion`` with ``aircraft``), where the classical washout's cab roll and pitch are mostly
its tilt coordination of the head's acceleration.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cueing.kinematics import euler_rate_matrix, rotation_matrix
from cueing.platform import PlatformGeometry
from cueing.safety import SafetyStage
from cueing.washout import WashoutAlgorithm, head_specific_force, make_algorithm
from cueing.washout.base import GRAVITY_BODY_AT_REST_MPS2
from pilot_models import elements, forcing, identification, multimodal
from pilot_models.elements import ControlledElement
from pilot_models.forcing import SumOfSines
from pilot_models.vestibular import ANGULAR_RATE_THRESHOLD_RADPS, CANAL_PITCH, CANAL_ROLL

AXES: dict[str, tuple[int, multimodal.TransferFunction]] = {
    "roll": (0, multimodal.canals(CANAL_ROLL)),
    "pitch": (1, multimodal.canals(CANAL_PITCH)),
}
"""Task axis → (index in body rates, FRD; the canals of that axis)."""
TASK_WASHOUT: dict[str, list[float]] = {
    "angular_rate_scale": [1.0, 1.0, 0.14],
    "rotational_omega_radps": [0.3, 0.3, 0.048],
    "specific_force_scale": [0.89, 0.0, 0.089],
}
"""A classical washout made for the task (its parameters, as ``make_algorithm("classical", ...)`` or a
run's ``cueing_parameters`` take them): roll and pitch rate 1:1 above a 0.3 rad/s break, no sway."""

DEFAULT_ELEMENT_GAIN = 4.0
"""K of the default controlled element K/s² (rad/s² of attitude per unit control)."""
DEFAULT_DISTURBANCE_STD = 0.05
"""Standard deviation of the disturbance forcing at the element input (control units): with 4/s² and
the no-motion pilot, attitude errors of 3.9° RMS and attitude rates of 3.8°/s RMS (measured on the
81.92 s forcing, seed 1), a demanding task, its rates near the ≈ 3°/s rotation threshold [recalled]."""
DEFAULT_REMNANT_STD_RAD = float(np.radians(0.2))
"""Visual remnant (rad, white through 10 rad/s): a few percent of the error variance."""
CUEING_EVERY_STEPS = 2
"""Pilot-loop steps per cueing step: at the forcing's 100 Hz, cueing at 50 Hz (the Moog host's is
60 Hz, the sim's 62.5 Hz at 500 Hz; 100 Hz has no whole divisor nearer)."""


@dataclass
class WashoutPlatform:
    """A washout and the safety stage on ``geometry``, fed the aircraft's rate about ``axis`` (index in
    FRD body rates), giving the achieved pose's angular rate about it; one cueing step every ``every``
    calls of ``dt_s`` (the rate held in between)."""

    algorithm: WashoutAlgorithm
    geometry: PlatformGeometry
    axis: int
    dt_s: float
    every: int = CUEING_EVERY_STEPS
    stage: SafetyStage = field(init=False)

    def __post_init__(self) -> None:
        if self.every < 1:
            raise ValueError(f"cueing every {self.every} steps: must be at least 1")
        self.stage = SafetyStage(self.geometry)
        self.reset()

    def reset(self) -> None:
        """Platform at rest in neutral, algorithm at its initial state."""
        self.state = self.algorithm.initial_state()
        self.safety = self.stage.initial_state()
        self.pose = np.zeros(6)
        self.rate = 0.0
        self.calls = 0

    def __call__(self, aircraft_rate_radps: float) -> float:
        """The platform's angular rate about the axis (rad/s) for this sample, the aircraft turning about
        that axis only, with the specific force of level flight."""
        if self.calls % self.every == 0:
            omega = np.zeros(3)
            omega[self.axis] = aircraft_rate_radps
            self.rate = float(self.cue(GRAVITY_BODY_AT_REST_MPS2, omega)[self.axis])
        self.calls += 1
        return self.rate

    def cue(self, specific_force_mps2: np.ndarray, omega_radps: np.ndarray) -> np.ndarray:
        """One cueing step from the motion at the pilot's head (specific force m/s², angular rate rad/s,
        body FRD): the achieved pose's angular rate, platform axes (rad/s), as the sim's cueing stage."""
        h = self.every * self.dt_s
        try:
            pose = self.algorithm.step(self.state, specific_force_mps2, omega_radps, h).pose
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
            pose = None
            self.stage.fault(self.safety, f"{self.algorithm.name}: {error}")
        self.stage.step(self.safety, pose, h)
        achieved = self.stage.achieved_pose(self.safety)
        rates = (
            rotation_matrix(*achieved[3:]).T
            @ euler_rate_matrix(*achieved[3:])
            @ ((achieved[3:] - self.pose[3:]) / h)
        )
        self.pose = achieved
        return rates


@dataclass(frozen=True)
class ConditionResult:
    """One motion condition: the pilot the rule made, the identified loop and the tracking figures."""

    condition: str
    pilot: multimodal.MultimodalPilot
    predicted_crossover_rad_s: float
    """Crossover of the rule's continuous loop with the learnt M."""
    crossover: identification.CrossoverFigures
    """Identified disturbance open loop."""
    rms_error_rad: float
    rms_control: float
    motion_share: float
    """RMS of the platform's rate over RMS of the aircraft's, about the task axis."""
    limit_hits: int


def _learnt_motion(
    felt: np.ndarray, aircraft_rate: np.ndarray, forcing_: SumOfSines
) -> multimodal.MotionResponse:
    """M(ω) from the platform's rate ``felt`` over one period of the forcing ``aircraft_rate`` (both in
    their periodic steady state): the Fourier ratios at the forcing's frequencies, interpolated."""
    if not felt.any():
        return multimodal.no_motion  # a platform that stays still (the neutral washout)
    ratio = identification.fourier_at(felt, forcing_.multiples) / identification.fourier_at(
        aircraft_rate, forcing_.multiples
    )
    return LearntMotion(identification.FrequencyResponse(forcing_.omega_rad_s, ratio))


@dataclass(frozen=True)
class LearntMotion:
    """M(ω) known at the learning signal's lines, interpolated between them (``identification.
    interpolate``): a ``multimodal.MotionResponse`` that pickles, for a design in another process."""

    response: identification.FrequencyResponse

    def __call__(self, omega_rad_s: np.ndarray) -> np.ndarray:
        return identification.interpolate(self.response, np.atleast_1d(np.asarray(omega_rad_s, dtype=float)))


def _twice(platform: Callable[[float], float], aircraft_rate: np.ndarray) -> np.ndarray:
    """The platform flown from rest over two periods of ``aircraft_rate``: the second period's rates."""
    return np.array([platform(float(r)) for r in np.tile(aircraft_rate, 2)])[len(aircraft_rate) :]


LEARNING_RATE_STD_RADPS = float(np.radians(5.0))
"""RMS aircraft angular rate of the signal a pilot learns a washout's motion from (``learnt_motion``)."""
LEARNING_TIME_S = 20.48
"""Period of that signal, s (one period of run-in, one measured: a quarter of the tracking task's)."""
LEARNING_MULTIPLES = (1, 2, 4, 7, 10, 13, 18, 25, 35, 50)
"""Its sines, multiples of 2π/``LEARNING_TIME_S``: 0.31–15 rad/s, the disturbance forcing's band."""

AircraftMotion = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""The aircraft's motion that comes with the task's attitude rate, linearised: angular frequencies ω
(K,), rad/s → (body angular rate, specific force at the CG, body FRD), each (K, 3) complex, per unit
rate of the task's attitude angle (rad/s and m/s² per rad/s), deviations from the trim."""


def learnt_motion(
    algorithm: WashoutAlgorithm,
    geometry: PlatformGeometry,
    axis: int,
    cueing_period_s: float,
    aircraft: AircraftMotion | None = None,
    head_from_cg_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    trim_specific_force_body_mps2: tuple[float, float, float] = tuple(GRAVITY_BODY_AT_REST_MPS2),
) -> multimodal.MotionResponse:
    """M(ω) of ``algorithm`` and the safety stage on ``geometry`` about body axis ``axis`` (0 roll, 1
    pitch), stepped every ``cueing_period_s``: their response to a shaped sum of sines of the task's
    attitude rate (``LEARNING_MULTIPLES``, RMS ``LEARNING_RATE_STD_RADPS``) over the whole number of
    cueing periods nearest ``LEARNING_TIME_S``, in its periodic steady state. What a pilot in the sim
    learns of the run's platform before it flies.

    ``aircraft`` None: the aircraft turns about ``axis`` only, at the attitude rate, with the specific
    force of level flight. Otherwise the washout gets the whole motion that comes with that attitude
    rate (``aircraft``'s response at the signal's lines, periodic and exact: no transient of the
    aircraft's slow modes), as the sim's cueing stage does: the specific force at the head
    ``head_from_cg_body_m`` (body FRD, m) from the one at the CG (about ``trim_specific_force_body_mps2``)
    and the angular acceleration by backward differences over the cueing period."""
    periods = round(LEARNING_TIME_S / cueing_period_s)
    signal = forcing.sum_of_sines(
        LEARNING_MULTIPLES, seed=1, std=LEARNING_RATE_STD_RADPS, measurement_time_s=periods * cueing_period_s
    )
    t = np.arange(periods) * cueing_period_s
    rate = signal(t)
    platform = WashoutPlatform(algorithm, geometry, axis, cueing_period_s, every=1)
    if aircraft is None:
        return _learnt_motion(_twice(platform, rate), rate, signal)
    omega_per_rate, force_per_rate = aircraft(signal.omega_rad_s)
    # a·sin(ωt + φ) = Re(a·e^(j(φ − π/2))·e^(jωt))
    phasors = signal.amplitudes * np.exp(1j * (signal.phases_rad - np.pi / 2))
    waves = np.exp(1j * np.multiply.outer(t, signal.omega_rad_s)) * phasors
    omega = np.real(waves @ np.asarray(omega_per_rate))
    force = np.asarray(trim_specific_force_body_mps2) + np.real(waves @ np.asarray(force_per_rate))
    omega_dot = np.diff(omega, axis=0, prepend=omega[-1:]) / cueing_period_s  # periodic
    head = head_specific_force(force, omega, omega_dot, head_from_cg_body_m)
    felt = []
    for _ in range(2):  # from rest: one period of run-in, the second measured
        felt = [platform.cue(f, w)[axis] for f, w in zip(head, omega, strict=True)]
    return _learnt_motion(np.asarray(felt), rate, signal)


def judge(
    washouts: tuple[str, ...] = ("classical",),
    geometry: PlatformGeometry | None = None,
    axis: str = "roll",
    element: ControlledElement | None = None,
    disturbance: SumOfSines | None = None,
    remnant_std_rad: float = DEFAULT_REMNANT_STD_RAD,
    seed: int = 0,
    visual_delay_s: float = multimodal.VISUAL_DELAY_S,
    motion_delay_s: float = multimodal.MOTION_DELAY_S,
    run_in_s: float = 5.0,
    algorithms: dict[str, WashoutAlgorithm] | None = None,
    thresholds: bool = True,
) -> list[ConditionResult]:
    """No motion, one-to-one and each washout (by name, or given in ``algorithms``) flown by the
    multimodal pilot (module doc); ``geometry`` default the Moog preset, ``element`` 4/s² at 100 Hz,
    ``disturbance`` the standard one (seed 1, std ``DEFAULT_DISTURBANCE_STD``); ``thresholds``: the pilot
    feels the motion through the axis's rotation threshold (``vestibular.ANGULAR_RATE_THRESHOLD_RADPS``)."""
    from cueing.platform import moog_6dof2000e

    if axis not in AXES:
        raise ValueError(f"task axis {axis!r}: choose from {', '.join(AXES)}")
    index, canal = AXES[axis]
    threshold = float(ANGULAR_RATE_THRESHOLD_RADPS[index]) if thresholds else 0.0
    element = element or elements.double_integrator(DEFAULT_ELEMENT_GAIN, 0.01)
    disturbance = disturbance or forcing.disturbance_forcing(seed=1, std=DEFAULT_DISTURBANCE_STD)
    geometry = geometry or moog_6dof2000e()
    algorithms = {**{name: make_algorithm(name) for name in washouts}, **(algorithms or {})}

    w = np.logspace(-1, 1.5, 800)

    def condition(
        name: str, motion: multimodal.MotionResponse, platform: Callable[[float], float]
    ) -> tuple[ConditionResult, np.ndarray]:
        """The condition flown and identified, and the aircraft's rate over the measurement window."""
        pilot = multimodal.multimodal_model(
            element, motion, remnant_std_rad, canal, visual_delay_s, motion_delay_s, threshold, disturbance
        )
        run, felt = multimodal.run_with_motion(pilot, element, disturbance, platform, None, seed, run_in_s)
        rate = np.gradient(run.output, element.dt_s)
        ident = identification.identify_compensatory(
            run.error, run.control, run.element_input, run.output, None, disturbance
        )
        rule = identification.FrequencyResponse(w, pilot.open_loop(element, motion, w))
        result = ConditionResult(
            name,
            pilot,
            identification.crossover(rule).omega_c_rad_s,
            identification.crossover(ident.open_loop),
            float(np.sqrt(np.mean(run.error**2))),
            float(np.sqrt(np.mean(run.control**2))),
            float(np.sqrt(np.mean(felt**2)) / np.sqrt(np.mean(rate**2))),
            platform.safety.limit_hits if isinstance(platform, WashoutPlatform) else 0,
        )
        return result, rate

    still, aircraft_rate = condition("no motion", multimodal.no_motion, lambda rate: 0.0)
    results = [still, condition("one-to-one", multimodal.one_to_one, lambda rate: rate)[0]]
    for name, algorithm in algorithms.items():
        platform = WashoutPlatform(algorithm, geometry, index, element.dt_s)
        motion = _learnt_motion(_twice(platform, aircraft_rate), aircraft_rate, disturbance)  # learnt first
        platform.reset()
        results.append(condition(name, motion, platform)[0])
    return results


def table(results: list[ConditionResult]) -> str:
    """The results as a text table (SI inputs, degrees for the errors and margins)."""
    lines = [
        f"{'condition':12s} {'ωc ident':>8s} {'ωc rule':>7s} {'PM':>5s} {'τe':>5s} {'e rms':>6s} "
        f"{'u rms':>6s} {'Kv':>6s} {'TL':>5s} {'Km':>6s} {'N':>5s} {'motion':>6s} {'hits':>5s}",
        f"{'':12s} {'rad/s':>8s} {'rad/s':>7s} {'deg':>5s} {'s':>5s} {'deg':>6s} {'':>6s} {'1/rad':>6s} "
        f"{'s':>5s} {'s/rad':>6s} {'':>5s} {'share':>6s} {'':>5s}",
    ]
    for r in results:
        c = r.crossover
        lines.append(
            f"{r.condition:12s} {c.omega_c_rad_s:8.2f} {r.predicted_crossover_rad_s:7.2f} "
            f"{c.phase_margin_deg:5.1f} {c.tau_e_s:5.3f} {np.degrees(r.rms_error_rad):6.3f} "
            f"{r.rms_control:6.4f} {r.pilot.visual.gain:6.3f} {r.pilot.visual_lead_s:5.3f} "
            f"{r.pilot.motion_gain:6.3f} {r.pilot.threshold_gain:5.3f} {r.motion_share:6.3f} "
            f"{r.limit_hits:5d}"
        )
    return "\n".join(lines)


def as_dict(result: ConditionResult) -> dict:
    """One condition's figures as plain values (SI), e.g. for JSON."""
    c = result.crossover
    return {
        "condition": result.condition,
        "crossover_rad_s": c.omega_c_rad_s,
        "rule_crossover_rad_s": result.predicted_crossover_rad_s,
        "phase_margin_deg": c.phase_margin_deg,
        "tau_e_s": c.tau_e_s,
        "rms_error_rad": result.rms_error_rad,
        "rms_control": result.rms_control,
        "visual_gain": result.pilot.visual.gain,
        "visual_lead_s": result.pilot.visual_lead_s,
        "visual_delay_s": result.pilot.visual.delay_s,
        "motion_gain": result.pilot.motion_gain,
        "motion_delay_s": result.pilot.motion_delay_s,
        "rate_threshold_radps": result.pilot.rate_threshold_radps,
        "threshold_gain": result.pilot.threshold_gain,
        "motion_share": result.motion_share,
        "limit_hits": result.limit_hits,
    }
