"""Benchmark: our airframe step (RK4, and the one-evaluation AB2) against JSBSim ``run()``: Navion and
C172 vs c172p, F-16 vs f16.

Run from the repo root: ``.venv/bin/python bench/bench_airframe.py [--steps 20000] [--repeats 3]
[--clock cpu|wall] [--breakdown] [--profile]``. Prints, for each pair measured in the same run, the
median µs per step (median over the repeats of the mean per repeat) of our RK4 step (dt 2 ms, the
loop's default 500 Hz), of our AB2 step (:mod:`simulator.integrators`, one rate evaluation a step as
JSBSim makes, at 500 Hz and at JSBSim's 120 Hz) and of JSBSim's ``run()`` (its default dt 1/120 s and
integrators); the ratios ours/JSBSim per step, and per simulated second at each side's rate (the cost
of flying one second: µs per step × steps per second); and the real-time margin at 500 Hz. Like for
like is AB2 at 120 Hz against JSBSim: one rate evaluation a step at the same rate (JSBSim: Euler on
the rotational rates and attitude, AB2 on the velocity, AB3 on the position). The C172 (same data as
JSBSim's c172p, piston engine and fixed-pitch propeller) is measured in flight and, beside it, in
moderate Dryden turbulence (one turbulence step and the AirMotion per tick, as the sim node does).

The clock is the process's CPU time by default (``time.process_time``: on a shared machine the wall
clock also counts the time other processes hold the core, and swings twofold from run to run);
``--clock wall`` times with ``time.perf_counter``. Both sides are timed with the same clock. CPU time
still grows when other processes share the cores (caches, hyper-threads): compare figures of one run.
``--breakdown`` times the parts of the F-16's and the C172's steps (timeit, best of 30: the AB2 step's
generated function, its rates, the parts written into them) to show where the time goes without the
profiler's per-call overhead, which inflates small functions;
``--profile`` adds a cProfile of the F-16 and C172 RK4 steps (top functions by own time).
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
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import load_aircraft
from simulator.airframe import AirMotion, step, step_ab2, wingspan_m
from simulator.trim import trim_straight_level
from simulator.turbulence import Turbulence, TurbulenceConfig

DT_S = 0.002
JSBSIM_DT_S = 1.0 / 120.0
"""JSBSim's default step (s); ``bench_jsbsim`` reads the one it flies."""
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
clock = time.process_time


def bench_ours(
    name: str, steps: int, repeats: int, integrator: str = "rk4", dt_s: float = DT_S
) -> list[float]:
    """µs per airframe step for each repeat, from the aircraft's default trim: ``airframe.step`` (RK4) or
    ``airframe.step_ab2`` (AB2, its history carried from step to step), of ``dt_s`` seconds."""
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    per_step = []
    for _ in range(repeats):
        x, history = trim.state, None
        start = clock()
        if integrator == "ab2":
            for _ in range(steps):
                x, history = step_ab2(model, x, trim.controls, dt_s, None, 0.0, history)
        else:
            for _ in range(steps):
                x = step(model, x, trim.controls, dt_s)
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


def report(
    label: str,
    ours: dict[str, list[float]],
    theirs: list[float],
    jsbsim_label: str,
    jsbsim_dt: float,
) -> None:
    """One pair: our RK4 (500 Hz) and AB2 (500 Hz, 120 Hz) steps against JSBSim's run() at its dt."""
    theirs_us = statistics.median(theirs)
    theirs_per_s = theirs_us / jsbsim_dt / 1e3
    print(f"\n{label}")
    print(f"  {jsbsim_label + f' (dt {jsbsim_dt * 1e3:.3f} ms)':<34} {theirs_us:7.2f} µs/step "
          f"{theirs_per_s:7.2f} ms per simulated s  "
          f"(repeats: {', '.join(f'{v:.2f}' for v in theirs)})")  # fmt: skip
    rates = {"RK4 500 Hz": 1.0 / DT_S, "AB2 500 Hz": 1.0 / DT_S, "AB2 120 Hz": 1.0 / JSBSIM_DT_S}
    for scheme, rate_hz in rates.items():
        ours_us = statistics.median(ours[scheme])
        ours_per_s = ours_us * rate_hz / 1e3
        print(f"  {'flightloop ' + scheme:<34} {ours_us:7.2f} µs/step {ours_per_s:7.2f} ms per simulated s  "
              f"ours/JSBSim {ours_us / theirs_us:.2f} per step, {ours_per_s / theirs_per_s:.2f} per "
              f"simulated s  (repeats: {', '.join(f'{v:.2f}' for v in ours[scheme])})")  # fmt: skip
    budget_us = 1e6 * DT_S
    rk4_us = statistics.median(ours["RK4 500 Hz"])
    print(f"  real-time margin at 500 Hz (RK4): {rk4_us:.1f} of {budget_us:.0f} µs "
          f"({100.0 * rk4_us / budget_us:.1f} %), {budget_us / rk4_us:.0f}x headroom")  # fmt: skip


def bench_schemes(name: str, steps: int, repeats: int) -> dict[str, list[float]]:
    """Our RK4 at 500 Hz and AB2 at 500 Hz and 120 Hz (µs per step for each repeat)."""
    return {
        "RK4 500 Hz": bench_ours(name, steps, repeats),
        "AB2 500 Hz": bench_ours(name, steps, repeats, "ab2"),
        "AB2 120 Hz": bench_ours(name, steps, repeats, "ab2", JSBSIM_DT_S),
    }


def breakdown(steps: int) -> None:
    """µs of the parts of one F-16 and one C172 step. The AB2 step is one generated function per model
    (history check, the gear's reach, the controls' clamp, the rates and the AB2 update written in):
    its rates are timed as the model's compiled rates function (a call more than inline) and the rest
    is the difference; inside the rates, the parts written in from elsewhere are timed as their own
    compiled functions (each a call more than inline: an upper bound), "the rest, written in" is the
    rates' time minus theirs."""
    print(f"\nWhere the steps' time goes (best of 30 x {steps} calls, clock {clock.__name__})")
    for name in ("f16", "c172"):
        _breakdown_of(name, steps)


def _breakdown_of(name: str, steps: int) -> None:
    from simulator.airframe import _rates_and_arguments, dynamics
    from simulator.atmosphere import isa
    from simulator.integrators import Ab2History
    from simulator.propulsion import power_rate
    from simulator.rigid_body import rk4_step

    def show(label: str, function: Callable[[], object]) -> float:
        us = min(timeit.repeat(function, number=steps, repeat=30, timer=clock)) / steps * 1e6
        print(f"  {label:<46} {us:7.2f} µs")
        return us

    model = load_aircraft(name)
    trim = trim_straight_level(model)
    x, controls, dt = trim.state, trim.controls, JSBSIM_DT_S
    rates_fn, args = _rates_and_arguments(model, controls, None, 0.0)
    rates = rates_fn(x, *args)
    history = Ab2History(x, rates, dt)
    model_dynamics = dynamics(model)
    alpha, beta, vt, _qbar, a_sound = model_dynamics.forces(x, *args)[6:]
    rho = isa(-x[2]).density_kgm3
    calls: dict[str, Callable[[], object]] = {"isa (inline, as a call)": lambda: isa(-x[2])}
    if name == "f16":
        deg = math.degrees
        aero_args = (vt / 0.3048, deg(alpha), deg(beta), *x[10:13], deg(x[13]), deg(x[14]), deg(x[15]))
        calls |= {
            "aero tables (DAVE-ML code, as a call)": lambda: model._aero_fn(*aero_args),
            "engine tables (DAVE-ML code, as a call)": lambda: model._prop_fn(
                x[16], -x[2] / 0.3048, vt / a_sound
            ),
            "engine power rate": lambda: power_rate(x[16], 100.0 * args[3]),
        }
    else:
        calls["propeller (inline, as a call)"] = lambda: model.propeller.operating_point(args[3], rho, x[3])
    show(f"{model.key} airframe.step (one RK4 step, 2 ms)", lambda: step(model, x, controls, DT_S))
    show("  rk4_step bookkeeping (rates held)", lambda: rk4_step(lambda s: rates, x, DT_S))
    show(
        f"{model.key} airframe.step_ab2 (one AB2 step)",
        lambda: step_ab2(model, x, controls, dt, None, 0.0, history),
    )
    fused = model_dynamics.ab2_step
    whole = show("  its generated function", lambda: fused(x, controls, dt, None, 0.0, history))
    total = show("    rates (x4 RK4, x1 AB2; as a call)", lambda: rates_fn(x, *args))
    parts = sum(show(f"      {label}", function) for label, function in calls.items())
    print(f"  {'      the rest, written in':<46} {total - parts:7.2f} µs")
    print(f"  {'    the rest (checks, clamp, AB2 update)':<46} {whole - total:7.2f} µs")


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
    navion = bench_schemes("navion", args.steps, args.repeats)
    c172 = bench_schemes("c172", args.steps, args.repeats)
    c172_turbulent = bench_ours_in_turbulence("c172", args.steps, args.repeats)
    c172p, dt1 = bench_jsbsim("c172p", 1000.0 / 0.3048, 100.0, args.steps, args.repeats)
    f16 = bench_schemes("f16", args.steps, args.repeats)
    jsb_f16, dt2 = bench_jsbsim("f16", 10_000.0, 287.8, args.steps, args.repeats)
    report("Navion against JSBSim c172p", navion, c172p, "JSBSim c172p run()", dt1)
    report("C172 against JSBSim c172p (same data)", c172, c172p, "JSBSim c172p run()", dt1)
    turbulent_us = statistics.median(c172_turbulent)
    print(f"  {'flightloop C172 RK4, turbulence':<34} {turbulent_us:7.2f} µs/step "
          f"(moderate Dryden; repeats: {', '.join(f'{v:.2f}' for v in c172_turbulent)})")  # fmt: skip
    report("F-16 (DAVE-ML) against JSBSim f16", f16, jsb_f16, "JSBSim f16 run()", dt2)
    if args.breakdown:
        breakdown(max(args.steps // 20, 100))
    if args.profile:
        profile("f16", args.steps // 4)
        profile("c172", args.steps // 4)


if __name__ == "__main__":
    main()
