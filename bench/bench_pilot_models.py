"""Benchmark: crossover table of every synthetic pilot on K, K/s, K/s² from full 81.92 s runs, and the
per-step cost of each pilot model beside a trivial baseline (a pure gain in the same loop), same run.

Run from the repo root: ``.venv/bin/python bench/bench_pilot_models.py [--steps 20000] [--repeats 4]``.
Disturbance forcing at the element input (TU Delft multiples, seed 1), 100 Hz, 5 s run-in, remnant 0.02
(error units) for the linear models, the OCM's own observation and motor noise. ``--repeats``: the
81.92 s forcing flown that many times over in one run, one Fourier transform over all of it (the average
of the repetitions; the OCM's remnant near crossover is large). The OCM's design time is printed beside
its figures.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pilot_models import elements, forcing, identification, ocm, synthetic, tracking

DT = 0.01
MODELS = {
    "crossover": lambda e: synthetic.crossover_model(e, 0.02),
    "precision": lambda e: synthetic.precision_model(e, 0.02),
    "structural": lambda e: synthetic.structural_model(e, 0.02),
    "OCM": lambda e: ocm.optimal_control_model(e),
}


def crossover_table(repeats: int) -> None:
    fd = forcing.sum_of_sines(
        tuple(repeats * n for n in forcing.DISTURBANCE_MULTIPLES),
        seed=1,
        measurement_time_s=repeats * forcing.MEASUREMENT_TIME_S,
    )
    print(f"{repeats} × 81.92 s")
    print(f"{'model':11s} {'element':8s} {'ωc rad/s':>9s} {'PM deg':>7s} {'τe s':>6s}")
    for element in (
        elements.gain(2.0, DT),
        elements.integrator(1.5, DT),
        elements.double_integrator(3.0, DT),
    ):
        for name, make in MODELS.items():
            start = time.perf_counter()
            pilot = make(element)
            design = f"  (design {time.perf_counter() - start:.2f} s)" if name == "OCM" else ""
            run = tracking.run_compensatory(pilot, element, None, fd, seed=3)
            ident = identification.identify_compensatory(
                run.error, run.control, run.element_input, run.output, None, fd
            )
            try:
                c = identification.crossover(ident.open_loop)
                figures = f"{c.omega_c_rad_s:9.2f} {c.phase_margin_deg:7.1f} {c.tau_e_s:6.3f}"
                print(f"{name:11s} {element.name:8s} {figures}{design}")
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
    parser.add_argument("--repeats", type=int, default=4)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    crossover_table(args.repeats)
    print()
    step_costs(args.steps)


if __name__ == "__main__":
    main()
