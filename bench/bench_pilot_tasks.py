"""Benchmark: every synthetic pilot model on every attitude task of every library aircraft, in calm air
and in moderate turbulence: the attitude loop's margins and how the run flies.

Run from the repo root: ``.venv/bin/python bench/bench_pilot_tasks.py [--aircraft navion,c172,f16]
[--models crossover,precision,structural,ocm,multimodal] [--tasks pitch-hold,...] [--air none,moderate]``.

1. The attitude loop each model closes (``simulator.synthetic_pilot``: the element linearised at the
   run's trim, the model adjusted to it): crossover frequency, phase margin and least gain margin of
   Yp·Yc (``simulator.synthetic_pilot.attitude_open_loop``: continuous, delays exact; the multimodal
   pilot without motion; the OCM's describing function at its sample time).
2. Each task flown for 40 s of sim time at 500 Hz (fast), the step at 2 s (pitch 5°, bank 20°, altitude
   30 m, heading 30°), seed 4, remnant 0.002 (the OCM: its own noise): the last time the task's error is
   outside its band (pitch and bank 1°, heading 2°, altitude 3 m), the mean and RMS error over 20-40 s,
   and the roll and pitch rates' RMS over 20-40 s (a ringing or chasing loop shows there first).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pilot_models import identification, synthetic
from simulator import bus, messages
from simulator.flight import Flight
from simulator.pilot_script import PILOT_MODELS, PilotTask
from simulator.sim_node import SimConfig, controls_from_pilot
from simulator.synthetic_pilot import LOOP_GRID_RAD_S, SyntheticPilot, attitude_open_loop
from tests.helpers import fly_and_collect, free_port

TASKS = {"pitch-hold": 5.0, "bank-hold": 20.0, "altitude-hold": 30.0, "heading-hold": 30.0}
"""The step each task flies (deg; m for altitude-hold)."""
BANDS = {"pitch-hold": 1.0, "bank-hold": 1.0, "altitude-hold": 3.0, "heading-hold": 2.0}
"""The band (deg; m) the task's error settles into."""
STEP_AT_S = 2.0
DURATION_S = 40.0
LATE_S = 20.0


def script(model: str, task: str) -> str:
    target = f"target_m = {TASKS[task]}" if task == "altitude-hold" else f"target_deg = {TASKS[task]}"
    remnant = "noise = true" if model == "ocm" else "remnant = 0.002"
    return f'[pilot]\nmodel = "{model}"\ntask = "{task}"\n{target}\nat_s = {STEP_AT_S}\n{remnant}\n'


def loop_figures(pilot: SyntheticPilot) -> str:
    """ωc, phase margin and least gain margin of the attitude loop ``pilot`` closes (without motion)."""
    loop = attitude_open_loop(pilot.model, pilot.element)
    gain_margin = synthetic.gain_margin_db(loop)
    try:
        figures = identification.crossover(identification.FrequencyResponse(LOOP_GRID_RAD_S, loop))
    except ValueError:
        return f"{'-':>5s} {'-':>5s} {gain_margin:5.1f}"
    return f"{figures.omega_c_rad_s:5.2f} {figures.phase_margin_deg:5.0f} {gain_margin:5.1f}"


def task_error(task: str, states: list[messages.State]) -> np.ndarray:
    """The task's error after the step (deg; m for altitude-hold) at each State."""
    first = states[0]
    if task == "altitude-hold":
        return np.array([s.h_msl_m for s in states]) - first.h_msl_m - TASKS[task]
    axis = {"pitch-hold": 1, "bank-hold": 0, "heading-hold": 2}[task]
    angle = np.degrees(np.unwrap([s.euler_rad[axis] for s in states]))
    start = 0.0 if task == "bank-hold" else angle[0]
    return angle - start - TASKS[task]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--aircraft", default="navion,c172,f16", help="aircraft (default all three)")
    parser.add_argument("--models", default=",".join(PILOT_MODELS), help="pilot models (default all)")
    parser.add_argument("--tasks", default=",".join(TASKS), help="tasks (default all four)")
    parser.add_argument("--air", default="none,moderate", help="turbulence levels (default none,moderate)")
    args = parser.parse_args()
    aircraft, models, tasks, airs = (a.split(",") for a in (args.aircraft, args.models, args.tasks, args.air))
    print(
        f"{'aircraft':8s} {'task':13s} {'model':10s} {'air':8s} {'ωc':>5s} {'PM':>5s} {'GM':>5s} "
        f"{'settle':>6s} {'mean':>6s} {'rms':>6s} {'p rms':>6s} {'q rms':>6s} {'wall':>5s}"
    )
    print(
        f"{'':8s} {'':13s} {'':10s} {'':8s} {'rad/s':>5s} {'deg':>5s} {'dB':>5s} {'s':>6s} "
        f"{'':>6s} {'':>6s} {'deg/s':>6s} {'deg/s':>6s} {'s':>5s}"
    )
    with tempfile.TemporaryDirectory() as folder:
        session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
        try:
            for name in aircraft:
                flight = Flight(SimConfig(aircraft=name, rate_hz=500, mode="fast"))
                controls_for = partial(controls_from_pilot, flight.model, flight.trim.controls)
                for task in tasks:
                    for model in models:
                        path = Path(folder) / f"{name}-{task}-{model}.toml"
                        path.write_text(script(model, task))
                        task_spec = PilotTask(model=model, task=task, target=0.0)
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            pilot = SyntheticPilot(
                                task_spec, flight.model, flight.trim, controls_for, flight.dt_s, 4
                            )
                        linear = loop_figures(pilot)
                        for air in airs:
                            config = SimConfig(
                                aircraft=name, rate_hz=500, mode="fast", duration_s=DURATION_S,
                                run="bench-tasks", pilot=str(path), turbulence=air, seed=4,
                            )  # fmt: skip
                            start = time.perf_counter()
                            states = fly_and_collect(session, config, {"state": messages.State})[1]["state"]
                            wall = time.perf_counter() - start
                            t = np.array([s.t_ns for s in states]) * 1e-9
                            error = task_error(task, states)
                            outside = np.flatnonzero(np.abs(error) > BANDS[task])
                            settle = t[outside[-1]] - STEP_AT_S if len(outside) else 0.0
                            late = t > LATE_S
                            rates = np.degrees([s.omega_body_radps for s in states])[late]
                            p_rms, q_rms = np.sqrt(np.mean(rates[:, :2] ** 2, axis=0))
                            print(
                                f"{name:8s} {task:13s} {model:10s} {air:8s} {linear} {settle:6.1f} "
                                f"{np.mean(error[late]):6.2f} {np.sqrt(np.mean(error[late] ** 2)):6.2f} "
                                f"{p_rms:6.2f} {q_rms:6.2f} {wall:5.1f}",
                                flush=True,
                            )
        finally:
            session.close()


if __name__ == "__main__":
    main()
