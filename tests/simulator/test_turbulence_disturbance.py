"""The run's turbulence as an equivalent disturbance on the pilot's stick
(simulator/turbulence_disturbance.py): it predicts the attitude a pilot's loop leaves in the sim's own
turbulence, and the multimodal pilot designs its perception threshold against it. Real runs on a
loopback bus session, in this process.

Tolerances: a 60 s run's attitude RMS scatters by ±3 % across seeds (seeds 3, 4, 5: the Navion's bank
1.39-1.48°, the C172's pitch 0.69-0.72°), and the prediction linearises the airframe and the
turbulence's axes at the trim, so 20 % on the RMS. The threshold's gain N is the share of the time a
Gaussian felt rate is above the threshold; flown, the share is above the design's (the felt rate
is under-predicted), so the band is one-sided: −0.02 to +0.1.
"""

from __future__ import annotations

import math
import threading
from dataclasses import replace
from functools import partial

import numpy as np
import pytest
from scipy import signal

from cueing.motion_benefit import TASK_WASHOUT
from simulator import bus, messages
from simulator.flight import Flight
from simulator.messages import CueingRequest, TurbulenceRequest
from simulator.sim_node import SimConfig, SimNode, _pilot_source, controls_from_pilot
from simulator.synthetic_pilot import SyntheticPilot, linearised_motion
from simulator.turbulence_disturbance import LINES_RAD_S, equivalent_stick_disturbance
from tests.helpers import fly_and_collect, free_port, wait_until

RUN_IN_S = 5.0
"""Sim time (s) left out of a run's statistics: the pilot's and the filters' start."""


def _pilot(config: SimConfig, index: int = 0) -> SyntheticPilot:
    """The synthetic pilot ``index`` the sim builds for ``config`` (its script, motion, turbulence and
    mean wind)."""
    return _pilot_source(config, Flight(config)).synthetic[index]


def _fly(config: SimConfig) -> dict[str, list]:
    session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
    try:
        return fly_and_collect(session, config, {"state": messages.State, "cueing": messages.CueingState})[1]
    finally:
        session.close()


@pytest.mark.parametrize(("aircraft", "task"), [("navion", "bank-hold"), ("c172", "pitch-hold")])
def test_the_equivalent_disturbance_predicts_the_attitude_a_pilot_leaves_in_turbulence(
    aircraft: str, task: str, tmp_path
) -> None:
    """A crossover-model pilot holding the trim attitude in moderate turbulence (Dryden, 1000 m, 60 s
    after the run-in): the attitude's RMS its loop leaves against the equivalent disturbance, against the
    flown (measured: the Navion's bank 1.34° predicted, 1.45° flown; the C172's pitch 0.75° and 0.72°).
    Without the pilot the same disturbance moves the attitude 5-6 times as much: the pilot's loop is
    what the prediction has to get right. Denser lines change the prediction by under 1 %."""
    script = tmp_path / "hold.toml"
    script.write_text(f'[pilot]\nmodel = "crossover"\ntask = "{task}"\n')
    config = SimConfig(
        aircraft=aircraft, rate_hz=200, mode="fast", duration_s=RUN_IN_S + 60.0, turbulence="moderate",
        pilot=str(script), seed=3, run=f"equivalent-{aircraft}",
    )  # fmt: skip
    pilot = _pilot(config)
    flight = Flight(config)
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, pilot.axis, pilot.angle, flight.dt_s)
    turbulence = flight.turbulence.generator.config

    def predicted(omega: np.ndarray) -> tuple[float, float]:
        lines = equivalent_stick_disturbance(linear, turbulence, flight.trim.state, omega_rad_s=omega)
        element = pilot.element.frequency_response(lines.omega_rad_s)
        loop = pilot.model.frequency_response(lines.omega_rad_s) * element
        closed, bare = (np.abs(element * lines.amplitudes / d) for d in (1 + loop, 1.0))
        return float(np.sqrt(np.sum(closed**2) / 2)), float(np.sqrt(np.sum(bare**2) / 2))

    rms, bare = predicted(LINES_RAD_S)
    denser, _ = predicted(np.geomspace(LINES_RAD_S[0], LINES_RAD_S[-1], 4 * LINES_RAD_S.size))
    assert denser == pytest.approx(rms, rel=0.01)
    assert bare > 4 * rms
    states = [s for s in _fly(config)["state"] if s.t_ns > RUN_IN_S * 1e9]
    flown = np.array([s.euler_rad[pilot.angle] for s in states]) - pilot.trim_angle_rad
    flown_rms = float(np.sqrt(np.mean(flown**2)))
    print(aircraft, task, f"predicted {math.degrees(rms):.2f} deg, flown {math.degrees(flown_rms):.2f} deg")
    assert rms == pytest.approx(flown_rms, rel=0.2)


def test_in_turbulence_the_multimodal_pilot_feels_the_motion_through_its_threshold(tmp_path) -> None:
    """The multimodal pilot holding the Navion's pitch and wings level in moderate turbulence on a
    classical washout made for the task (``cueing.motion_benefit.TASK_WASHOUT``: the roll rate 1:1 above
    0.3 rad/s): its bank loop designs against the turbulence with the 3°/s roll threshold, expects to
    feel the motion 53 % of the time (N 0.525) and uses it (Km 0.34). Flown (60 s after the run-in), the
    platform's roll rate through the pilot's canals is above the threshold 59 % of the time, at 5.30°/s
    RMS against the design's 4.63: the design's felt rate is low by 14 %, as the crossover pilot's
    predicted roll rate is by 5-16 % (its bank 3-11 %; seeds 3-5). Without turbulence the same task has
    no threshold (nothing to size it against)."""
    from pilot_models.multimodal import dead_zone_gain

    script = tmp_path / "hold.toml"
    script.write_text(
        '[pilot]\nmodel = "multimodal"\ntask = "pitch-hold"\nwings_level = true\nremnant = 0.002\n'
    )
    config = SimConfig(
        aircraft="navion", rate_hz=500, mode="fast", duration_s=RUN_IN_S + 60.0, turbulence="moderate",
        pilot=str(script), cueing="classical", cueing_parameters=TASK_WASHOUT, seed=3, run="felt-turbulence",
    )  # fmt: skip
    model = _pilot(config, index=1).model  # the wings-level loop
    assert model.rate_threshold_radps == pytest.approx(math.radians(3.0))
    assert 0.45 < model.threshold_gain < 0.65 and model.motion_gain > 0.2
    cueing = [c for c in _fly(config)["cueing"] if c.t_ns > RUN_IN_S * 1e9]
    t = np.array([c.t_ns for c in cueing]) * 1e-9
    rate = np.array([c.platform_omega_radps[0] for c in cueing])
    felt = signal.lsim(model.canal, rate, t - t[0])[1]
    share_above = float(np.mean(np.abs(felt) > model.perceived_threshold_radps))
    felt_rms = float(np.sqrt(np.mean(felt**2)))
    print(f"N {model.threshold_gain:.3f}, share above {share_above:.3f}, felt {np.degrees(felt_rms):.2f}°/s")
    assert model.threshold_gain - 0.02 < share_above < model.threshold_gain + 0.1
    assert dead_zone_gain(model.perceived_threshold_radps, felt_rms) == pytest.approx(share_above, abs=0.03)
    calm = _pilot(replace(config, turbulence="none"), index=1).model
    assert calm.rate_threshold_radps == 0.0


def test_the_multimodal_pilot_flies_on_with_its_design_for_the_air_the_script_switches_to(tmp_path) -> None:
    """The run starts in calm air and the script switches moderate turbulence on at 2 s: the Navion's
    wings-level multimodal pilot on the task washout has a design for each air (calm: no threshold,
    nothing to size one against, and Km 0; moderate: the one a run started in it designs, Km 0.34 at
    N 0.53), and the turbulence Event says it takes the moderate one up at the switch. Air it has no
    design for (a severity commanded on the bus, not in the script) leaves it in its design until one
    is made, and the note says so."""
    hold = '[pilot]\nmodel = "multimodal"\ntask = "pitch-hold"\nwings_level = true\nremnant = 0.002\n'
    switching, steady = tmp_path / "switching.toml", tmp_path / "steady.toml"
    switching.write_text(hold + '\n[[turbulence]]\nseverity = "moderate"\nat_s = 2.0\n')
    steady.write_text(hold)
    config = SimConfig(
        aircraft="navion", rate_hz=200, mode="fast", duration_s=6.0, pilot=str(switching),
        cueing="classical", cueing_parameters=TASK_WASHOUT, seed=3, run="switched-turbulence",
    )  # fmt: skip
    flight = Flight(config)
    moderate = flight.turbulence.config_for("moderate", "dryden")
    pilot = _pilot(config, index=1)  # the wings-level loop
    assert set(pilot.designs) == {None, moderate} and pilot.model is pilot.designs[None]
    assert pilot.designs[None].rate_threshold_radps == 0.0
    started_in_it = _pilot(replace(config, turbulence="moderate", pilot=str(steady)), index=1).model
    for field in ("motion_gain", "threshold_gain", "rate_threshold_radps"):
        assert getattr(pilot.designs[moderate], field) == getattr(started_in_it, field)
    assert pilot.designs[moderate].motion_gain > 0.2

    session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
    try:
        _, got = fly_and_collect(session, config, {"state": messages.State, "events": messages.Event})
    finally:
        session.close()
    (switched,) = [e for e in got["events"] if e.kind == "turbulence"]
    assert switched.t_ns == round(2.0 * 1e9)
    design = pilot.designs[moderate]
    assert f"the bank-hold pilot flies its design for it (Km {design.motion_gain:.3g}" in switched.text

    severe = flight.turbulence.config_for("severe", "dryden")
    assert pilot.fly_in(moderate).startswith("the bank-hold pilot flies its design")
    assert pilot.fly_in(moderate) == ""  # already in it
    assert pilot.fly_in(severe) == "the bank-hold pilot keeps its design until one for this air is made"
    assert pilot.model is design


def test_in_a_headwind_the_turbulence_rolls_the_aircraft_as_in_a_tailwind(tmp_path) -> None:
    """Near the ground the turbulence's axes follow the mean wind, but the air the aircraft flies through
    is the same whichever way the wind blows: the C172 holding its wings level (crossover pilot, light
    turbulence, 94 m, 33.4 m/s, 60 s after the run-in) rolls at 1.70°/s RMS in a 10 kt headwind and
    1.72 in the tailwind (bank 0.54° both; before the yaw gust turned with the lateral gust, 2.30°/s and
    0.67° in the headwind). Tolerance 10 %: the same seed's gusts, mirrored. The equivalent disturbance
    predicts the same in either wind as in calm air (axes turned by 180°: the same spectra)."""
    script = tmp_path / "level.toml"
    script.write_text('[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\nwings_level = true\n')
    config = SimConfig(
        aircraft="c172", rate_hz=200, mode="fast", duration_s=RUN_IN_S + 60.0, turbulence="light",
        pilot=str(script), seed=3, altitude_m=94.0, tas_mps=33.4, run="headwind",
    )  # fmt: skip
    roll_rms = {}
    for name, wind in (("head", (-5.14, 0.0, 0.0)), ("tail", (5.14, 0.0, 0.0))):
        states = [s for s in _fly(replace(config, wind_ned_mps=wind))["state"] if s.t_ns > RUN_IN_S * 1e9]
        roll_rms[name] = float(np.sqrt(np.mean([s.omega_body_radps[0] ** 2 for s in states])))
    print({k: math.degrees(v) for k, v in roll_rms.items()})
    assert roll_rms["head"] == pytest.approx(roll_rms["tail"], rel=0.1)
    pilot, flight = _pilot(config, index=1), Flight(config)
    controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
    linear = linearised_motion(flight.model, flight.trim, controls_for, pilot.axis, pilot.angle, flight.dt_s)
    turbulence = flight.turbulence.config
    calm, head, tail = (
        equivalent_stick_disturbance(linear, turbulence, flight.trim.state, wind).amplitudes
        for wind in ((0.0, 0.0, 0.0), (-5.14, 0.0, 0.0), (5.14, 0.0, 0.0))
    )
    np.testing.assert_allclose(head, calm, rtol=1e-9)
    np.testing.assert_allclose(tail, calm, rtol=1e-9)


def test_near_the_ground_the_multimodal_pilot_designs_against_the_turbulence_in_the_winds_axes(
    tmp_path,
) -> None:
    """At 150 m the turbulence's u and v lie along and across the mean wind: in an 8 m/s crosswind the
    Navion's lateral gust is the u component, and the wings-level multimodal pilot (moderate, task
    washout) sizes its threshold against that (N 0.442) rather than against the calm air's axes (0.457).
    The design sees the wind at the trim as the sim flies it (``sim_node._pilot_source``)."""
    script = tmp_path / "level.toml"
    script.write_text(
        '[pilot]\nmodel = "multimodal"\ntask = "pitch-hold"\nwings_level = true\nremnant = 0.002\n'
    )
    config = SimConfig(
        aircraft="navion", rate_hz=200, mode="fast", duration_s=6.0, turbulence="moderate", pilot=str(script),
        cueing="classical", cueing_parameters=TASK_WASHOUT, seed=3, altitude_m=150.0, run="crosswind",
    )  # fmt: skip
    calm, crosswind = (
        _pilot(replace(config, wind_ned_mps=wind), index=1).model
        for wind in ((0.0, 0.0, 0.0), (0.0, -8.0, 0.0))
    )
    assert calm.threshold_gain - crosswind.threshold_gain > 0.01
    assert crosswind.motion_gain > 0.2


def _wings_level_multimodal(tmp_path, **changes) -> SimConfig:
    """The Navion's wings-level multimodal pitch hold on the task washout, started in calm air."""
    script = tmp_path / "level.toml"
    script.write_text(
        '[pilot]\nmodel = "multimodal"\ntask = "pitch-hold"\nwings_level = true\nremnant = 0.002\n'
    )
    config = SimConfig(
        aircraft="navion", rate_hz=200, mode="fast", duration_s=6.0, pilot=str(script), cueing="classical",
        cueing_parameters=TASK_WASHOUT, seed=3, run="commanded-air",
    )  # fmt: skip
    return replace(config, **changes)


def test_air_commanded_on_the_bus_gets_its_design_at_once_or_in_the_background(tmp_path) -> None:
    """Severe turbulence, which the script does not name (commanded on the bus): each multimodal pilot
    gets the design a run started in it makes, at once where the loop waits for it (a fast run), or
    made in a child process while the pilot flies on in its calm-air design (real time), then flown."""
    config = _wings_level_multimodal(tmp_path)
    severe = Flight(config).turbulence.config_for("severe", "dryden")
    started_in_it = [_pilot(replace(config, turbulence="severe"), index) for index in (0, 1)]
    at_once = _pilot_source(config, Flight(config))
    assert at_once.fly_in(severe).count("pilot flies its design for it (") == 2
    in_background = _pilot_source(config, Flight(config))
    calm = [pilot.model for pilot in in_background.synthetic]
    waiting = "pilot keeps its design until one for this air is made"
    assert (
        in_background.fly_in(severe, background=True) == f"the pitch-hold {waiting}; the bank-hold {waiting}"
    )
    assert all(p.model is model for p, model in zip(in_background.synthetic, calm, strict=True))
    made = _made_in_background(in_background)
    print(made)
    assert made.startswith("designs for severe turbulence (dryden) made in ")
    assert made.count("pilot flies its design for it (") == 2
    for pilot, now, then in zip(started_in_it, at_once.synthetic, in_background.synthetic, strict=True):
        for field in ("motion_gain", "threshold_gain", "rate_threshold_radps", "visual_lead_s"):
            assert getattr(now.model, field) == getattr(pilot.model, field) == getattr(then.model, field)
    assert started_in_it[1].model.motion_gain > 0.2  # the design uses the motion: there is a change


def test_a_live_cueing_switch_has_the_multimodal_pilot_relearn_the_motion(tmp_path) -> None:
    """The task washout switched live to the neutral one (the platform stays still) in moderate
    turbulence: each multimodal pilot relearns the motion and is designed again, at once or in the
    background, into the design a run on the neutral washout makes (the wings-level pilot: Km 0.33 on
    the task washout, the motion not used on the still platform); its designs for other air, made for
    the motion before, are dropped."""
    config = _wings_level_multimodal(tmp_path, turbulence="moderate")
    moderate = Flight(config).turbulence.config
    on_still_platform = [_pilot(replace(config, cueing="neutral", cueing_parameters={}), i) for i in (0, 1)]
    assert on_still_platform[1].model.motion_gain == 0.0
    neutral = ("neutral", config.platform, 1 / config.cueing_rate_hz, {})
    for background in (False, True):
        source = _pilot_source(config, Flight(config))
        assert source.synthetic[1].model.motion_gain > 0.2
        note = source.feel(neutral, moderate, background)
        if background:
            assert note.startswith("relearning the motion for the pitch-hold and bank-hold pilots (until")
            note = _made_in_background(source)
            assert note.startswith(
                "the motion relearnt and designs for moderate turbulence (dryden) made in "
            )
        print(note)
        for pilot, still in zip(source.synthetic, on_still_platform, strict=True):
            assert set(pilot.designs) == {moderate}
            for field in ("motion_gain", "threshold_gain", "rate_threshold_radps", "visual_lead_s"):
                assert getattr(pilot.model, field) == getattr(still.model, field)


def test_a_design_that_fails_leaves_the_pilot_flying_the_design_before(tmp_path) -> None:
    """A live switch to a washout the pilot cannot learn (an algorithm that does not exist): made here
    or in a child process, the failure is named and each pilot flies on in the design it had."""
    config = _wings_level_multimodal(tmp_path, turbulence="moderate")
    unknown = ("no-such-washout", config.platform, 1 / config.cueing_rate_hz, {})
    for background in (False, True):
        source = _pilot_source(config, Flight(config))
        before = [pilot.model for pilot in source.synthetic]
        note = source.feel(unknown, Flight(config).turbulence.config, background)
        if background:
            note = _made_in_background(source)
        print(note)
        assert note.startswith("the motion relearnt and designs for moderate turbulence (dryden) failed (")
        assert "ValueError: unknown cueing algorithm 'no-such-washout'" in note
        assert note.endswith("the pitch-hold and bank-hold pilots flown in the design before")
        assert all(pilot.model is model for pilot, model in zip(source.synthetic, before, strict=True))
        assert source._relearn is None  # not tried again at the next change of air


def test_in_real_time_the_loop_flies_on_while_the_pilot_is_designed_for_commanded_air_or_cueing(
    tmp_path, session
) -> None:
    """A real-time run: severe turbulence commanded on the bus about 1 s in, then the cueing switched to
    the neutral washout. The turbulence Event says each pilot keeps its design until one is made, the
    loop flies on, and a pilot_design Event some seconds later (a fresh interpreter's imports and the two
    loops' designs, on the other core) says each flies its design for the air; after the cueing switch
    it relearns the motion the same way. The end of the run does not wait for a design."""
    config = replace(_wings_level_multimodal(tmp_path), mode="realtime", duration_s=None, run="rt-air")
    events: list[messages.Event] = []
    subscriber = session.declare_subscriber(
        bus.key(config.run, "events"),
        lambda sample: events.append(messages.decode(sample.payload.to_bytes(), messages.Event)),
    )
    node = SimNode(config, session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()
    try:
        assert wait_until(lambda: node.control.tick > 200, timeout_s=30)
        assert bus.send_command(session, config.run, "turbulence", TurbulenceRequest("severe")).ok
        assert wait_until(lambda: _designs(events), timeout_s=60)
        assert bus.send_command(session, config.run, "cueing", CueingRequest("neutral")).ok
        assert wait_until(lambda: len(_designs(events)) == 3, timeout_s=60)
    finally:
        stop.set()
        thread.join(10)
        node.close()
        subscriber.undeclare()
    (switched,) = [e for e in events if e.kind == "turbulence"]
    (cueing,) = [e for e in events if e.kind == "cueing_switched"]
    made, relearning, relearnt = _designs(events)
    print(
        *(
            f"{e.t_ns * 1e-9:.3f} s {e.kind}: {e.text}"
            for e in (switched, made, cueing, relearning, relearnt)
        ),
        sep="\n",
    )
    assert "the bank-hold pilot keeps its design until one for this air is made" in switched.text
    assert made.t_ns - switched.t_ns > 0.5e9  # flown on meanwhile, not waited for
    assert made.text.startswith("designs for severe turbulence (dryden) made in ")
    assert made.text.count("pilot flies its design for it (") == 2
    assert relearning.t_ns == cueing.t_ns and relearning.text.startswith(
        "relearning the motion for the pitch-hold"
    )
    assert relearnt.text.startswith("the motion relearnt and designs for severe turbulence (dryden) made in ")
    assert "the bank-hold pilot flies its design for it (the motion not used)" in relearnt.text
    severe = node.turbulence.config
    assert all(pilot.model is pilot.designs[severe] for pilot in node.pilot_source.synthetic)


def _designs(events: list[messages.Event]) -> list[messages.Event]:
    """The run's pilot_design Events."""
    return [e for e in events if e.kind == "pilot_design"]


def _made_in_background(source) -> str:
    """What ``source``'s background job made (its note), once it has finished (60 s at most)."""
    notes: list[str] = []
    assert wait_until(lambda: notes.append(source.designs_made()) or source._job is None, timeout_s=60)
    return "".join(notes)
