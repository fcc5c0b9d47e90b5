"""Benchmark: our airframe RK4 step against JSBSim ``run()``: Navion and C172 vs c172p, F-16 vs f16.

Run from the repo root: ``.venv/bin/python bench/bench_airframe.py [--steps 20000] [--repeats 3]
[--clock cpu|wall] [--breakdown] [--profile]``. Prints, for each pair measured in the same run, the
median µs per step (median over the repeats of the mean per repeat), the ratio ours/JSBSim per step
and per simulated second (our dt 2 ms, JSBSim's default 1/120 s), and the real-time margin at 500 Hz.
The C172 (same data as JSBSim's c172p, piston engine and fixed-pitch propeller) is measured in flight
and, beside it, in moderate Dryden turbulence (one turbulence step and the AirMotion per tick, as the
sim node does).

The clock is the process's CPU time by default (``time.process_time``: on a shared machine the wall
clock also counts the time other processes hold the core, and swings twofold from run to run);
``--clock wall`` times with ``time.perf_counter``. Both sides are timed with the same clock.
``--breakdown`` times the parts of one F-16 rate evaluation and of the step (timeit, best of 30) to
show where the time goes without the profiler's per-call overhead, which inflates small functions;
``--profile`` adds a cProfile of the F-16 and C172 steps (top functions by own time).
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import statistics
import sys
import time
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import load_aircraft
from simulator.airframe import AirMotion, step, wingspan_m
from simulator.trim import trim_straight_level
from simulator.turbulence import Turbulence, TurbulenceConfig

DT_S = 0.002
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
clock = time.process_time


def bench_ours(name: str, steps: int, repeats: int) -> list[float]:
    """µs per ``airframe.step`` for each repeat (trimmed at the aircraft's default trim, dt = 2 ms)."""
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    per_step = []
    for _ in range(repeats):
        x = trim.state
        start = clock()
        for _ in range(steps):
            x = step(model, x, trim.controls, DT_S)
        per_step.append((clock() - start) / steps * 1e6)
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
        start = clock()
        for _ in range(steps):
            air = AirMotion.from_gust(wind, turbulence.step(-x[2], trim.state[3]))
            x = step(model, x, trim.controls, DT_S, air)
        per_step.append((clock() - start) / steps * 1e6)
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
        start = clock()
        for _ in range(steps):
            fdm.run()
        per_step.append((clock() - start) / steps * 1e6)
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


def breakdown(steps: int) -> None:
    """µs of each part of one F-16 rate evaluation (four per RK4 step) and of the step around them."""
    from simulator.atmosphere import isa
    from simulator.propulsion import power_rate
    from simulator.rigid_body import assemble_derivatives, rk4_step, translational_acceleration

    model = load_aircraft("f16")
    trim = trim_straight_level(model)
    x, controls = trim.state, trim.controls
    mp = model.mass_properties
    de, da, dr, thr = controls.elevator_rad, controls.aileron_rad, controls.rudder_rad, controls.throttle
    alpha, beta, vt = model.forces(x, de, da, dr, thr)[6:9]
    deg = math.degrees
    aero_args = (vt / 0.3048, deg(alpha), deg(beta), *x[10:13], deg(x[13]), deg(x[14]), deg(x[15]))
    rates = model.rates(x, de, da, dr, thr)
    parts = {
        "airframe.step (one RK4 step)": lambda: step(model, x, controls, DT_S),
        "  rk4_step bookkeeping (rates held)": lambda: rk4_step(lambda s: rates, x, DT_S),
        "  DaveMLAircraft.rates (x4 per step)": lambda: model.rates(x, de, da, dr, thr),
        "    forces": lambda: model.forces(x, de, da, dr, thr),
        "      aero (generated DAVE-ML code)": lambda: model._aero_fn(*aero_args),
        "      propulsion_forces (DAVE-ML)": lambda: model.propulsion_forces(x, 0.5),
        "      isa": lambda: isa(-x[2]),
        "    translational_acceleration": lambda: translational_acceleration(
            1.0 / mp.mass_kg, x, 1.0, 2.0, 3.0
        ),
        "    assemble_derivatives": lambda: assemble_derivatives(mp, x, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0),
        "    3 actuators + engine power rate": lambda: (
            model.elevator.rates((x[13],), de),
            model.aileron.rates((x[14],), da),
            model.rudder.rates((x[15],), dr),
            power_rate(x[16], 100.0 * thr),
        ),
    }
    print(f"\nWhere the F-16 step's time goes (best of 30 x {steps} calls, clock {clock.__name__})")
    for label, function in parts.items():
        best = min(timeit.repeat(function, number=steps, repeat=30, timer=clock))
        print(f"  {label:<40} {best / steps * 1e6:7.2f} µs")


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
    parser.add_argument(
        "--clock", choices=sorted(CLOCKS), default="cpu", help="process CPU time or wall time"
    )
    parser.add_argument("--breakdown", action="store_true", help="also time the parts of the F-16 step")
    parser.add_argument("--profile", action="store_true", help="also cProfile the F-16 and C172 steps")
    args = parser.parse_args()
    global clock
    clock = CLOCKS[args.clock]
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
    if args.breakdown:
        breakdown(max(args.steps // 20, 100))
    if args.profile:
        profile("f16", args.steps // 4)
        profile("c172", args.steps // 4)


if __name__ == "__main__":
    main()
