"""Synthetic pilots in the loop: a ``pilot_models`` pilot model closing a loop on the sim's State.

Tasks (a ``[pilot]`` table of a pilot script, :class:`simulator.pilot_script.PilotTask`):

* ``pitch-hold``: displayed error θ_target − θ (rad) → stick_pitch.
* ``bank-hold``: φ_target − φ (rad) → stick_roll; with the script's ``hold_altitude`` a second loop of
  the same model holds the trim altitude (``altitude-hold``, target 0), as for ``heading-hold``.
* ``altitude-hold``: an outer altitude loop over the pitch-hold loop: θ_target = θ_trim +
  K_h·(h_target − h), limited to ±``PITCH_COMMAND_LIMIT_RAD``. The outer loop follows McRuer's
  multi-loop rule (outer crossover well below the inner one): h/θ ≈ V/s near its crossover, so the pure
  gain K_h = ω_outer / V with ω_outer = ωc_inner / ``OUTER_LOOP_SEPARATION`` gives the crossover law
  there (ωc_inner the attitude loop's own, ``attitude_open_loop``: the rule's 4 rad/s on most
  attitudes, lower where a model keeps its margins: 2.7-3.3 rad/s for the structural pilot, 1.8 on the
  F-16's bank before it made lead there, where taking the rule's put the heading loop 3.7 times below
  it and the F-16 rolled at 40°/s RMS in calm air).
* ``heading-hold``: an outer heading loop over the bank-hold loop, the same way: φ_target = φ_trim +
  K_ψ·(ψ_target − ψ_held) (the error wrapped to ±180°), limited to ±``BANK_COMMAND_LIMIT_RAD``; a
  coordinated turn has ψ̇ = g·tan φ / V, so ψ/φ ≈ g/(V s) and K_ψ = ω_outer·V/g. The heading the loop
  holds, ψ_held, is the ground track χ (from the NED velocity) plus the heading's offset from it (ψ − χ:
  the wind's drift and the sideslip) low-passed over ``HEADING_OFFSET_TIME_S``: the track for the loop's
  quick changes (where the aircraft goes, which only the forces turn), the heading for its steady value
  (in steady flight ψ_held = ψ, and a steady crosswind's drift is held, not flown out). Neither the
  nose's ψ nor the air path's ψ + β will do at the loop's gain (K_ψ 2.7 on the Navion, 7.9 on the F-16):
  ψ swings with the Dutch roll the ailerons excite (fed ψ, the loop drove it into a heading limit cycle,
  8-11° RMS, on the Navion and the C172 in calm air, 29-37°/s RMS roll rate), and β carries every
  lateral gust and, on the F-16, the sideslip of its rolls at once (fed ψ + β, 18-30°/s RMS roll rate
  with the crossover, precision and multimodal pilots on the Navion and the C172 in moderate
  turbulence, and on the F-16 a 100-115°/s roll oscillation with the precision and multimodal pilots,
  in calm air too; 40 s runs, a 30° turn, remnant 0.002, seed 4). With the track: 6.3-15.9°/s in
  moderate turbulence (the bank-hold task's own 5.5-11.0 in the same air), under 1.3°/s in calm air
  (``tests/simulator/test_synthetic_pilot.py``, ``bench/bench_pilot_tasks.py``; with the speed adaptation,
  gain and lead; with the gain alone 6.7-16.1 and 5.4-10.8, and earlier runs of the bench gave 6.8-14.9,
  5.5-13.2 and 1.4). A second
  loop of the same model holds the trim altitude on the pitch axis (``altitude-hold``, target 0), as a
  pilot flies a level turn (without it the Navion lost 125 m in 40 s).
* ``glide-slope``: the run's runway's ILS flown by hand, the glide slope over the pitch-attitude loop and
  the localiser over the bank loop (two loops of the same model, one per axis; the throttle is left to
  the trim or to the autopilot's ``cas_hold``). Pitch: θ_target = θ_trim + (γ_ref − γ_trim) −
  K_h·Δh, Δh the height above the glide slope (m; :meth:`simulator.runway.Runway.
  height_above_glide_slope_m`, linear, not the angular deviation a needle shows, so the loop's gain
  does not grow as the runway nears), K_h the altitude loop's, and γ_ref the air-path angle of the
  descent rate the glide slope asks at the present ground speed (a pilot's "pitch for the descent",
  the rule of thumb of 5 × ground speed in ft/min), limited to ±``PITCH_COMMAND_LIMIT_RAD``. Roll:
  the track over the bank loop, φ_target = φ_trim + K_ψ·(χ_target − χ), χ the ground track
  (from the NED velocity: a wind's drift is flown out, as a pilot crabs on the centre line), χ_target
  = the runway heading − K_y·y (y the distance right of the centre line, m), limited to
  ±``LOCALISER_INTERCEPT_MAX_RAD``; y/χ ≈ V/s, so K_y = ω_outer/(``OUTER_LOOP_SEPARATION``·V), the
  multi-loop rule once more. Without ``flare_height_m`` no flare: past the glide slope's aim point it
  asks for the runway's height; a script's go-around (or the run's end) takes over before. With it the
  pilot flares from that wheel height, lands and holds the aircraft on the runway, wings level
  (:mod:`simulator.flare`).

The pilot model's parameters follow its own adjustment rules (``pilot_models.synthetic``) for the
controlled element the pilot sees: the aircraft's attitude response to the stick, linearised about the
run's trim. ``simulator/linearise.py`` did not exist when this was written, so the element comes from
:func:`linearised_motion` and :func:`attitude_element`: the Jacobian of one RK4 step of the airframe at
trim (central differences, the attitude as a small rotation about the NED axes rather than the
quaternion's four components), turned back into a continuous system exactly (matrix logarithm of the
zero-order-hold pair). The OCM
(``pilot_models.ocm``) builds its internal model on that element's dominant realisation (the position,
heading and the other axis, which the angle does not see or the stick does not move, drop out: 18 states
to 5 on the Navion) and samples the display every ``OCM_SAMPLE_S``.

A pitch pilot adapts its gain to the elevator's effect as the power changes: on an aircraft whose tail
sits in the propeller's slipstream (the C172) the elevator acts at the slipstream's dynamic pressure,
at 28 m/s 0.97 times the free stream's at idle, 1.69 at the power of the level trim and 2.13 at full
power (:func:`simulator.airframe.control_dynamic_pressure_ratio`), so the stick is scaled by that ratio at
trim over the ratio now: the crossover law's gain stays where the element was linearised. (Without it
the hand-flown ILS on the C172 in moderate turbulence strays 16.9 m from the glide slope, RMS 6.3 m,
against 8.9 m and 3.7 m with it, and the test's bounds of 15 m and 5 m; in the first prototype, at full
power, it rang at 4.6 rad/s, a pilot-induced oscillation.) And every pilot adapts its gain and its lead
to the speed: its stick goes through a lead or lag for the phase the element has lost at the design
crossover against the trim and is scaled by the element's gain there at the trim over its gain at the
dynamic pressure now, from trims at 0.7-1.6 times the trim's speed (:mod:`simulator.speed_schedule`; the
pitch pilot's slipstream ratio is then the schedule's at that speed over the ratio now), so the loop keeps
its crossover and margin away from the trim: flown and identified on the Navion's bank at 1.23 times its
trim's speed, 4.00 rad/s and 21.2° against 4.00 and 21.1° at the trim, and 4.81 rad/s and 13.3° at the
trim's gain; on the F-16's at 0.80 times, 4.05 and 21.8° against 4.05 and 21.6°, and 3.15 and 42.0°
(``tests/simulator/test_speed_schedule.py``). The outer loops' gains below take V as the true airspeed
the pilot has adapted to (low-passed the same way), not the trim's.

The ``multimodal`` model (:mod:`pilot_models.multimodal`, any task: its loop is the attitude loop) also
feels the motion platform: the angular rate the run's cueing stage last gave about the task's axis
(:attr:`simulator.cueing_stage.CueingStage.platform_omega_radps`, 0 without a platform), and adapts
to the motion it gets, learnt before the flight (:func:`sim_motion`): the run's washout and safety stage
fed the aircraft's whole linearised motion that comes with the task's attitude rate
(:func:`linearised_motion`: body rates and the specific force at the CG, taken to the head as the
cueing stage does), so a washout's tilt coordination of the head's acceleration is learnt with its
rotational channel. The classical washout's cab roll is then mostly that tilt, lagging the roll rate and
growing with frequency (fidelity 0.24 at 4 rad/s on the Navion), and the pilot ignores it (its weight
on the motion is 0); its cab pitch on the Navion (fidelity 0.60) the pilot uses a little. Motion can do
little for these tasks anyway: the crossover law asks little lead there (0.16-0.25 s), and one-to-one
motion lowers the RMS error the rule predicts by 2-3 % (``bench/bench_multimodal.py``). Where the task
has a disturbance, it feels the motion through the axis's rotation perception threshold
(``pilot_models.vestibular.ANGULAR_RATE_THRESHOLD_RADPS``), designed against that disturbance as
:mod:`cueing.motion_benefit` does: the script's sums of sines on the pilot's axis (``disturbance =
true``, a tracking task) and the run's continuous turbulence, as the equivalent disturbance at the
stick that moves the attitude as it does (:mod:`simulator.turbulence_disturbance`, from the linearised
step's gust inputs: it predicts the crossover pilot's bank RMS in moderate turbulence on the Navion
within 3-11 %, its roll rate within 5-16 %, both low; ``tests/simulator/test_turbulence_disturbance.py``).
With neither (calm air, no forcing) there is nothing to size a threshold against, and the pilot feels
all the motion. The pilot has a design for the run's air and for each air the script's turbulence
actions switch to, and flies on with the new one at the switch (:meth:`SyntheticPilot.fly_in`). Its
designs are :class:`MultimodalDesigner`'s, which pickles, so a design for air commanded on the bus, or
for the motion a live cueing switch gives (:meth:`SyntheticPilot.learn`), can be made in a child
process while the loop flies on (:mod:`simulator.pilot_source`).

Determinism: the pilot's remnant is seeded from the run's seed; the pilot sees the State published on the
previous tick (one tick of transport delay, 2 ms at 500 Hz, on top of the model's own delay).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import msgspec
import numpy as np
from scipy import linalg

from pilot_models import elements, identification, ocm, synthetic
from pilot_models.elements import ControlledElement
from pilot_models.forcing import Lines
from pilot_models.multimodal import (
    MotionResponse,
    MultimodalPilot,
    TransferFunction,
    canals,
    multimodal_class_and_delay,
    multimodal_model,
    no_motion,
)
from pilot_models.scripted import ControlInput
from pilot_models.tracking import Pilot
from pilot_models.vestibular import ANGULAR_RATE_THRESHOLD_RADPS, CANAL_PITCH, CANAL_ROLL
from simulator import airframe
from simulator.aircraft import AircraftModel
from simulator.flare import TAIL_CLEARANCE_RAD, Flare, tail_strike_pitch_rad, zero_lift_alpha_rad
from simulator.messages import Controls, PilotInput, State
from simulator.pilot_script import PilotTask
from simulator.rigid_body import G0_MPS2, quat_conjugate, quat_multiply, quat_to_euler
from simulator.runway import Runway
from simulator.speed_schedule import ADAPTATION_TIME_S, SPEED_FACTORS, PhaseCorrector, speed_schedule
from simulator.trim import TrimResult
from simulator.turbulence import TurbulenceConfig
from simulator.turbulence_disturbance import equivalent_stick_disturbance

PITCH_COMMAND_LIMIT_RAD = math.radians(10.0)
"""Largest pitch-attitude change from trim the altitude loop asks of the pitch loop."""

TRIM_TIME_S = 5.0
"""Time constant (s) of the pilot's retrimming: the trim moves at stick/TRIM_TIME_S until the pilot's own
stick is back at zero. An integral action with its zero at 0.2 rad/s, a decade below the crossover
frequencies (2.75-4.3 rad/s), so it costs the loop about 4 degrees of phase at crossover; ours, not part
of the pilot models (which, like the references, describe the pilot around crossover only)."""

ALTITUDE_TRIM_BAND_M = 3.0
"""The altitude error (m) beyond which the altitude loop's retrim moves no faster: a pilot retrims near the
altitude asked for, not on the way there (integrating the whole error of a 30 m climb overshot it)."""

ALTITUDE_TRIM_SEPARATION = 5.0
"""The altitude loop's crossover over the zero of its retrim (ours, as ``TRIM_TIME_S``): the pitch attitude
it asks for moves at K_h·Δh·ω_outer/ALTITUDE_TRIM_SEPARATION, so a standing altitude error (the
attitude level flight needs changes with the speed a climb bleeds) is flown out. The Navion's 30 m climb:
mean error over 20-40 s +0.09 m, within 3 m 5.1 s after the step (an earlier run: +0.12 m, 5.2 s;
without the retrim: −2.31 m, 13.0 s); a fixed 10 s time constant integrating the whole error left the
C172's slower loop overshooting by 2.4 m (``bench/bench_pilot_tasks.py``)."""

HEADING_OFFSET_TIME_S = 10.0
"""Time constant (s) of the heading's offset from the track the heading loop adds to the track (module
doc): twenty times the outer loop's 1/ω_outer, so the Dutch roll (1.6-3 rad/s) in ψ is cut by ≥ 16 and
the loop's dynamics are the track's."""

BANK_COMMAND_LIMIT_RAD = math.radians(30.0)
"""Largest bank-angle change from trim the heading loop asks of the bank loop (a standard-rate turn's
bank at these speeds is 15–20°)."""

LOCALISER_INTERCEPT_MAX_RAD = math.radians(30.0)
"""Largest angle between the track the localiser loop asks for and the runway heading (as the
autopilot's localiser intercept)."""

OUTER_LOOP_SEPARATION = 8.0
"""Crossover frequency of a loop over that of the loop around it (attitude over altitude or heading;
track over the localiser)."""

OCM_SAMPLE_S = 0.01
"""Time step (s) the OCM is designed for and samples the display at in the loop, holding its control for
round(OCM_SAMPLE_S/dt) ticks (exactly the discrete loop it is designed on). Its design solves a Lyapunov
equation over its delay line: at the loop's 500 Hz that is 5× the states and ≈ 10× the time (9 s on
K/s² against 0.8 s at 100 Hz)."""

OCM_ERROR_RMS_RAD = math.radians(0.35)
"""RMS attitude error (rad) of the closed loop the OCM designs its noise from: the disturbance it has
learnt, at the stick, is sized so the loop it flies leaves this error (the noise is π·ρ·σ² of that loop's
variances, and the design depends on nothing else of the size). 0.35°, what the 0.03-stick sum-of-sines
the in-the-loop identification flies leaves on the Navion's and the C172's attitudes (0.33-0.39°); sized
by the stick instead, that disturbance left 3.2° on the F-16's bank, whose roll the stick commands 8
times as hard, and the OCM's own noise rolled it at 8.8°/s RMS in calm air, never within 1° of its bank
(``bench/bench_pilot_tasks.py``). The KBL default of a unit stick (a full deflection) made the noise on
the Navion swing the pitch by 6.7° rms in moderate turbulence."""

ATTITUDE_AXES = {
    "pitch-hold": ("stick_pitch", 1),
    "bank-hold": ("stick_roll", 0),
    "altitude-hold": ("stick_pitch", 1),
    "heading-hold": ("stick_roll", 0),
    "glide-slope": ("stick_pitch", 1),
    "localiser": ("stick_roll", 0),
}
"""Task → (stick axis, index of the attitude angle in (φ, θ, ψ))."""

ControlsFor = Callable[[PilotInput], Controls]
MotionFor = Callable[[int, "AircraftMotion"], MotionResponse]
"""(Body axis (0 roll, 1 pitch), the aircraft's linearised motion that comes with the task's attitude
rate) → the motion the run's platform gives about that axis (what a multimodal pilot learns before it
flies)."""


def sim_motion(
    algorithm: str, platform: str, cueing_period_s: float, parameters: Mapping[str, Any] | None = None
) -> MotionFor:
    """What the sim's cueing stage gives: ``algorithm`` (with ``parameters``, as
    :func:`cueing.washout.make_algorithm` takes them: the run's) through the safety stage on
    ``platform``, one step every ``cueing_period_s``, fed the aircraft's whole motion at the pilot's head
    (the cueing stage's default head position) that comes with the task's attitude rate
    (:func:`cueing.motion_benefit.learnt_motion`, learnt when asked)."""
    from cueing.motion_benefit import learnt_motion
    from cueing.washout import make_algorithm
    from simulator.cueing_stage import DEFAULT_HEAD_FROM_CG_BODY_M, platform_geometry

    geometry = platform_geometry(platform)

    def learn(axis: int, aircraft: AircraftMotion) -> MotionResponse:
        washout = make_algorithm(algorithm, parameters)
        return learnt_motion(
            washout, geometry, axis, cueing_period_s, aircraft.per_attitude_rate, DEFAULT_HEAD_FROM_CG_BODY_M,
            aircraft.trim_specific_force_body_mps2,
        )  # fmt: skip

    return learn


@dataclass(frozen=True)
class AircraftMotion:
    """The airframe's RK4 step at trim linearised (x_{k+1} = A x_k + B u_k + G g_k, deviations, the stick
    ``u``, the turbulence's gust ``g`` held over the step: body-axis velocity u, v, w m/s and rates p,
    q, r rad/s, :class:`simulator.airframe.AirMotion`'s), with the rows that give the task's Euler angle
    (``angle``), the body rates and the specific force at the CG (``force``, ``force_input``: m/s² per
    unit state and per unit stick, body FRD)."""

    dt_s: float
    a: np.ndarray
    b: np.ndarray
    angle: np.ndarray
    force: np.ndarray
    force_input: np.ndarray
    trim_specific_force_body_mps2: tuple[float, float, float]
    gust_input: np.ndarray
    """G (n × 6): the step's response to a unit body-axis gust (u, v, w, p, q, r)."""

    def per_attitude_rate(self, omega_rad_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(body angular rate, specific force at the CG), each (K, 3) complex, per unit rate of the
        task's Euler angle at the angular frequencies ``omega_rad_s`` (K,), rad/s: the sampled system's
        steady response to the stick (the ``cueing.motion_benefit.AircraftMotion`` the pilot learns on)."""
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        eye = np.eye(self.a.shape[0])
        x = np.stack([np.linalg.solve(np.exp(1j * wk * self.dt_s) * eye - self.a, self.b) for wk in w])
        rate = 1j * w * (x @ self.angle)
        omega = x[:, RATE_COORDINATES] / rate[:, None]
        force = (x @ self.force.T + self.force_input) / rate[:, None]
        return omega, force


RATE_COORDINATES = slice(9, 12)
"""Where the body rates p, q, r sit in :func:`linearised_motion`'s coordinates."""


def _attitude_error_coordinates(x0: np.ndarray) -> tuple[Callable, Callable]:
    """(to_state, to_coordinates) of the error-state coordinates about the state ``x0``: the state with its
    quaternion's four components replaced by the attitude's small rotation about the NED axes (rad),
    δ = 2·vec(q ⊗ q_ref⁻¹), so that a pure change of heading is a rotation about NED down alone. The
    four components carry the quaternion's norm as a fifth direction, and a change of one of them mixes
    heading with tilt and norm: about the C172's trim (a bank of 0.07°, its torque trimmed) that put the
    heading's pole at +2.5e-6 1/s, coupled to the pitch and roll attitudes."""

    def to_state(z: np.ndarray) -> np.ndarray:
        rotation = z[6:9]
        half = 0.5 * float(np.linalg.norm(rotation))
        axis = rotation / (2.0 * half) if half > 0.0 else np.zeros(3)
        turn = (math.cos(half), *(math.sin(half) * axis))
        q = quat_multiply(turn, tuple(x0[6:10]))
        return np.concatenate([x0[:6] + z[:6], q, x0[10:] + z[9:]])

    def to_coordinates(x: np.ndarray, reference: np.ndarray) -> np.ndarray:
        error = quat_multiply(tuple(x[6:10]), quat_conjugate(tuple(reference[6:10])))
        sign = 1.0 if error[0] >= 0.0 else -1.0
        return np.concatenate(
            [x[:6] - reference[:6], 2.0 * sign * np.array(error[1:]), x[10:] - reference[10:]]
        )

    return to_state, to_coordinates


def linearised_motion(
    model: AircraftModel, trim: TrimResult, controls_for: ControlsFor, axis: str, angle: int, dt_s: float
) -> AircraftMotion:
    """The airframe's RK4 step about ``trim`` linearised by central differences in the error-state
    coordinates (:func:`_attitude_error_coordinates`: position, velocity, attitude as a rotation about
    the NED axes, body rates at :data:`RATE_COORDINATES`, the model's own states) and the normalised stick
    ``axis``, with Euler angle ``angle``'s (0 φ, 1 θ) and the CG specific force's rows."""
    x0 = np.asarray(trim.state, dtype=float)
    to_state, to_coordinates = _attitude_error_coordinates(x0)
    n = x0.size - 1

    def controls(u: float) -> Controls:
        return controls_for(PilotInput(t_ns=0, seq=0, **{axis: u}))

    def step(x: np.ndarray, u: float, air: airframe.AirMotion | None = None) -> np.ndarray:
        return np.asarray(airframe.step(model, tuple(x), controls(u), dt_s, air))

    def angle_of(x: np.ndarray) -> float:
        return quat_to_euler(tuple(x[6:10]))[angle]

    def force_of(x: np.ndarray, u: float) -> np.ndarray:
        return np.asarray(airframe.outputs(model, tuple(x), controls(u)).specific_force_body_mps2)

    reference = step(x0, 0.0)
    size = np.concatenate([np.abs(x0[:6]), np.zeros(3), np.abs(x0[10:])])  # each coordinate's state scale
    ad, c, force = np.zeros((n, n)), np.zeros(n), np.zeros((3, n))
    for i in range(n):
        h = 1e-6 * max(1.0, size[i])
        dz = np.zeros(n)
        dz[i] = h
        plus, minus = to_state(dz), to_state(-dz)
        ad[:, i] = (
            to_coordinates(step(plus, 0.0), reference) - to_coordinates(step(minus, 0.0), reference)
        ) / (2 * h)
        c[i] = (angle_of(plus) - angle_of(minus)) / (2 * h)
        force[:, i] = (force_of(plus, 0.0) - force_of(minus, 0.0)) / (2 * h)
    du = 1e-4
    bd = (to_coordinates(step(x0, du), reference) - to_coordinates(step(x0, -du), reference)) / (2 * du)
    force_input = (force_of(x0, du) - force_of(x0, -du)) / (2 * du)
    gd = np.zeros((n, 6))
    for j in range(6):
        gust = GUST_STEP * np.eye(6)[j]
        plus, minus = (
            to_coordinates(step(x0, 0.0, airframe.AirMotion.from_gust((0.0, 0.0, 0.0), tuple(g))), reference)
            for g in (gust, -gust)
        )
        gd[:, j] = (plus - minus) / (2 * GUST_STEP)
    f0 = force_of(x0, 0.0)
    trim_force = (float(f0[0]), float(f0[1]), float(f0[2]))
    return AircraftMotion(dt_s, ad, bd, c, force, force_input, trim_force, gd)


GUST_STEP = 1e-4
"""Size of the gust (m/s, rad/s) :func:`linearised_motion`'s central differences take."""


def attitude_element(motion: AircraftMotion, axis: str) -> ControlledElement:
    """The controlled element: the task's Euler angle over the normalised stick ``axis`` of the linearised
    step ``motion``, converted to continuous time by the matrix logarithm of [[A_d, B_d], [0, 1]] (exact
    for a zero-order hold), its class the crossover rule that fits it (:func:`pilot_models.synthetic.
    crossover_class`: an aircraft's attitude lies between K, K/s and K/s²)."""
    n = motion.a.shape[0]
    augmented = np.zeros((n + 1, n + 1))
    augmented[:n, :n], augmented[:n, n], augmented[n, n] = motion.a, motion.b, 1.0
    log = np.real(linalg.logm(augmented)) / motion.dt_s
    element = elements.from_lti(
        (log[:n, :n], log[:n, n : n + 1], motion.angle[None, :], np.zeros((1, 1))), motion.dt_s, axis
    )
    return synthetic.crossover_class(element)


def pilot_model(name: str, element: ControlledElement, remnant: float, noise: bool = False) -> Pilot:
    """The pilot model ``name`` adjusted to ``element`` by its own rules; ``remnant`` (displayed-error
    units) for the linear and structural models, ``noise`` (its own remnant on) for the OCM, which is
    designed at ``OCM_SAMPLE_S`` (a whole number of the element's time steps)."""
    if name == "ocm":
        ticks = max(1, round(OCM_SAMPLE_S / element.dt_s))
        sampled = elements.from_lti(element.continuous, ticks * element.dt_s, element.name)
        unit = ocm.optimal_control_model(sampled, disturbance_std=1.0, noise=noise)
        size = OCM_ERROR_RMS_RAD / unit.closed_loop_std[0]
        return ocm.optimal_control_model(sampled, disturbance_std=size, noise=noise)
    makers = {
        "crossover": synthetic.crossover_model,
        "precision": synthetic.precision_model,
        "structural": synthetic.structural_model,
    }
    return makers[name](element, remnant)


LOOP_GRID_RAD_S = np.logspace(-1, 1.5, 1500)
"""Angular frequencies (rad/s) a pilot's attitude loop is evaluated on."""


def attitude_open_loop(
    model: Pilot, element: ControlledElement, motion: MotionResponse = no_motion
) -> np.ndarray:
    """Yp·Yc of the attitude loop ``model`` closes on ``element`` at ``LOOP_GRID_RAD_S``: continuous, delays
    exact; the OCM's describing function at its sample time; the multimodal pilot with the ``motion``
    it has learnt."""
    w = LOOP_GRID_RAD_S
    if isinstance(model, MultimodalPilot):
        return model.open_loop(element, motion, w)
    if isinstance(model, ocm.OptimalControlPilot):
        return model.discrete_frequency_response(w, model.dt_s) * element.frequency_response(w)
    return model.frequency_response(w) * element.frequency_response(w)


def _forcing_lines(disturbances: tuple[ControlInput, ...], axis: str) -> Lines | None:
    """The sums of sines among ``disturbances`` on ``axis`` as one forcing (stick units), None if none."""
    sines = [i for i in disturbances if i.axis == axis and i.shape == "sum-of-sines"]
    if not sines:
        return None
    return Lines(
        np.concatenate([i.omegas_rad_s for i in sines]),
        np.concatenate([np.abs(i.amplitude) * np.asarray(i.amplitudes) for i in sines]),
    )


def _task_disturbance(
    disturbances: tuple[ControlInput, ...],
    axis: str,
    turbulence: TurbulenceConfig | None,
    linear: AircraftMotion,
    trim: TrimResult,
    wind_ned_mps: tuple[float, float, float],
) -> Lines | None:
    """What disturbs the task's loop, as lines on its stick: the script's sums of sines on ``axis`` and
    the turbulence's equivalent disturbance (:mod:`simulator.turbulence_disturbance`, its axes those of
    the mean wind ``wind_ned_mps`` at the trim, NED m/s), independent, so their lines side by side;
    None if neither."""
    scripted = _forcing_lines(disturbances, axis)
    parts = [] if scripted is None else [scripted]
    if turbulence is not None:
        parts.append(equivalent_stick_disturbance(linear, turbulence, trim.state, wind_ned_mps))
    if not parts:
        return None
    return Lines(
        np.concatenate([p.omega_rad_s for p in parts]), np.concatenate([p.amplitudes for p in parts])
    )


def ground_track_rad(state: State) -> float:
    """The ground track χ (rad from north, clockwise seen from above): the azimuth of the NED velocity."""
    return math.atan2(state.v_ned_mps[1], state.v_ned_mps[0])


def element_response_at(
    model: AircraftModel, run_trim: TrimResult, controls_for: ControlsFor, axis: str, angle: int, dt_s: float,
    omega_rad_s: float, at: TrimResult,
) -> complex:  # fmt: skip
    """The response (rad per unit stick, complex) of the attitude element (:func:`attitude_element`: Euler
    angle ``angle`` over the stick ``axis``) linearised at the trim ``at``, at ``omega_rad_s`` (rad/s);
    ``controls_for`` maps the stick about the run's trim, so its controls are moved to ``at``'s."""
    run, there = run_trim.controls, at.controls
    shift = {
        name: getattr(there, name) - getattr(run, name)
        for name in ("elevator_rad", "aileron_rad", "rudder_rad")
    }

    def about_at(pilot: PilotInput) -> Controls:
        controls = controls_for(pilot)
        moved = {name: getattr(controls, name) + change for name, change in shift.items()}
        return msgspec.structs.replace(controls, throttle=there.throttle, **moved)

    element = attitude_element(linearised_motion(model, at, about_at, axis, angle, dt_s), axis)
    return complex(element.frequency_response(np.array([omega_rad_s]))[0])


def inner_crossover(model: Pilot, element: ControlledElement, felt: MotionResponse = no_motion) -> float:
    """The crossover (rad/s) of the attitude loop ``model`` closes on ``element``, feeling ``felt``."""
    loop = attitude_open_loop(model, element, felt)
    return identification.crossover(identification.FrequencyResponse(LOOP_GRID_RAD_S, loop)).omega_c_rad_s


@dataclass(frozen=True)
class MultimodalDesigner:
    """What a multimodal pilot's design depends on beside the air it flies in: its controlled element
    (the multimodal class's), the motion it has learnt, its remnant (displayed-error units), canals and
    visual delay (s), the task's stick axis and attitude angle, the script's disturbance inputs, the
    aircraft's linearised motion, the trim and the mean wind there (NED, m/s). Everything pickles, so
    :meth:`design` can run in another process (:mod:`simulator.background_job`)."""

    element: ControlledElement
    felt: MotionResponse
    remnant: float
    canal: TransferFunction
    visual_delay_s: float
    axis: str
    angle: int
    disturbances: tuple[ControlInput, ...]
    linear: AircraftMotion
    trim: TrimResult
    wind_ned_mps: tuple[float, float, float]

    def design(self, turbulence: TurbulenceConfig | None) -> tuple[MultimodalPilot, float]:
        """The pilot for the air ``turbulence`` (None: calm) and its attitude loop's crossover (rad/s):
        its perception threshold sized against what disturbs the task there (module doc), none where
        nothing does. 1-3 s."""
        forcing = _task_disturbance(
            self.disturbances, self.axis, turbulence, self.linear, self.trim, self.wind_ned_mps
        )
        threshold = 0.0 if forcing is None else float(ANGULAR_RATE_THRESHOLD_RADPS[self.angle])
        pilot = multimodal_model(
            self.element, self.felt, self.remnant, self.canal, self.visual_delay_s,
            rate_threshold_radps=threshold, disturbance=forcing,
        )  # fmt: skip
        return pilot, inner_crossover(pilot, self.element, self.felt)


Cueing = tuple[str, str, float, Mapping[str, Any]]
"""What a run's cueing stage runs, as :func:`sim_motion` takes it: algorithm, platform, cueing period (s),
the algorithm's parameters."""


def design_all(
    designers: tuple[MultimodalDesigner, ...],
    turbulence: TurbulenceConfig | None,
    cueing: Cueing | None = None,
) -> list[tuple[MultimodalDesigner, MultimodalPilot, float]]:
    """Each designer's design for the air ``turbulence`` and its crossover (rad/s), one after another (a
    background job's body), with the designer it was made with: with ``cueing`` (a live switch's) a
    designer that has first learnt the motion the platform now gives."""
    if cueing is not None:
        learn = sim_motion(*cueing)
        designers = tuple(replace(d, felt=learn(d.angle, d.linear)) for d in designers)
    return [(designer, *designer.design(turbulence)) for designer in designers]


class SyntheticPilot:
    """A pilot model flying a task on the sim: ``stick(t_s, state)`` gives its stick deflection."""

    def __init__(
        self, task: PilotTask, model: AircraftModel, trim: TrimResult, controls_for: ControlsFor, dt_s: float,
        seed: int, motion: MotionFor | None = None, runway: Runway | None = None,
        disturbances: tuple[ControlInput, ...] = (), turbulence: TurbulenceConfig | None = None,
        later_turbulence: tuple[TurbulenceConfig | None, ...] = (),
        wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:  # fmt: skip
        """``disturbances``: the script's disturbance inputs (``disturbance = true``), ``turbulence``: the
        run's continuous turbulence (None: none), ``later_turbulence``: the air the run may switch to
        (the script's turbulence actions'), ``wind_ned_mps``: the mean wind at the trim (NED, m/s; near
        the ground it sets the turbulence's axes); the multimodal pilot sizes its perception threshold
        against the sums of sines on its axis and the turbulence, with a design for each air (module
        doc)."""
        self.task, self.dt_s, self.seed = task, dt_s, seed
        self.runway = Runway() if runway is None else runway
        self.axis, self.angle = ATTITUDE_AXES[task.task]
        linear = linearised_motion(model, trim, controls_for, self.axis, self.angle, dt_s)
        self.element = attitude_element(linear, self.axis)
        self.felt = no_motion
        self.designer: MultimodalDesigner | None = None
        """What the multimodal pilot's designs depend on beside the air (None for the other models)."""
        self.designs: dict[TurbulenceConfig | None, MultimodalPilot] = {}
        """The multimodal pilot's design for each air it may fly in (empty for the other models)."""
        self._crossovers: dict[TurbulenceConfig | None, float] = {}
        """Each design's attitude-loop crossover (rad/s), worked out with the design, not at a switch in
        the loop's tick."""
        if task.model == "multimodal":  # adapted to the motion the run's platform gives about its axis
            self.felt = no_motion if motion is None else motion(self.angle, linear)
            canal = canals(CANAL_ROLL if self.angle == 0 else CANAL_PITCH)
            self.element, visual_delay_s = multimodal_class_and_delay(self.element, canal)
            self.designer = MultimodalDesigner(
                self.element, self.felt, task.remnant, canal, visual_delay_s, self.axis, self.angle,
                disturbances, linear, trim, wind_ned_mps,
            )  # fmt: skip
            for air in dict.fromkeys((turbulence, *later_turbulence)):
                self.take_design(air, *self.designer.design(air))
            pilot, crossover = self.designs[turbulence], self._crossovers[turbulence]
        else:
            pilot = pilot_model(task.model, self.element, task.remnant, task.noise)
            crossover = inner_crossover(pilot, self.element, self.felt)
        trim_euler_rad = quat_to_euler(tuple(trim.state[6:10]))
        self.trim_angle_rad = trim_euler_rad[self.angle]
        self.trim_altitude_m = -trim.state[2]
        self.trim_heading_rad = trim_euler_rad[2]
        u, _, w = trim.state[3:6]
        self.trim_gamma_rad = trim_euler_rad[1] - math.atan2(w, u)  # wings level: γ = θ − α
        speed_mps = math.hypot(*trim.state[3:6])
        self.speed_mps = self.adapted_speed_mps = speed_mps
        self._fly_with(pilot, crossover)
        self.aircraft = model
        response_at = partial(element_response_at, model, trim, controls_for, self.axis, self.angle, dt_s)
        self.adapts = task.adapt_to_speed and speed_mps > 1.0
        factors = SPEED_FACTORS if self.adapts else (1.0,)
        self.speed_schedule = speed_schedule(model, trim, response_at, crossover, factors)
        self.flare = None
        if task.flare_height_m is not None:
            if model.gear is None:
                raise ValueError(f"{model.name} has no landing gear: the glide-slope task cannot flare")
            legs = tuple(leg.position_body_m for leg in model.gear.legs)
            alpha_trim = math.atan2(w, u)
            self.flare = Flare(
                task.flare_height_m, legs, self.trim_gamma_rad, alpha_trim, speed_mps,
                zero_lift_alpha_rad(model, trim), tail_strike_pitch_rad(model.gear) - TAIL_CLEARANCE_RAD,
            )  # fmt: skip
        self.reset()

    def _fly_with(self, model: Pilot, inner_crossover_rad_s: float) -> None:
        """Take ``model`` as the attitude loop's pilot, and the outer loops' gains from the crossover
        (rad/s) of the loop it closes."""
        self.model = model
        self.inner_crossover_rad_s = inner_crossover_rad_s
        self.altitude_trim_rate = self._omega_outer() / ALTITUDE_TRIM_SEPARATION  # 1/s
        self._set_outer_gains(self.adapted_speed_mps)

    def _omega_outer(self) -> float:
        """The outer loops' crossover (rad/s), the multi-loop rule's below the attitude loop's."""
        return self.inner_crossover_rad_s / OUTER_LOOP_SEPARATION

    def _set_outer_gains(self, speed_mps: float) -> None:
        """The outer loops' gains for the true airspeed ``speed_mps`` (m/s): h/θ ≈ V/s, ψ/φ ≈ g/(V s),
        y/χ ≈ V/s (module doc), so each keeps its crossover at that speed."""
        omega_outer = self._omega_outer()
        self.altitude_gain_rad_per_m = omega_outer / speed_mps
        self.heading_gain = omega_outer * speed_mps / G0_MPS2
        self.localiser_gain_rad_per_m = omega_outer / (OUTER_LOOP_SEPARATION * speed_mps)

    def needs_design(self, turbulence: TurbulenceConfig | None) -> bool:
        """Whether this is a multimodal pilot with no design for the air ``turbulence`` (None: calm)."""
        return self.designer is not None and turbulence not in self.designs

    def take_design(
        self, turbulence: TurbulenceConfig | None, design: MultimodalPilot, crossover: float
    ) -> None:
        """Keep ``design`` (its attitude loop's crossover, rad/s) as the one for the air ``turbulence``
        (:meth:`MultimodalDesigner.design`'s, made here or in another process)."""
        self.designs[turbulence], self._crossovers[turbulence] = design, crossover

    def learn(self, designer: MultimodalDesigner) -> None:
        """The run's platform now moves as ``designer`` has learnt (a live cueing switch): it replaces
        this pilot's designer, and the designs, made for the motion before, are dropped (the one flown
        is flown until another is taken up)."""
        self.designer, self.felt = designer, designer.felt
        self.designs.clear()
        self._crossovers.clear()

    def fly_in(self, turbulence: TurbulenceConfig | None) -> str:
        """The run's air has switched to ``turbulence`` (None: calm): the multimodal pilot flies on with
        its design for that air, its state carried over (``MultimodalPilot.continued_state``: no step in
        its stick), or keeps its design where it has none for it yet (a turbulence commanded on the bus,
        not in the script: the sim has it made, :mod:`simulator.pilot_source`). Returns what it did, for
        the run's Event ('' when nothing changed)."""
        if self.designer is None:
            return ""
        design = self.designs.get(turbulence)
        if design is None:
            return f"the {self.task.task} pilot keeps its design until one for this air is made"
        if design is self.model:
            return ""
        self.state = design.continued_state(self.state, self.model)
        self._fly_with(design, self._crossovers[turbulence])
        uses = (
            "the motion not used"
            if design.motion_gain == 0
            else f"Km {design.motion_gain:.3g}, threshold gain {design.threshold_gain:.3g}"
        )
        return f"the {self.task.task} pilot flies its design for it ({uses})"

    def reset(self) -> None:
        """The pilot at rest (fresh delay line, filters and remnant generator), in its present design
        (the air's: a reset does not change the air)."""
        self.state = self.model.initial_state(self.dt_s, self.seed)
        self.trim_stick = 0.0
        self.phase_corrector = PhaseCorrector()
        self.adapted_qbar_pa = self.speed_schedule.trim_qbar_pa
        self.adapted_speed_mps = self.speed_mps
        self._set_outer_gains(self.speed_mps)
        self.heading_offset_rad: float | None = None
        self.altitude_trim_rad = 0.0
        if self.flare is not None:
            self.flare.reset()

    def target_angle_rad(self, t_s: float, state: State | None) -> float:
        """The attitude the pilot is holding at ``t_s`` (rad)."""
        change = self.task.target if t_s >= self.task.at_s else 0.0
        if self.task.task == "altitude-hold":
            h = self.trim_altitude_m if state is None else state.h_msl_m
            error = self.trim_altitude_m + change - h
            command, limit = (
                self.altitude_gain_rad_per_m * error + self.altitude_trim_rad,
                PITCH_COMMAND_LIMIT_RAD,
            )
            if abs(command) < limit:  # the retrim holds while the command is limited (no wind-up)
                self.altitude_trim_rad += (
                    self.altitude_gain_rad_per_m
                    * max(-ALTITUDE_TRIM_BAND_M, min(ALTITUDE_TRIM_BAND_M, error))
                    * self.dt_s
                    * self.altitude_trim_rate
                )
        elif self.task.task == "heading-hold":
            psi = self._held_heading_rad(state)
            error = math.remainder(self.trim_heading_rad + change - psi, 2 * math.pi)
            command, limit = self.heading_gain * error, BANK_COMMAND_LIMIT_RAD
        elif self.task.task == "glide-slope":
            command, limit = self._glide_slope_command(t_s, state), PITCH_COMMAND_LIMIT_RAD
        elif self.task.task == "localiser":
            command, limit = self._localiser_command(t_s, state), BANK_COMMAND_LIMIT_RAD
        else:
            return self.trim_angle_rad + change
        return self.trim_angle_rad + max(-limit, min(limit, command))

    def _held_heading_rad(self, state: State | None) -> float:
        """The heading the heading loop closes on (rad): the ground track plus the heading's offset from it,
        low-passed over ``HEADING_OFFSET_TIME_S`` (module doc); advances that filter a tick."""
        if state is None:
            return self.trim_heading_rad
        track = ground_track_rad(state)
        offset = math.remainder(state.euler_rad[2] - track, 2 * math.pi)
        if self.heading_offset_rad is None:
            self.heading_offset_rad = offset
        else:
            change = math.remainder(offset - self.heading_offset_rad, 2 * math.pi)
            self.heading_offset_rad += change * self.dt_s / HEADING_OFFSET_TIME_S
        return track + self.heading_offset_rad

    def _glide_slope_command(self, t_s: float, state: State | None) -> float:
        """Pitch-attitude change from trim (rad) that flies the runway's glide slope (module doc)."""
        if state is None or t_s < self.task.at_s:
            return 0.0
        rw = self.runway
        descent_mps = rw.glide_slope_descent_mps(state.v_ned_mps)
        if self.flare is not None:
            self.flare.update(t_s, state, descent_mps)
            if self.flare.landed:
                return self.flare.landed_pitch_rad(state) - self.trim_angle_rad
            if self.flare.flaring:
                return self.flare.flare_pitch_change_rad(t_s, state)
        gamma_ref = -math.asin(max(-1.0, min(1.0, descent_mps / max(state.tas_mps, 1.0))))
        deviation_m = rw.height_above_glide_slope_m(state.position_ned_m)
        return gamma_ref - self.trim_gamma_rad - self.altitude_gain_rad_per_m * deviation_m

    def _localiser_command(self, t_s: float, state: State | None) -> float:
        """Bank-angle change from trim (rad) that flies the runway's centre line (module doc)."""
        if state is None or t_s < self.task.at_s:
            return 0.0
        rw = self.runway
        if self.flare is not None:  # the same flare as the pitch loop's, for its phases and the pedals
            self.flare.update(t_s, state, rw.glide_slope_descent_mps(state.v_ned_mps))
            if self.flare.landed:  # wings level on the runway
                return -self.trim_angle_rad
        _, right_m = rw.along_across_m(state.position_ned_m)
        offset = max(
            -LOCALISER_INTERCEPT_MAX_RAD,
            min(LOCALISER_INTERCEPT_MAX_RAD, self.localiser_gain_rad_per_m * right_m),
        )
        track = ground_track_rad(state)
        return self.heading_gain * math.remainder(rw.heading_rad - offset - track, 2 * math.pi)

    def pedal(self, state: State | None) -> float:
        """The pilot's pedal for this tick (normalised, + right): from the flare on, the glide-slope task's
        roll loop also flies the pedals (the crab out, then the rollout's steering: :mod:`simulator.flare`),
        0 otherwise."""
        if self.flare is None or state is None or self.task.task != "localiser":
            return 0.0
        if not (self.flare.flaring or self.flare.landed):
            return 0.0
        return self.flare.steering_pedal(state.t_ns * 1e-9, state, self.runway)

    def stick(
        self, t_s: float, state: State | None, platform_omega_radps: tuple[float, float, float] | None = None
    ) -> float:
        """The pilot's stick on its axis for this tick (normalised, −1..1), from the last State seen and
        (the multimodal pilot) the platform's last angular rate, platform axes, rad/s (None: no platform)."""
        if state is not None and self.adapts and (self.flare is None or not self.flare.landed):
            share = self.dt_s / ADAPTATION_TIME_S  # the speed adapted to (speed_schedule's module doc)
            self.adapted_qbar_pa += (state.qbar_pa - self.adapted_qbar_pa) * share
            self.adapted_speed_mps += (state.tas_mps - self.adapted_speed_mps) * share
            self._set_outer_gains(self.adapted_speed_mps)
        angle = self.trim_angle_rad if state is None else state.euler_rad[self.angle]
        error = self.target_angle_rad(t_s, state) - angle
        if self.angle == 0:
            error = math.remainder(error, 2 * math.pi)
        if isinstance(self.model, MultimodalPilot):
            rate = 0.0 if platform_omega_radps is None else platform_omega_radps[self.angle]
            stick = self.model.step(self.state, error, rate, self.dt_s)
        else:
            stick = self.model.step(self.state, error, self.dt_s)
        stick *= self.task.gain
        if state is not None:  # the lead or lag and the gain adapted to the speed
            schedule, qbar = self.speed_schedule, self.adapted_qbar_pa
            phase = schedule.phase_correction_rad(qbar)
            stick = self.phase_corrector.step(stick, phase, schedule.crossover_rad_s, self.dt_s)
            stick *= schedule.stick_scale(qbar)
            if self.axis == "stick_pitch":  # the slipstream's share of its effect
                stick *= schedule.trim_pressure_ratio(qbar) / airframe.control_dynamic_pressure_ratio(
                    self.aircraft, state
                )
        self.trim_stick += stick * self.dt_s / TRIM_TIME_S
        return max(-1.0, min(1.0, stick + self.trim_stick))
