"""The multimodal pilot in the sim: bank- and pitch-hold pilot scripts whose pilot feels the sim's own cueing
output (the cueing stage's platform angular rate), on a real bus session in this process.

A platform that never moves (the neutral washout) must give the run without a platform bit for bit: the
vestibular path then gets exactly zero and the pilot is its visual path. The classical washout moves the
cab, but what it gives about the task's axis with the aircraft's whole motion (its tilt coordination of
the head's lateral or longitudinal acceleration, besides its rotational channel) lags the attitude rate
and grows with frequency: the pilot, who learns that before the flight, trusts it little (fidelity
0.24 at 4 rad/s) and finds that any weight on it leaves more error; it ignores it, so it flies the
no-platform run bit for bit, without the ringing the old roll-only learning gave (8.4°/s RMS roll
rate). Pitch: 5° steps on the Navion, the C172 and the F-16.
"""

from __future__ import annotations

import numpy as np
import pytest

from simulator import bus, messages
from simulator.sim_node import SimConfig
from tests.helpers import fly_and_collect, free_port

BANK = '[pilot]\nmodel = "multimodal"\ntask = "bank-hold"\ntarget_deg = 20.0\nat_s = 1.0\nremnant = 0.002\n'
PITCH = '[pilot]\nmodel = "multimodal"\ntask = "pitch-hold"\ntarget_deg = 5.0\nat_s = 1.0\nremnant = 0.002\n'
RUNS = {
    "bank none": ("navion", BANK, "none"),
    "bank neutral": ("navion", BANK, "neutral"),
    "bank classical": ("navion", BANK, "classical"),
    "navion pitch none": ("navion", PITCH, "none"),
    "navion pitch classical": ("navion", PITCH, "classical"),
    "c172 pitch none": ("c172", PITCH, "none"),
    "c172 pitch classical": ("c172", PITCH, "classical"),
    "f16 pitch none": ("f16", PITCH, "none"),
}
DURATION_S = {"f16 pitch none": 15.0}
"""Sim time of a run (s) where not 8 s."""


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, list]]:
    folder = tmp_path_factory.mktemp("multimodal")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = {}
    session = bus.open_session(endpoint)
    try:
        for name, (aircraft, text, cueing) in RUNS.items():
            script = folder / f"{name.replace(' ', '-')}.toml"
            script.write_text(text)
            config = SimConfig(
                aircraft=aircraft, rate_hz=500, mode="fast", duration_s=DURATION_S.get(name, 8.0),
                run=name.replace(" ", "-"),
                pilot=str(script), cueing=cueing, seed=3,
            )  # fmt: skip
            types = {"state": messages.State, "cueing": messages.CueingState}
            out[name] = fly_and_collect(session, config, types)[1]
    finally:
        session.close()
    return out


def _angle_deg(states: list[messages.State], axis: int) -> np.ndarray:
    return np.degrees([s.euler_rad[axis] for s in states])


def _late(states: list[messages.State], values: np.ndarray) -> np.ndarray:
    t = np.array([s.t_ns for s in states]) * 1e-9
    return values[t > 5.0]


def test_a_platform_that_never_moves_is_no_platform(runs) -> None:
    assert [s.euler_rad for s in runs["bank neutral"]["state"]] == [
        s.euler_rad for s in runs["bank none"]["state"]
    ]
    assert all(c.platform_omega_radps == (0.0, 0.0, 0.0) for c in runs["bank neutral"]["cueing"])


def test_the_pilot_ignores_the_classical_washouts_false_roll_cue_and_does_not_ring(runs) -> None:
    """The cab rolls (more than 1°/s somewhere, mostly tilt coordination), the pilot learnt that using it
    costs crossover: the bank run is the no-platform run bit for bit, bank within 1° of the 20° target and
    roll rate under 2°/s RMS over 5-8 s (the roll-only learning rang at 8.4°/s RMS)."""
    felt = np.array([c.platform_omega_radps[0] for c in runs["bank classical"]["cueing"]])
    assert np.max(np.abs(felt)) > np.radians(1.0)
    states = runs["bank classical"]["state"]
    assert [s.euler_rad for s in states] == [s.euler_rad for s in runs["bank none"]["state"]]
    assert abs(np.mean(_late(states, _angle_deg(states, 0))) - 20.0) < 1.0
    p = _late(states, np.degrees([s.omega_body_radps[0] for s in states]))
    assert np.sqrt(np.mean(p**2)) < 2.0


@pytest.mark.parametrize(
    "name,uses_motion", [("navion pitch classical", True), ("c172 pitch classical", False)]
)
def test_the_pitch_hold_pilot_holds_a_5_degree_step_with_the_classical_washout(
    runs, name: str, uses_motion: bool
) -> None:
    """Pitch within 1° of trim + 5° on average over 5-8 s (the pilot's slow retrim leaves ≈ 0.4-0.5°) and
    pitch rate under 2°/s RMS there (the C172's design keeps 2 dB of gain margin: with the crossover
    law's 0.4 dB it rang at 4.5 rad/s, 4°/s RMS); the cab pitched (over 1°/s). On the Navion the cue
    (fidelity 0.60 at 4 rad/s) is worth a little, so the pilot feels it and flies another run than
    without a platform. On the C172 (its pitch a gain slope of 0.5 near crossover, taken as K/s:
    ``synthetic.crossover_class``) the crossover law asks no lead at the default trim (1° of lag, left
    out: ``multimodal.LAG_LEFT_OUT_RAD``), so there is none for motion to replace: the pilot ignores the
    cue and flies the no-platform run bit for bit (it used the cue while the C172's linear Cm, −1.78/rad,
    left it asking a little lead)."""
    states = runs[name]["state"]
    alone = runs[name.replace("classical", "none")]["state"]
    assert ([s.euler_rad for s in states] != [s.euler_rad for s in alone]) == uses_motion
    theta = _angle_deg(states, 1)
    assert abs(np.mean(_late(states, theta)) - theta[0] - 5.0) < 1.0
    q = _late(states, np.degrees([s.omega_body_radps[1] for s in states]))
    assert np.sqrt(np.mean(q**2)) < 2.0
    felt = np.array([c.platform_omega_radps[1] for c in runs[name]["cueing"]])
    assert np.max(np.abs(felt)) > np.radians(1.0)


def test_on_the_f16_the_multimodal_pilot_shortens_its_visual_delay_to_fly_k_over_s(runs) -> None:
    """The F-16's pitch attitude (a gain slope of 1.69 near crossover) is K/s to the crossover model, with
    52° of its lead; the multimodal pilot's visual path finds no gain there with K/s's margins at its
    default delay of 0.25 s, and flies it at 0.225 s (``multimodal.multimodal_class_and_delay``). Flown
    as K/s² at 0.25 s instead (19° and 2 dB of margin) the pitch rang at ≈ 2.4 rad/s after the 5° step
    (pitch rate 2.65°/s RMS over 5-8 s, 1.46°/s over 8-15 s); now it settles as the Navion's and the
    C172's: within 1° from 3.1 s after the step (Navion 2.9 s, C172 2.4 s), pitch rate 0.92°/s RMS over
    5-8 s and 0.47°/s over 8-15 s (the remnant's; Navion and C172 0.44 and 0.46°/s)."""
    from functools import partial

    from pilot_models import multimodal
    from pilot_models.vestibular import CANAL_PITCH
    from simulator.flight import Flight
    from simulator.sim_node import controls_from_pilot
    from simulator.synthetic_pilot import attitude_element, linearised_motion

    flight = Flight(SimConfig(aircraft="f16", rate_hz=500, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, "stick_pitch", 1, flight.dt_s)
    element = attitude_element(linear, "stick_pitch")
    canal = multimodal.canals(CANAL_PITCH)
    assert element.integrators == 1
    with pytest.raises(ValueError, match="no gain keeps a stable loop"):
        multimodal.multimodal_model(element, multimodal.no_motion, canal=canal)
    flown, delay_s = multimodal.multimodal_class_and_delay(element, canal)
    assert (flown.integrators, delay_s) == (1, 0.225)
    states = runs["f16 pitch none"]["state"]
    t = np.array([s.t_ns for s in states]) * 1e-9
    theta, q = _angle_deg(states, 1), np.degrees([s.omega_body_radps[1] for s in states])
    first, then = (t > 5.0) & (t <= 8.0), t > 8.0
    assert np.max(np.abs(theta[t > 4.5] - theta[0] - 5.0)) < 1.0
    assert np.sqrt(np.mean(q[first] ** 2)) < 1.5
    assert np.sqrt(np.mean(q[then] ** 2)) < 0.7


def test_what_the_pilot_learns_of_the_classical_washout_is_mostly_tilt_coordination() -> None:
    """The Navion's bank task with the classical washout (Moog, 62.5 Hz): the motion the pilot learns,
    fed the aircraft's whole linearised motion, is not the rotational channel's 0.07·high-pass (what it
    learns from the roll rate alone, which is also what the aircraft path gives with the roll rate only,
    no head offset and level flight's specific force, to 1e-9): the tilt coordination of the head's
    lateral acceleration makes it lag and grow with frequency (above 1 at 8 rad/s). The rule's weight on
    it is 0: the pilot is its visual path (the no-platform pilot's gains)."""
    from functools import partial

    from cueing.motion_benefit import learnt_motion
    from cueing.washout import make_algorithm
    from pilot_models.multimodal import motion_fidelity
    from simulator.cueing_stage import platform_geometry
    from simulator.flight import Flight
    from simulator.pilot_script import PilotTask
    from simulator.sim_node import controls_from_pilot
    from simulator.synthetic_pilot import SyntheticPilot, linearised_motion, sim_motion

    flight = Flight(SimConfig(aircraft="navion", rate_hz=500, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, "stick_roll", 0, flight.dt_s)
    w = np.array([2.0, 4.0, 8.0])
    whole = sim_motion("classical", "moog", 0.016)(0, linear)(w)
    alone = learnt_motion(make_algorithm("classical"), platform_geometry("moog"), 0, 0.016)
    assert np.all(np.abs(alone(w)) < 0.08) and np.abs(whole[2]) > 1.0
    assert np.all(np.angle(whole[1:]) < np.radians(-30.0))  # lags the roll rate
    assert motion_fidelity(complex(whole[1])) == pytest.approx(0.24, abs=0.03)  # at ωc, 4 rad/s

    def roll_only(omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rates = np.zeros((len(omega), 3), dtype=complex)
        rates[:, 0] = 1.0
        return rates, np.zeros((len(omega), 3), dtype=complex)

    same = learnt_motion(make_algorithm("classical"), platform_geometry("moog"), 0, 0.016, roll_only)
    np.testing.assert_allclose(same(w), alone(w), rtol=1e-9, atol=1e-12)
    task = PilotTask(model="multimodal", task="bank-hold", target=0.3, at_s=1.0)
    moving = SyntheticPilot(
        task, flight.model, flight.trim, controls_for, flight.dt_s, 0, sim_motion("classical", "moog", 0.016)
    )
    still = SyntheticPilot(task, flight.model, flight.trim, controls_for, flight.dt_s, 0)
    assert moving.model.motion_gain == 0.0 and moving.model.visual == still.model.visual


def test_what_the_pilot_learns_is_the_runs_washout_with_its_parameters() -> None:
    """sim_motion with the run's parameters: classical cueing with the roll rate scaled 1.0 (default
    0.07) gives the pilot a different, larger motion response M in the bank task than the defaults."""
    from functools import partial

    from simulator.flight import Flight
    from simulator.sim_node import controls_from_pilot
    from simulator.synthetic_pilot import linearised_motion, sim_motion

    flight = Flight(SimConfig(aircraft="navion", rate_hz=500, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, "stick_roll", 0, flight.dt_s)
    w = np.array([1.0, 2.0, 4.0])
    default = sim_motion("classical", "moog", 0.016)(0, linear)(w)
    assert sim_motion("classical", "moog", 0.016, {})(0, linear)(w) == pytest.approx(default, abs=0)
    scaled = sim_motion("classical", "moog", 0.016, {"angular_rate_scale": [1.0, 0.58, 0.14]})(0, linear)(w)
    assert np.all(np.abs(scaled - default) > 0.3)  # the rotational channel's 1.0 against 0.07 of the rate
    assert np.all(np.abs(scaled) > np.abs(default))


@pytest.mark.parametrize("axis,angle", [("stick_roll", 0), ("stick_pitch", 1)])
def test_on_the_navion_even_one_to_one_motion_is_worth_little(axis: str, angle: int) -> None:
    """What the rule predicts for the Navion's bank and pitch attitudes: K/s-like at crossover, they ask
    little visual lead of the pilot (TL0 0.16 s and 0.25 s, against 0.79 s on 4/s²), and the lead is what
    motion replaces, so one-to-one motion lowers the RMS error the rule predicts against its disturbance
    by 1.9 % and 3.1 % (4/s²: 4.7 %), and moves the crossover by 0.06 and −0.25 rad/s."""
    from functools import partial

    from pilot_models import multimodal
    from pilot_models.vestibular import CANAL_PITCH, CANAL_ROLL
    from simulator.flight import Flight
    from simulator.sim_node import controls_from_pilot
    from simulator.synthetic_pilot import attitude_element, linearised_motion

    flight = Flight(SimConfig(aircraft="navion", rate_hz=500, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, axis, angle, flight.dt_s)
    element = attitude_element(linear, axis)
    canal = multimodal.canals(CANAL_ROLL if angle == 0 else CANAL_PITCH)
    lines = multimodal.TASK_DISTURBANCE.omega_rad_s

    def rms_error(pilot: multimodal.MultimodalPilot, motion: multimodal.MotionResponse) -> float:
        sensitivity = element.frequency_response(lines) / (1 + pilot.open_loop(element, motion, lines))
        return float(np.sqrt(np.sum(np.abs(sensitivity * multimodal.TASK_DISTURBANCE.amplitudes) ** 2) / 2))

    still = multimodal.multimodal_model(element, multimodal.no_motion, 0.002, canal)
    moving = multimodal.multimodal_model(element, multimodal.one_to_one, 0.002, canal)
    assert element.integrators == 1 and still.visual_lead_s < 0.3
    assert moving.motion_gain > 0 and moving.visual_lead_s == 0.0
    gain = 1 - rms_error(moving, multimodal.one_to_one) / rms_error(still, multimodal.no_motion)
    assert 0.01 < gain < 0.04


@pytest.mark.parametrize(("amplitude", "felt"), [(1.0, False), (10.0, False), (30.0, True)])
def test_on_a_tracking_task_the_pilot_feels_motion_through_the_roll_threshold(
    amplitude: float, felt: bool, tmp_path
) -> None:
    """The shipped tracking task's disturbance (pitch-tracking's sum of sines, 0.03 stick RMS) put on the
    Navion's roll stick, flown by a multimodal bank-hold pilot that learns one-to-one motion: the pilot
    designs against that disturbance with the 3°/s roll threshold. At the script's size the motion it
    would feel is 0.6°/s RMS (its pilot without a threshold), under the threshold nearly always: it
    drops it (Km 0, the no-motion pilot). Ten times as strong (6.0°/s RMS) its loop must also stay
    stable with the motion felt whole (a large gust: 1/N of the designed motion feedback), which takes
    enough of its gain that it flies better without (before that check it felt it 62 % of the time and
    used it, Km 0.92). Thirty times as strong it feels it 87 % of the time and uses it (Km
    0.65). A bank-hold script with no disturbance leaves the pilot without a threshold, as before."""
    from functools import partial

    from pilot_models import multimodal
    from simulator.flight import Flight
    from simulator.pilot_script import load_pilot_script
    from simulator.pilot_source import ScriptedPilotSource
    from simulator.sim_node import controls_from_pilot
    from tests.helpers import REPO

    script = (REPO / "simulator" / "data" / "scripts" / "pitch-tracking.toml").read_text(encoding="utf-8")
    script = script.replace('axis = "stick_pitch"', 'axis = "stick_roll"')
    script = script.replace("amplitude = 1.0", f"amplitude = {amplitude}")
    path = tmp_path / "roll-tracking.toml"
    path.write_text(script + '\n[pilot]\nmodel = "multimodal"\ntask = "bank-hold"\nremnant = 0.002\n')
    flight = Flight(SimConfig(aircraft="navion", rate_hz=500, mode="fast"))
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)

    def pilot(script_path) -> multimodal.MultimodalPilot:
        source = ScriptedPilotSource(
            load_pilot_script(str(script_path)), flight.model, flight.trim, controls_for, flight.dt_s, 3,
            motion=lambda angle, linear: multimodal.one_to_one,
        )  # fmt: skip
        return source.synthetic[0].model

    tracking = pilot(path)
    assert tracking.rate_threshold_radps == pytest.approx(np.radians(3.0))
    if felt:
        assert 0.8 < tracking.threshold_gain < 0.95 and tracking.motion_gain > 0.5
    else:
        assert tracking.motion_gain == 0.0 and tracking.threshold_gain == 1.0
    holding = tmp_path / "bank-hold.toml"
    holding.write_text(BANK)
    plain = pilot(holding)
    assert plain.rate_threshold_radps == 0.0 and plain.motion_gain > 0
