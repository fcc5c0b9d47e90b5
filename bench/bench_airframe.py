"""Benchmark: our airframe RK4 step (trimmed Navion, dt = 2 ms) against JSBSim's c172p ``run()``.

Run from the repo root: ``.venv/bin/python bench/bench_airframe.py [--steps 20000] [--repeats 3]``.
Prints the median µs per step of each (median over the repeats of the mean per repeat), the ratio
ours/JSBSim, and the real-time margin of our step at 500 Hz. Both are measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import load_aircraft
from simulator.airframe import step
from simulator.trim import trim_straight_level


def bench_ours(steps: int, repeats: int) -> list[float]:
    """µs per ``airframe.step`` for each repeat (trimmed Navion at its default trim, dt = 2 ms)."""
    model = load_aircraft("navion")
    trim = trim_straight_level(model)
    per_step = []
    for _ in range(repeats):
        x = trim.state
        start = time.perf_counter()
        for _ in range(steps):
            x = step(model, x, trim.controls, 0.002)
        per_step.append((time.perf_counter() - start) / steps * 1e6)
    return per_step


def bench_jsbsim(steps: int, repeats: int) -> tuple[list[float], float]:
    """µs per JSBSim c172p ``run()`` for each repeat, and JSBSim's dt (s)."""
    import jsbsim

    fdm = jsbsim.FGFDMExec(None)  # the package's own aircraft data
    fdm.set_debug_level(0)
    if not fdm.load_model("c172p"):
        raise RuntimeError("JSBSim could not load c172p")
    fdm["ic/h-sl-ft"] = 1000.0 / 0.3048
    fdm["ic/vc-kts"] = 100.0
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/throttle-cmd-norm"] = 0.7
    per_step = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            fdm.run()
        per_step.append((time.perf_counter() - start) / steps * 1e6)
    return per_step, fdm.get_delta_t()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    ours = bench_ours(args.steps, args.repeats)
    theirs, jsbsim_dt = bench_jsbsim(args.steps, args.repeats)
    ours_us, theirs_us = statistics.median(ours), statistics.median(theirs)
    budget_us = 1e6 / 500.0
    print(f"flightloop airframe.step (Navion, RK4, dt 2 ms): {ours_us:7.2f} µs/step  "
          f"(repeats: {', '.join(f'{v:.2f}' for v in ours)})")  # fmt: skip
    print(f"JSBSim c172p run() (dt {jsbsim_dt * 1e3:.3f} ms):          {theirs_us:7.2f} µs/step  "
          f"(repeats: {', '.join(f'{v:.2f}' for v in theirs)})")  # fmt: skip
    print(f"ratio ours/JSBSim: {ours_us / theirs_us:.2f} per step; per simulated second "
          f"{ours_us * 500 / 1e3:.2f} ms vs {theirs_us / jsbsim_dt / 1e3:.2f} ms "
          f"({ours_us * 500 * jsbsim_dt / theirs_us:.1f}x, the step sizes differ)")  # fmt: skip
    print(f"real-time margin at 500 Hz: step uses {ours_us:.1f} of {budget_us:.0f} µs "
          f"({100.0 * ours_us / budget_us:.1f} %), {budget_us / ours_us:.0f}x headroom")  # fmt: skip


if __name__ == "__main__":
    main()
