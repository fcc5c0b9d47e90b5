"""Benchmark: the OCM's crossover on K, K/s, K/s² flying McRuer-style rectangular forcing it has learnt.

Run from the repo root: ``.venv/bin/python bench/bench_ocm_mcruer_forcing.py [--repeats 16]
[--seeds 3,4,5] [--forcing-seed 1]``. KBL's default parameters (``ocm.optimal_control_model``), the
disturbance at the element input: ``forcing.rectangular_forcing`` (ten equal sines up to ωi, six at a
tenth up to 15 rad/s, or none), flown ``--repeats`` times over in one run, identified as in
tests/pilot_models/test_ocm.py. The pilot learns ``forcing.rectangular_forcing_model`` (8th-order
Butterworth at ωi, with the shelf's level or without it). For each element × ωi × variant: the
describing function's ωc, τe, PM (no noise) and the identified ones per noise seed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from pilot_models import elements, forcing, identification, ocm, tracking

DT = 0.01
BANDWIDTHS_RAD_S = (1.5, 2.5, 4.0)
VARIANTS = {  # name: (shelf flown, shelf learnt)
    "shelf flown and learnt": (forcing.SHELF_RATIO, forcing.SHELF_RATIO),
    "shelf flown, not learnt": (forcing.SHELF_RATIO, 0.0),
    "no shelf": (0.0, 0.0),
}


def _figures(c: identification.CrossoverFigures) -> str:
    return f"ωc {c.omega_c_rad_s:5.2f}  τe {c.tau_e_s:6.3f}  PM {c.phase_margin_deg:6.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=16)
    parser.add_argument("--seeds", default="3,4,5")
    parser.add_argument("--forcing-seed", type=int, default=1)
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    w = np.logspace(-0.5, 1.3, 60)
    for element in (
        elements.gain(2.0, DT),
        elements.integrator(1.5, DT),
        elements.double_integrator(3.0, DT),
    ):
        for wi in BANDWIDTHS_RAD_S:
            for variant, (flown, learnt) in VARIANTS.items():
                head = f"{element.name:6s} ωi {wi:3.1f}  {variant:24s}"
                try:
                    model = forcing.rectangular_forcing_model(wi, learnt)
                    pilot = ocm.optimal_control_model(element, forcing_model=model)
                except ValueError as error:
                    print(f"{head} design: {error}")
                    continue
                hol = pilot.discrete_frequency_response(w, DT) * element.discrete.frequency_response(w)
                described = identification.crossover(identification.FrequencyResponse(w, hol))
                print(f"{head} describing function  {_figures(described)}")
                fd = forcing.rectangular_forcing(
                    args.forcing_seed, bandwidth_rad_s=wi, shelf=flown, repeats=args.repeats
                )
                for seed in seeds:
                    run = tracking.run_compensatory(pilot, element, None, fd, seed=seed)
                    ident = identification.identify_compensatory(
                        run.error, run.control, run.element_input, run.output, None, fd
                    )
                    try:
                        found = _figures(identification.crossover(ident.open_loop))
                    except ValueError as error:
                        found = str(error)
                    print(f"{head} identified, seed {seed:2d}  {found}", flush=True)


if __name__ == "__main__":
    main()
