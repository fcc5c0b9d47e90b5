"""A recorded airframe trajectory: the reference the airframe's speed work must reproduce.

:func:`fly` flies an aircraft from its trim for ``STEPS`` RK4 steps of ``DT_S`` under elevator,
aileron and rudder doublets with a throttle change, in a wind with a smooth synthetic gust (so the
air-relative path, the α̇ term and every aerodynamic input move), and samples the state every
``EVERY`` steps. The start (the trim state and controls) is part of the record, so a change to the
trim solver does not move it; states a model gained since (tyre deflections) start at 0, unloaded, and
only the recorded ones are compared. ``tests/data/airframe_trajectory.json`` was written by this module's
``__main__`` (``.venv/bin/python -m tests.simulator.airframe_trajectory``) with the code before the
speed work; ``test_rk4_step`` holds the current code to it. A deliberate change of a model re-records
its samples alone (``... airframe_trajectory c172``): the C172's were when its moments moved to JSBSim's
reference point and its elevator into the slipstream, again when it gained CYp and CYr, and when its
propeller gained its torque, P-factor and gyroscopic moment and its CG moved off the centre line.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from simulator.aircraft import load_aircraft
from simulator.airframe import AirMotion, n_states, step
from simulator.messages import Controls
from simulator.trim import trim_straight_level

AIRCRAFT = ("navion", "c172", "f16")
STEPS = 1500
EVERY = 100
DT_S = 0.002
PATH = Path(__file__).resolve().parents[1] / "data" / "airframe_trajectory.json"


def doublet(t_s: float, start_s: float, width_s: float, amplitude: float) -> float:
    """+amplitude for ``width_s``, then −amplitude for ``width_s``, from ``start_s``; 0 elsewhere."""
    if start_s <= t_s < start_s + width_s:
        return amplitude
    if start_s + width_s <= t_s < start_s + 2.0 * width_s:
        return -amplitude
    return 0.0


def fly(name: str, start: list[float], trim_controls: list[float]) -> list[list[float]]:
    """The sampled states (every ``EVERY`` steps) of the run described above from state ``start`` and
    trim (elevator, aileron, rudder rad, throttle)."""
    model = load_aircraft(name)
    c = Controls(*trim_controls)
    x = tuple(start) + (0.0,) * (n_states(model) - len(start))  # any later states: unloaded tyres
    samples = []
    for k in range(STEPS):
        t = k * DT_S
        controls = Controls(
            elevator_rad=c.elevator_rad + doublet(t, 0.2, 0.5, math.radians(2.0)),
            aileron_rad=c.aileron_rad + doublet(t, 1.0, 0.4, math.radians(3.0)),
            rudder_rad=c.rudder_rad + doublet(t, 1.8, 0.4, math.radians(2.0)),
            throttle=min(1.0, c.throttle + (0.1 if t > 0.5 else 0.0)),
        )
        air = AirMotion(
            (2.0, -1.0, 0.3),
            (1.5 * math.sin(3.0 * t), 0.8 * math.sin(2.0 * t), 1.2 * math.sin(5.0 * t)),
            (0.02 * math.sin(4.0 * t), 0.01 * math.sin(6.0 * t), 0.015 * math.sin(2.5 * t)),
        )
        x = step(model, x, controls, DT_S, air)
        if (k + 1) % EVERY == 0:
            samples.append(list(x[: len(start)]))
    return samples


if __name__ == "__main__":
    # with aircraft names: re-record their samples from their recorded start (a deliberate change of
    # their model); without: record every aircraft afresh from its trim
    names = sys.argv[1:]
    record = json.loads(PATH.read_text()) if names else {}
    for name in names or AIRCRAFT:
        if not names:
            trim = trim_straight_level(load_aircraft(name))
            c = trim.controls
            controls = [c.elevator_rad, c.aileron_rad, c.rudder_rad, c.throttle]
            record[name] = {"start": list(trim.state), "controls": controls}
        record[name]["samples"] = fly(name, record[name]["start"], record[name]["controls"])
    PATH.write_text(json.dumps(record) + "\n")
    print(f"wrote {PATH}")
