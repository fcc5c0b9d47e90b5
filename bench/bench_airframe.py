"""Benchmark: our airframe RK4 step against JSBSim ``run()``: Navion and C172 vs c172p, F-16 vs f16.

Run from the repo root: ``.venv/bin/python bench/bench_airframe.py [--steps 20000] [--repeats 3]
[--profile]``. Prints, for each pair measured in the same run, the median µs per step (median over
the repeats of the mean per repeat), the ratio ours/JSBSim per step and per simulated second (our
dt 2 ms, JSBSim's default 1/120 s), and the real-time margin at 500 Hz. The C172 (same data as
JSBSim's c172p, piston engine and fixed-pitch propeller) is measured in flight and, beside it, in
moderate Dryden turbulence (one turbulence step and the AirMotion per tick, as the sim node does).
``--profile`` adds a cProfile of the F-16 and C172 steps (top functions by own time).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import load_aircraft
from simulator.airframe import AirMotion, step, wingspan_m
from simulator.trim import trim_straight_level
from simulator.turbulence import Turbulence, TurbulenceConfig

DT_S = 0.002


def bench_ours(name: str, steps: int, repeats: int) -> list[float]:
    """µs per ``airframe.step`` for each repeat (trimmed at the aircraft's default trim, dt = 2 ms)."""
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    per_step = []
    for _ in range(repeats):
        x = trim.state
        start = time.perf_counter()
        for _ in range(steps):
            x = step(model, x, trim.controls, DT_S)
        per_step.append((time.perf_counter() - start) / steps * 1e6)
    return per_step


def bench_ours_in_turbulence(name: str, steps: int, repeats: int) -> list[float]:
    """µs per tick of a turbulence step + ``airframe.step`` in the resulting AirMotion (moderate Dryden)."""
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    config = TurbulenceConfig(wingspan_m=wingspan_m(model), dt_s=DT_S, severity="moderate")
    per_step = []
    for repeat in range(repeats):
        turbulence = Turbulence(config, seed=repeat)
        x = trim.state
        wind = (0.0, 0.0, 0.0)
        start = time.perf_counter()
        for _ in range(steps):
            air = AirMotion.from_gust(wind, turbulence.step(-x[2], trim.state[3]))
            x = step(model, x, trim.controls, DT_S, air)
        per_step.append((time.perf_counter() - start) / steps * 1e6)
    return per_step


def bench_jsbsim(
    name: str, altitude_ft: float, kcas: float, steps: int, repeats: int
) -> tuple[list[float], float]:
    """µs per JSBSim ``run()`` of the package's own aircraft ``name`` for each repeat, and its dt (s)."""
    import jsbsim

    fdm = jsbsim.FGFDMExec(None)  # the package's own aircraft data
    fdm.set_debug_level(0)
    if not fdm.load_model(name):
        raise RuntimeError(f"JSBSim could not load {name}")
    fdm["ic/h-sl-ft"] = altitude_ft
    fdm["ic/vc-kts"] = kcas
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


def report(label: str, ours: list[float], theirs: list[float], jsbsim_label: str, jsbsim_dt: float) -> None:
    ours_us, theirs_us = statistics.median(ours), statistics.median(theirs)
    budget_us = 1e6 * DT_S
    print(f"{label:<44} {ours_us:8.2f} µs/step  (repeats: {', '.join(f'{v:.2f}' for v in ours)})")
    print(f"{jsbsim_label + f' (dt {jsbsim_dt * 1e3:.3f} ms)':<44} {theirs_us:8.2f} µs/step  "
          f"(repeats: {', '.join(f'{v:.2f}' for v in theirs)})")  # fmt: skip
    ours_per_s, theirs_per_s = ours_us / DT_S / 1e3, theirs_us / jsbsim_dt / 1e3
    print(f"  ratio ours/JSBSim: {ours_us / theirs_us:.2f} per step; per simulated second "
          f"{ours_per_s:.2f} ms vs {theirs_per_s:.2f} ms ({ours_per_s / theirs_per_s:.1f}x)")  # fmt: skip
    print(f"  real-time margin at 500 Hz: {ours_us:.1f} of {budget_us:.0f} µs "
          f"({100.0 * ours_us / budget_us:.1f} %), {budget_us / ours_us:.0f}x headroom")  # fmt: skip


def profile(name: str, steps: int) -> None:
    print(f"\ncProfile of {steps} {name} steps")
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    x = trim.state
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(steps):
        x = step(model, x, trim.controls, DT_S)
    profiler.disable()
    pstats.Stats(profiler).sort_stats("tottime").print_stats(12)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--profile", action="store_true", help="also cProfile the F-16 and C172 steps")
    args = parser.parse_args()
    navion = bench_ours("navion", args.steps, args.repeats)
    c172 = bench_ours("c172", args.steps, args.repeats)
    c172_turbulent = bench_ours_in_turbulence("c172", args.steps, args.repeats)
    c172p, dt1 = bench_jsbsim("c172p", 1000.0 / 0.3048, 100.0, args.steps, args.repeats)
    f16 = bench_ours("f16", args.steps, args.repeats)
    jsb_f16, dt2 = bench_jsbsim("f16", 10_000.0, 287.8, args.steps, args.repeats)
    report("flightloop Navion step (RK4, dt 2 ms)", navion, c172p, "JSBSim c172p run()", dt1)
    report("flightloop C172 step (RK4, dt 2 ms)", c172, c172p, "JSBSim c172p run()", dt1)
    report("flightloop C172 in moderate turbulence", c172_turbulent, c172p, "JSBSim c172p run()", dt1)
    report("flightloop F-16 DAVE-ML step (RK4, dt 2 ms)", f16, jsb_f16, "JSBSim f16 run()", dt2)
    if args.profile:
        profile("f16", args.steps // 4)
        profile("c172", args.steps // 4)


if __name__ == "__main__":
    main()
