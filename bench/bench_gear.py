"""Benchmark: the airframe step on its landing gear (tyres with static friction, simulator.gear).

Run from the repo root: ``.venv/bin/python bench/bench_gear.py [--steps 2000] [--repeats 3]``. Prints,
for the C172 and the F-16 at rest on the runway, braked (every wheel in contact, the tyres sticking),
and rolling at 20 m/s (the tyres sliding along, sticking across), the median µs per
``airframe.step`` at 500 Hz (one RK4 step) and at 50 Hz (RK4 substeps of ``GEAR_STEP_MAX_S`` near the
ground), and the same aircraft's step in flight (gear out of reach) for comparison. CPU time
(``time.process_time``): on a shared machine the wall clock also counts other processes.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import load_aircraft
from simulator.airframe import GEAR_STEP_MAX_S, step
from simulator.messages import Controls
from simulator.rigid_body import State, quat_to_euler
from simulator.trim import trim_on_ground, trim_straight_level

IDLE = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0)


def per_step_us(
    name: str, x: State, controls: Controls, dt_s: float, brake: float, steps: int, repeats: int
) -> float:
    """Median over ``repeats`` of the mean CPU µs per ``airframe.step`` from ``x``."""
    model = load_aircraft(name)
    times = []
    for _ in range(repeats):
        y = x
        start = time.process_time()
        for _ in range(steps):
            y = step(model, y, controls, dt_s, brake=brake)
        times.append((time.process_time() - start) / steps * 1e6)
    return statistics.median(times)


def rolling(name: str, speed_mps: float) -> State:
    """The ground trim with a forward speed along the attitude (m/s)."""
    x = list(trim_on_ground(load_aircraft(name)).state)
    theta = quat_to_euler(tuple(x[6:10]))[1]
    x[3], x[5] = speed_mps * math.cos(theta), speed_mps * math.sin(theta)
    return tuple(x)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"GEAR_STEP_MAX_S = {GEAR_STEP_MAX_S * 1e3:g} ms")
    for name in ("c172", "f16"):
        model = load_aircraft(name)
        trim = trim_straight_level(model)
        cases = [
            ("in flight", trim.state, trim.controls, 0.0),
            ("at rest, braked", trim_on_ground(model).state, IDLE, 1.0),
            ("rolling 20 m/s", rolling(name, 20.0), IDLE, 0.0),
        ]
        for label, x, controls, brake in cases:
            fast = per_step_us(name, x, controls, 0.002, brake, args.steps, args.repeats)
            slow = per_step_us(name, x, controls, 0.02, brake, args.steps // 4, args.repeats)
            print(f"{name:5s} {label:16s} {fast:7.1f} µs/step at 500 Hz  {slow:7.1f} µs/step at 50 Hz")


if __name__ == "__main__":
    main()
