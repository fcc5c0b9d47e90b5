"""Benchmark: our trim and linearisation against JSBSim's trim and FGLinearization, in the same run.

Run from the repo root: ``.venv/bin/python bench/bench_trim.py [--repeats 20]``. Prints, per library
aircraft, the median wall time (ms) over the repeats of: a straight-and-level trim at the aircraft's
trim condition, a 30° banked coordinated turn trim, the full linearisation (stability axes, with the
model's own states), and linearisation + named modes + approximations (what ``flightloop modes``
computes). Then JSBSim 1.3 (PyPI, the package's own c172p and f16, not the same data as ours) at a
comparable condition: ``simulation/do_simple_trim = 1`` (full trim) after ``run_ic``, and
``jsbsim.FGLinearization(fdm)`` about that trim; and the ratios ours/JSBSim. The issue's targets:
trim < 50 ms, linearisation < 100 ms.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import available_aircraft, load_aircraft
from simulator.linearise import linearise
from simulator.modes import approximations, modes
from simulator.trim import FlightCondition, trim, trim_straight_level

JSBSIM_CASES = {"c172p": (3000.0, 100.0), "f16": (10_013.0, 290.0)}
"""JSBSim aircraft: (altitude ft, KCAS) of the trim, near our C172 and F-16 trim conditions."""


def median_ms(fn: Callable[[], object], repeats: int, setup: Callable[[], object] | None = None) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls (``setup()`` before each, not timed), ms."""
    times = []
    for _ in range(repeats):
        if setup is not None:
            setup()
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def bench_ours(repeats: int) -> dict[str, dict[str, float]]:
    results = {}
    for name in available_aircraft():
        model = load_aircraft(name)
        level = trim_straight_level(model)  # also warms the model's caches
        turn = FlightCondition(model.trim_altitude_m, model.trim_tas_mps, bank_rad=math.radians(30.0))

        def lin(model=model, level=level) -> None:
            linearise(model, level, "stability")

        def analyse(model=model, level=level) -> None:
            lin = linearise(model, level, "stability")
            modes(lin), modes(lin.longitudinal()), modes(lin.lateral()), approximations(lin)

        results[name] = {
            "trim level": median_ms(lambda model=model: trim_straight_level(model), repeats),
            "trim turn 30 deg": median_ms(lambda model=model, turn=turn: trim(model, turn), repeats),
            "linearise": median_ms(lin, repeats),
            "linearise + modes": median_ms(analyse, repeats),
        }  # fmt: skip
    return results


def bench_jsbsim(repeats: int) -> dict[str, dict[str, float]]:
    import jsbsim

    results = {}
    for name, (altitude_ft, kcas) in JSBSIM_CASES.items():
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        if not fdm.load_model(name):
            raise RuntimeError(f"JSBSim could not load {name}")

        def initial(fdm=fdm, altitude_ft=altitude_ft, kcas=kcas) -> None:
            fdm["ic/h-sl-ft"] = altitude_ft
            fdm["ic/vc-kts"] = kcas
            fdm["ic/gamma-deg"] = 0.0
            fdm["ic/psi-true-deg"] = 0.0
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            fdm.run()

        def do_trim(fdm=fdm) -> None:
            fdm["simulation/do_simple_trim"] = 1

        trim_ms = median_ms(do_trim, repeats, setup=initial)
        initial()
        do_trim()
        lin_repeats = max(1, repeats // 5)  # FGLinearization takes 0.1-3 s here
        lin_ms = median_ms(lambda fdm=fdm: jsbsim.FGLinearization(fdm), lin_repeats)
        results[name] = {"trim": trim_ms, "linearise": lin_ms}
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    ours = bench_ours(args.repeats)
    print(f"ours (median of {args.repeats}, ms)")
    for name, figures in ours.items():
        print(f"  {name:<8}" + "  ".join(f"{k} {v:7.2f}" for k, v in figures.items()))
    theirs = bench_jsbsim(args.repeats)
    print(f"JSBSim {__import__('jsbsim').__version__} (median, ms; trim of {args.repeats}, linearisation of "
          f"{max(1, args.repeats // 5)})")  # fmt: skip
    for name, figures in theirs.items():
        print(f"  {name:<8}" + "  ".join(f"{k} {v:7.2f}" for k, v in figures.items()))
    print("ratios ours/JSBSim (different data: our c172/f16 vs JSBSim's c172p/f16)")
    for ours_name, jsb_name in (("c172", "c172p"), ("f16", "f16")):
        if ours_name in ours:
            o, t = ours[ours_name], theirs[jsb_name]
            print(f"  {ours_name} vs {jsb_name}: trim {o['trim level'] / t['trim']:.2f}x, "
                  f"linearisation {o['linearise'] / t['linearise']:.2g}x")  # fmt: skip
    worst_trim = max(max(f["trim level"], f["trim turn 30 deg"]) for f in ours.values())
    worst_lin = max(f["linearise"] for f in ours.values())
    print(f"targets: slowest trim {worst_trim:.2f} ms (< 50 ms), slowest linearisation {worst_lin:.2f} ms "
          f"(< 100 ms)")  # fmt: skip


if __name__ == "__main__":
    main()
