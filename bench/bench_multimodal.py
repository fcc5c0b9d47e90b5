"""Benchmark: motion cueing judged by the multimodal pilot, and what the pilot's step costs.

Run from the repo root: ``.venv/bin/python bench/bench_multimodal.py [--algorithms classical,optimal]
[--steps 20000]``.

1. The three-way task of :mod:`cueing.motion_benefit` (4/s², disturbance forcing seed 1 over 81.92 s at
   100 Hz, remnant 0.2°, Moog preset, cueing at 50 Hz) for the roll and the pitch axis: no motion,
   one-to-one, each washout and a classical washout made for the task
   (``motion_benefit.TASK_WASHOUT``); identified disturbance crossover beside the rule's; the motion
   felt through the rotation perception threshold and without it.
2. How the rule's one-to-one crossover rise depends on the delays τv and τm (the recalled rise with
   motion is 0.5–1 rad/s, Zaal et al. 2011; Pool 2012).
3. The classical washout's pitch cue on 4/s²: the rule's crossover with the motion as learnt (its
   high-pass leads the attitude rate by ≈ 46° at crossover) and with its size alone (no lead), and the
   cue's fidelity (the rule adapts to the size and checks the margins with both, so the lead is not
   exploited).
4. In the sim: the multimodal pilot holds a 20° bank and a 5° pitch step on the Navion and the C172
   (pilot script, 500 Hz, fast, 15 s) feeling the sim's own cueing output, without a platform and with
   the classical washout: the attitude error, its RMS and the attitude rate's RMS over 8-15 s, and the
   platform's RMS rate about the task's axis.
5. What motion could do for the library aircraft's bank and pitch attitudes: the rule's crossover with
   no motion and with one-to-one motion, and the visual lead the crossover law asks without motion.
6. In moderate turbulence (Dryden, 150 s, seeds 3-5): the Navion's wings held level (a pitch-hold
   script with ``wings_level``) by the multimodal pilot on the task washout (it designs its threshold
   against the turbulence), by the multimodal pilot without a platform, and by the crossover pilot;
   and the first with the pitch left free (a bank-hold script: the airspeed wanders by ±20 %) and with
   the altitude held instead (a bank-hold script with ``hold_altitude``), at the trim throttle (the gain
   adapted to the speed, and at the trim's: ``adapt_to_speed = false``) and with the autothrottle holding
   the trim's airspeed: the roll rate's RMS and largest value, the bank's RMS and the altitude's range
   over 10-150 s.
7. In real time: overruns of the multimodal pilot's run while it is designed again in a child process
   for turbulence commanded on the bus and relearns the motion after a live cueing switch, beside the
   crossover pilot's run with the same commands (nothing to design) and the run with no command, and
   how long after each command the new design was flown.
8. Wall time per step of the multimodal pilot beside its visual path alone (a LinearPilot).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cueing import motion_benefit
from cueing.platform import moog_6dof2000e
from cueing.washout import make_algorithm
from pilot_models import elements, identification, multimodal, synthetic

DT = 0.01


def judged(algorithms: tuple[str, ...]) -> None:
    for axis, thresholds in itertools.product(motion_benefit.AXES, (True, False)):
        start = time.perf_counter()
        task_washout = {"hp 0.3 1:1": make_algorithm("classical", motion_benefit.TASK_WASHOUT)}
        results = motion_benefit.judge(algorithms, axis=axis, algorithms=task_washout, thresholds=thresholds)
        felt = "through the perception threshold" if thresholds else "without thresholds"
        print(f"\n{axis} disturbance task on 4/s², motion felt {felt} ({time.perf_counter() - start:.1f} s)")
        print(motion_benefit.table(results))


def delay_sensitivity() -> None:
    element = elements.double_integrator(motion_benefit.DEFAULT_ELEMENT_GAIN, DT)
    w = np.logspace(-1, 1.5, 800)

    def crossover(motion: multimodal.MotionResponse, tv: float, tm: float) -> float:
        pilot = multimodal.multimodal_model(element, motion, visual_delay_s=tv, motion_delay_s=tm)
        loop = identification.FrequencyResponse(w, pilot.open_loop(element, motion, w))
        return identification.crossover(loop).omega_c_rad_s

    print("\nrule's crossover on 4/s², rad/s: no motion → one-to-one")
    print(f"{'τv s':>5s} {'τm s':>5s} {'none':>6s} {'1:1':>6s} {'rise':>6s}")
    for tv, tm in ((0.25, 0.15), (0.25, 0.10), (0.28, 0.12), (0.30, 0.15), (0.30, 0.10), (0.20, 0.15)):
        still, moving = crossover(multimodal.no_motion, tv, tm), crossover(multimodal.one_to_one, tv, tm)
        print(f"{tv:5.2f} {tm:5.2f} {still:6.2f} {moving:6.2f} {moving - still:+6.2f}")


def lead_artefact() -> None:
    """The classical washout's pitch cue designed on as learnt (M) and on its size alone (|M|)."""
    element = elements.double_integrator(motion_benefit.DEFAULT_ELEMENT_GAIN, DT)
    index, canal = motion_benefit.AXES["pitch"]
    learnt = motion_benefit.learnt_motion(make_algorithm("classical"), moog_6dof2000e(), index, 0.02)
    w = np.logspace(-1, 1.5, 800)
    wc = np.array([synthetic.CROSSOVER_RULES[2][0]])  # the crossover law's on K/s²
    print("\nrule's crossover on 4/s², pitch, classical washout: its phase lead counted or not")
    for name, motion in (
        ("one-to-one", multimodal.one_to_one),
        ("M (as learnt)", learnt),
        ("|M| (no lead)", lambda omega: np.abs(learnt(omega)).astype(complex)),
    ):
        pilot = multimodal.multimodal_model(element, motion, canal=canal)
        loop = identification.crossover(
            identification.FrequencyResponse(w, pilot.open_loop(element, motion, w))
        )
        print(
            f"{name:14s} ωc {loop.omega_c_rad_s:5.2f} rad/s, PM {loop.phase_margin_deg:5.1f}°, "
            f"Km {pilot.motion_gain:.3f}, fidelity {multimodal.motion_fidelity(complex(motion(wc)[0])):.2f}"
        )


def in_the_loop() -> None:
    import tempfile

    from simulator import bus, messages
    from simulator.sim_node import SimConfig
    from tests.helpers import fly_and_collect, free_port

    tasks = {"bank-hold": (0, 20.0), "pitch-hold": (1, 5.0)}
    print("\nin the sim: multimodal attitude hold from 2 s (bank 20°, pitch 5°; figures over 8-15 s)")
    print(
        f"{'aircraft':8s} {'task':10s} {'cueing':10s} {'err':>6s} {'rms err':>8s} {'rate rms':>8s} "
        f"{'platform':>9s}"
    )
    print(f"{'':8s} {'':10s} {'':10s} {'deg':>6s} {'deg':>8s} {'deg/s':>8s} {'deg/s rms':>9s}")
    with tempfile.TemporaryDirectory() as folder:
        session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
        try:
            for aircraft in ("navion", "c172"):
                for task, (axis, target) in tasks.items():
                    path = Path(folder) / f"{task}.toml"
                    path.write_text(
                        f'[pilot]\nmodel = "multimodal"\ntask = "{task}"\ntarget_deg = {target}\n'
                        "at_s = 2.0\nremnant = 0.002\n"
                    )
                    for cueing in ("none", "classical"):
                        config = SimConfig(
                            aircraft=aircraft, rate_hz=500, mode="fast", duration_s=15.0,
                            run=f"bench-mm-{cueing}", pilot=str(path), cueing=cueing, seed=3,
                        )  # fmt: skip
                        types = {"state": messages.State, "cueing": messages.CueingState}
                        got = fly_and_collect(session, config, types)[1]
                        states = got["state"]
                        t = np.array([s.t_ns for s in states]) * 1e-9
                        angle = np.degrees([s.euler_rad[axis] for s in states])
                        error = angle[t > 8.0] - angle[0] - target
                        rate = np.degrees([s.omega_body_radps[axis] for s in states])[t > 8.0]
                        felt = [
                            np.degrees(c.platform_omega_radps[axis]) for c in got["cueing"] if c.t_ns > 8e9
                        ]
                        felt_rms = float(np.sqrt(np.mean(np.square(felt)))) if felt else 0.0
                        print(
                            f"{aircraft:8s} {task:10s} {cueing:10s} {np.mean(error):6.2f} "
                            f"{np.sqrt(np.mean(error**2)):8.2f} {np.sqrt(np.mean(rate**2)):8.2f} "
                            f"{felt_rms:9.2f}"
                        )
        finally:
            session.close()


def library_aircraft() -> None:
    from functools import partial

    from pilot_models.vestibular import CANAL_PITCH, CANAL_ROLL
    from simulator.flight import Flight
    from simulator.sim_node import SimConfig, controls_from_pilot
    from simulator.synthetic_pilot import attitude_element, linearised_motion

    w = np.logspace(-1, 1.5, 800)
    print("\nthe rule on the library aircraft's attitudes (trim, 500 Hz): crossover rad/s, no motion → 1:1")
    print(
        f"{'aircraft':8s} {'axis':11s} {'1/s^n':>5s} {'τv s':>6s} {'TL0 s':>6s} {'none':>6s} {'1:1':>6s} "
        f"{'rise':>6s}"
    )
    for aircraft in ("navion", "c172", "f16"):
        flight = Flight(SimConfig(aircraft=aircraft, rate_hz=500, mode="fast"))
        controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
        for axis, angle, canal in (("stick_roll", 0, CANAL_ROLL), ("stick_pitch", 1, CANAL_PITCH)):
            linear = linearised_motion(flight.model, flight.trim, controls_for, axis, angle, flight.dt_s)
            element, delay_s = multimodal.multimodal_class_and_delay(
                attitude_element(linear, axis), multimodal.canals(canal)
            )
            crossover, lead = [], 0.0
            for motion in (multimodal.no_motion, multimodal.one_to_one):
                pilot = multimodal.multimodal_model(element, motion, 0.002, multimodal.canals(canal), delay_s)
                loop = identification.FrequencyResponse(w, pilot.open_loop(element, motion, w))
                crossover.append(identification.crossover(loop).omega_c_rad_s)
                lead = lead or pilot.visual_lead_s
            print(
                f"{aircraft:8s} {axis:11s} {element.integrators:5d} {delay_s:6.3f} {lead:6.3f} "
                f"{crossover[0]:6.2f} {crossover[1]:6.2f} {crossover[1] - crossover[0]:+6.2f}"
            )


def in_turbulence() -> None:
    import tempfile

    from simulator import bus, messages
    from simulator.sim_node import SimConfig
    from tests.helpers import fly_and_collect, free_port

    print("\nwings level on the Navion in moderate turbulence (150 s, 500 Hz; over 10-150 s)")
    heads = f"{'p RMS °/s':>9s} {'max |p|':>8s} {'bank RMS °':>10s} {'h range m':>9s}"
    print(f"{'pilot':40s} {'seed':>4s} {heads}")
    level = 'task = "pitch-hold"\nwings_level = true'
    bank_level = 'task = "bank-hold"\nhold_altitude = true'
    autothrottle = '\n[[autopilot]]\nengage = ["cas_hold"]'  # the trim's airspeed held by the throttle
    fixed_gains = "\nadapt_to_speed = false"  # the pilot's gains the trim's at every speed
    switched = '\n[[turbulence]]\nseverity = "moderate"\nat_s = 5.0'  # the run starts in calm air
    pilots = (
        ("multimodal, task washout", "multimodal", "classical", level),
        ("multimodal, task washout, calm to 5 s", "multimodal", "classical", level + switched),
        ("multimodal, no platform", "multimodal", "none", level),
        ("crossover", "crossover", "none", level),
        ("multimodal, task washout, pitch free", "multimodal", "classical", 'task = "bank-hold"'),
        ("multimodal, task washout, altitude held", "multimodal", "classical", bank_level),
        ("  ... and the autothrottle on", "multimodal", "classical", bank_level + autothrottle),
        ("  ... no autothrottle, the trim's gains", "multimodal", "classical", bank_level + fixed_gains),
    )
    session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
    try:
        with tempfile.TemporaryDirectory() as folder:
            for (label, model, cueing, task), seed in itertools.product(pilots, (3, 4, 5)):
                path = Path(folder) / f"{model}.toml"
                path.write_text(f'[pilot]\nmodel = "{model}"\nremnant = 0.002\n{task}\n')
                config = SimConfig(
                    aircraft="navion", rate_hz=500, mode="fast", duration_s=150.0,
                    turbulence="none" if switched in task else "moderate",
                    run=f"bench-mm-turbulence-{model}-{cueing}", pilot=str(path), cueing=cueing, seed=seed,
                    cueing_parameters=motion_benefit.TASK_WASHOUT if cueing == "classical" else {},
                )  # fmt: skip
                states = [s for s in fly_and_collect(session, config, {"state": messages.State})[1]["state"]]
                late = [s for s in states if s.t_ns > 10e9]
                p = np.degrees([s.omega_body_radps[0] for s in late])
                bank = np.degrees([s.euler_rad[0] for s in late])
                h = [s.h_msl_m for s in late]
                print(
                    f"{label:40s} {seed:4d} {np.sqrt(np.mean(p**2)):9.2f} {np.max(np.abs(p)):8.1f} "
                    f"{np.sqrt(np.mean(bank**2)):10.2f} {max(h) - min(h):9.0f}"
                )
    finally:
        session.close()


def redesigns_in_real_time(repeats: int = 2) -> None:
    import tempfile
    import threading

    from simulator import bus, messages
    from simulator.sim_node import SimConfig, SimNode
    from tests.helpers import free_port

    print(
        "\nreal time, 500 Hz, 14 s, Navion wings level on the task washout: severe turbulence commanded"
        "\nat 4 s, the cueing switched to neutral at 8 s; the multimodal pilot designs in a child process,"
        "\nthe crossover pilot has nothing to design (the commands' own cost); the run with no command"
    )
    print(f"{'run':34s} {'overruns':>8s} {'slips':>5s}  pilot_design Events (s after the command)")
    runs = (("multimodal, commands", "multimodal", True), ("crossover, commands", "crossover", True))
    runs += (("multimodal, no command", "multimodal", False),)
    with tempfile.TemporaryDirectory() as folder:
        for (label, model, commands), _ in itertools.product(runs, range(repeats)):
            path = Path(folder) / f"{model}.toml"
            path.write_text(
                f'[pilot]\nmodel = "{model}"\nremnant = 0.002\ntask = "pitch-hold"\nwings_level = true\n'
            )
            session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
            config = SimConfig(
                aircraft="navion", rate_hz=500, mode="realtime", duration_s=14.0, pilot=str(path),
                cueing="classical", cueing_parameters=motion_benefit.TASK_WASHOUT, seed=3,
                run="bench-redesign",
            )  # fmt: skip
            events: list[messages.Event] = []
            subscriber = session.declare_subscriber(
                bus.key(config.run, "events"),
                lambda sample, got=events: got.append(
                    messages.decode(sample.payload.to_bytes(), messages.Event)
                ),
            )
            node = SimNode(config, session)
            summary = []
            thread = threading.Thread(target=lambda n=node, out=summary: out.append(n.run(threading.Event())))
            thread.start()
            sent = []
            for at_tick, name, request in (
                (2000, "turbulence", messages.TurbulenceRequest("severe")),
                (4000, "cueing", messages.CueingRequest("neutral")),
            ):
                while commands and node.control.tick < at_tick:
                    time.sleep(0.005)
                if commands:
                    bus.send_command(session, config.run, name, request)
                    sent.append(node.control.tick * 0.002)
            thread.join()
            node.close()
            subscriber.undeclare()
            session.close()
            made = [e.t_ns * 1e-9 for e in events if e.kind == "pilot_design" and " made in " in e.text]
            after = ", ".join(f"{t - max(c for c in sent if c <= t):.1f}" for t in made)
            print(f"{label:34s} {summary[0].overruns:8d} {summary[0].slips:5d}  {after or '-'}")


def step_costs(steps: int) -> None:
    element = elements.double_integrator(motion_benefit.DEFAULT_ELEMENT_GAIN, DT)
    pilot = multimodal.multimodal_model(element, multimodal.one_to_one, np.radians(0.2))
    errors = np.random.default_rng(0).normal(0.0, 0.05, steps)
    state = pilot.visual.initial_state(DT, 0)
    start = time.perf_counter()
    for e in errors:
        pilot.visual.step(state, e, DT)
    visual_us = (time.perf_counter() - start) / steps * 1e6
    state = pilot.initial_state(DT, 0)
    start = time.perf_counter()
    for e in errors:
        pilot.step(state, e, 0.1 * e, DT)
    both_us = (time.perf_counter() - start) / steps * 1e6
    print(f"\nstep: visual path {visual_us:.1f} µs, multimodal {both_us:.1f} µs ({both_us / visual_us:.2f}×)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--algorithms", default="classical,optimal", help="washouts (default classical,optimal)"
    )
    parser.add_argument("--steps", type=int, default=20000, help="steps of the step-cost runs")
    args = parser.parse_args()
    judged(tuple(a.strip() for a in args.algorithms.split(",") if a.strip()))
    delay_sensitivity()
    lead_artefact()
    in_the_loop()
    library_aircraft()
    in_turbulence()
    redesigns_in_real_time()
    step_costs(args.steps)


if __name__ == "__main__":
    main()
