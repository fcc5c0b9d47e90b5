"""Benchmark: per-step cost of the environment models, against the flat-Earth rigid-body derivative
measured in the same run (the baseline a loop step already pays several times per RK4 step).

Run: ``.venv/bin/python bench/bench_environment.py [--steps 20000]``. Figures, not assertions.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from simulator.atmosphere import isa
from simulator.earth import derivatives_ecef, initial_state
from simulator.rigid_body import MassProperties, derivatives, inertia_tensor
from simulator.turbulence import Turbulence, TurbulenceConfig


def per_call_us(fn: Callable[[], object], n: int) -> float:
    """Median of three timings of ``n`` calls, µs per call."""
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        times.append((time.perf_counter() - t0) / n * 1e6)
    return sorted(times)[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    n = parser.parse_args().steps
    props = MassProperties(1200.0, inertia_tensor(1400.0, 4000.0, 4800.0))
    x_flat = (0.0, 0.0, -1000.0, 60.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.01, 0.02, 0.0)
    x_round = initial_state(0.8, 0.1, 1000.0, (60.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.01, 0.02, 0.0))
    force, moment = (100.0, 0.0, -11_000.0), (0.0, 10.0, 0.0)
    base = per_call_us(lambda: derivatives(props, x_flat, force, moment), n)
    rows = [("rigid_body.derivatives (flat, baseline)", base)]
    rows.append(
        (
            "earth.derivatives_ecef (WGS-84, J2)",
            per_call_us(lambda: derivatives_ecef(props, x_round, force, moment), n),
        )
    )
    rows.append(("atmosphere.isa(h)", per_call_us(lambda: isa(3000.0), n)))
    rows.append(("atmosphere.isa(h, delta_t_k=15)", per_call_us(lambda: isa(3000.0, 15.0), n)))
    for model in ("dryden", "von_karman"):
        gen = Turbulence(TurbulenceConfig(wingspan_m=10.0, dt_s=0.002, model=model), 1)
        gen.step(300.0, 60.0)
        rows.append(
            (f"turbulence.step, {model}, steady flight", per_call_us(lambda g=gen: g.step(300.0, 60.0), n))
        )
        h = [300.0]

        def climbing(g=gen, h=h) -> None:  # re-derives the filters every call (height up 10 %)
            h[0] *= 1.1 if h[0] < 500.0 else 1.0 / 1.1**5
            g.step(h[0], 60.0)

        rows.append(
            (f"turbulence.step, {model}, re-deriving filters", per_call_us(climbing, max(n // 50, 20)))
        )
    for name, us in rows:
        print(f"{name:48s} {us:9.2f} µs   {us / base:6.2f} × baseline")


if __name__ == "__main__":
    main()
