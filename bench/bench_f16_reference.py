"""Benchmark: the F-16's DAVE-ML SAS and autopilot (the ``f16_daveml`` law) per tick, beside the airframe
step alone in the same run, and its verification figures over three minutes.

Run from the repo root: ``.venv/bin/python bench/bench_f16_reference.py [--rate 100] [--repeats 20000]``.
Prints:

* per-tick cost, µs (median of ``--repeats`` calls each): the law's ``update`` (one call of the compiled
  F16_control evaluator, and of F16_gnc in the circle mode), the State message it reads, and the
  baseline, one RK4 ``airframe.step`` of the F-16 (four evaluations of the aero and engine files);
* the 3-minute holds at 10,013 ft, Mach 0.525: from the trim, after a kick (p 0.05, q 0.02, r 0.02
  rad/s, +3 m/s u, +2 m/s v), and in moderate Dryden turbulence (RMS deviations, seed 1);
* the four verification manoeuvres, each its own flight (overshoot, settling time into a 2 % band,
  final error, peak bank), and all four in one 3-minute flight (altitude at 5 s, airspeed at 10 s,
  heading at 15 s, course capture at 20 s, as ``scenarios/f16-verification.toml``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.autopilot.f16_checks import MANOEUVRES, History, fly, step_figures, verification_trim
from simulator.autopilot.f16_reference import make_f16_daveml
from simulator.messages import AutopilotRequest
from simulator.runway import Runway
from simulator.sim_node import state_message

HOLD_S = 180.0


def median_us(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` batches of 10 calls, µs per call."""
    times = []
    for _ in range(repeats // 10):
        start = time.perf_counter_ns()
        for _ in range(10):
            fn()
        times.append((time.perf_counter_ns() - start) / 10)
    return statistics.median(times) * 1e-3


def deviations(history: History, start: History | None = None) -> str:
    """Max and RMS deviations of a hold from its first sample."""
    ref = history if start is None else start
    parts = []
    for name, unit in (("altitude_ft", "ft"), ("keas", "kt"), ("heading_deg", "deg"), ("bank_deg", "deg")):
        y = history.signal(name) - ref.signal(name)[0]
        parts.append(
            f"{name.split('_')[0]} max {np.max(np.abs(y)):.3g} rms {math.sqrt(np.mean(y * y)):.3g} {unit}"
        )
    return "; ".join(parts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=100.0, help="loop rate, Hz (100-2000)")
    parser.add_argument("--repeats", type=int, default=20_000, help="calls per timing")
    args = parser.parse_args()
    dt = 1.0 / args.rate
    model = load_aircraft("f16_checkcase")
    trimmed = verification_trim(model)
    law = make_f16_daveml(model, trimmed, dt, Runway())
    dt_ns = round(dt * 1e9)
    state = state_message(model, trimmed.state, trimmed.controls, 0, dt_ns)

    print(f"F-16 (aircraft f16_checkcase) at 10,013 ft, Mach 0.525, {args.rate:g} Hz")
    print("per tick, us (median):")
    step_us = median_us(lambda: airframe.step(model, trimmed.state, trimmed.controls, dt), args.repeats)
    message_us = median_us(
        lambda: state_message(model, trimmed.state, trimmed.controls, 0, dt_ns), args.repeats
    )
    costs = {}
    for modes in ((), ("sas",), ("autopilot",), ("course",), ("circle",)):
        law.disengage_all("bench")
        law.request(AutopilotRequest(engage=modes), state)
        costs[",".join(modes) or "off"] = median_us(lambda: law.update(state, trimmed.controls), args.repeats)
    print(f"  airframe.step (RK4, baseline) {step_us:8.1f}")
    print(f"  state_message                  {message_us:8.1f}")
    for label, us in costs.items():
        print(f"  law.update [{label:9}]       {us:8.1f}   ({us / step_us:.3f} x the step)")

    print(f"\n{HOLD_S:g} s holds, autopilot engaged at t = 0 (deviation from the engaged values):")
    start = time.perf_counter()
    hold = fly(law, model, trimmed, dt, HOLD_S)
    wall = time.perf_counter() - start
    print(f"  from the trim:       {deviations(hold)}  ({wall:.1f} s wall)")
    x0 = list(trimmed.state)
    for index, kick in ((10, 0.05), (11, 0.02), (12, 0.02), (3, 3.0), (4, 2.0)):
        x0[index] += kick
    kicked = fly(law, model, trimmed, dt, HOLD_S, x0=tuple(x0))
    print(f"  after a kick:        {deviations(kicked, hold)}")
    final = {name: kicked.signal(name)[-1] - hold.signal(name)[0] for name in ("altitude_ft", "keas")}
    print(f"    (at {HOLD_S:g} s: altitude {final['altitude_ft']:+.2e} ft, KEAS {final['keas']:+.2e} kt)")
    rough = fly(law, model, trimmed, dt, HOLD_S, turbulence="moderate", seed=1)
    print(f"  moderate turbulence: {deviations(rough)}")

    print("\nverification manoeuvres (one flight each; settling into a band of 2 % of the step):")
    print(f"  {'manoeuvre':24} {'overshoot':>10} {'settling s':>10} {'final error':>12} {'peak bank':>9}")
    units = {"altitude_ft": "ft", "keas": "kt", "heading_deg": "deg", "cross_track_ft": "ft"}
    for manoeuvre in MANOEUVRES:
        figures = step_figures(
            fly(law, model, trimmed, dt, manoeuvre.duration_s, [(manoeuvre.t_command_s, manoeuvre)]),
            manoeuvre,
        )
        unit = units[manoeuvre.signal]
        print(
            f"  {manoeuvre.name:24} {figures.overshoot:7.3f} {unit:3} {figures.settling_time_s:9.2f} "
            f"{figures.final_error:+9.4f} {unit:3} {figures.max_bank_deg:7.2f}°"
        )

    sequence = [(5.0, MANOEUVRES[0]), (10.0, MANOEUVRES[1]), (15.0, MANOEUVRES[2]), (20.0, MANOEUVRES[3])]
    together = fly(
        law, model, trimmed, dt, HOLD_S, [(t, dataclasses.replace(m, t_command_s=t)) for t, m in sequence]
    )
    print(f"\nall four in one {HOLD_S:g} s flight (altitude 5 s, airspeed 10 s, heading 15 s, course 20 s):")
    print(
        f"  at {HOLD_S:g} s: altitude {together.altitude_ft[-1] - hold.altitude_ft[0]:+.3f} ft, "
        f"KEAS {together.keas[-1] - hold.keas[0]:+.3f} kt, heading {together.heading_deg[-1]:+.4f} deg "
        f"(the course line's 0), cross track {together.cross_track_ft[-1]:+.2f} ft, "
        f"peak bank {np.max(np.abs(together.bank_deg)):.1f} deg"
    )


if __name__ == "__main__":
    main()
