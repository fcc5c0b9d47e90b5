"""Benchmark: crossover table of every synthetic pilot on K, K/s, K/s² from full 81.92 s runs, and the
per-step cost of each pilot model beside a trivial baseline (a pure gain in the same loop), same run.

Run from the repo root: ``.venv/bin/python bench/bench_pilot_models.py [--steps 20000]``.
Disturbance forcing at the element input (TU Delft multiples, seed 1), 100 Hz, 5 s run-in, remnant 0.02
(error units) for the linear models, the OCM's own observation and motor noise.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pilot_models import elements, forcing, identification, synthetic, tracking

DT = 0.01
MODELS = {
    "crossover": lambda e: synthetic.crossover_model(e, 0.02),
    "precision": lambda e: synthetic.precision_model(e, 0.02),
    "structural": lambda e: synthetic.structural_model(e, 0.02),
    "OCM": lambda e: synthetic.optimal_control_model(e),
}


def crossover_table() -> None:
    fd = forcing.disturbance_forcing(seed=1)
    print(f"{'model':11s} {'element':8s} {'ωc rad/s':>9s} {'PM deg':>7s} {'τe s':>6s}")
    for element in (
        elements.gain(2.0, DT),
        elements.integrator(1.5, DT),
        elements.double_integrator(3.0, DT),
    ):
        for name, make in MODELS.items():
            run = tracking.run_compensatory(make(element), element, None, fd, seed=3)
            ident = identification.identify_compensatory(
                run.error, run.control, run.element_input, run.output, None, fd
            )
            try:
                c = identification.crossover(ident.open_loop)
                figures = f"{c.omega_c_rad_s:9.2f} {c.phase_margin_deg:7.1f} {c.tau_e_s:6.3f}"
                print(f"{name:11s} {element.name:8s} {figures}")
            except ValueError as error:
                print(f"{name:11s} {element.name:8s} {error}")


def step_costs(steps: int) -> None:
    element = elements.integrator(1.5, DT)
    pilots = {"baseline gain": synthetic.LinearPilot("gain", 1.0, 0.0, (1.0,), (1.0,))}
    pilots |= {name: make(element) for name, make in MODELS.items()}
    base = None
    for name, pilot in pilots.items():
        state = pilot.initial_state(DT, 0)
        start = time.perf_counter()
        for k in range(steps):
            pilot.step(state, 0.001 * (k % 100), DT)
        us = (time.perf_counter() - start) / steps * 1e6
        base = base or us
        print(f"{name:14s} {us:7.2f} µs/step  ×{us / base:5.1f} baseline")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    crossover_table()
    print()
    step_costs(args.steps)


if __name__ == "__main__":
    main()
