"""Benchmark: per-step cost of each washout algorithm, the MPC's worst-case step, perceived-error table.

Run from the repo root: ``.venv/bin/python bench/bench_cueing.py [--steps 1000] [--mpc-solver osqp]``.

1. Per-step cost (µs, median and worst) of each algorithm's ``step`` on the turbulence history at
   100 Hz, beside the trivial baseline measured in the same run (``NeutralWashout.step``: input checks
   and an empty pose command), with the ratio to it; also the safety stage (fed by the classical washout,
   and fed random full-envelope steps, where its look-ahead bounds bind every step: its worst case) and
   forward kinematics.
   The MPC is measured with each QP solver available: scipy's SLSQP always, OSQP if installed.
2. The MPC's worst-case step time (four channel QPs) over the whole standard manoeuvre set, per solver,
   against the 1 ms budget of a 60–100 Hz loop; the first step of each run (discretisation, OSQP
   set-up) is reported apart, and the 99th percentile beside the worst (the machine is shared).
3. The perceived-error table of classical, optimal and MPC (and no motion) on the standard manoeuvre
   set (take-off roll, pitch doublet, coordinated turn, turbulence), after the safety stage, on the
   Moog 6DOF2000E-class platform.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cueing.experiment import run_cueing
from cueing.kinematics import forward_kinematics
from cueing.manoeuvres import MotionHistory, standard_manoeuvres, turbulence
from cueing.metrics import score
from cueing.platform import moog_6dof2000e
from cueing.safety import SafetyStage
from cueing.washout import (
    ClassicalWashout,
    MpcParameters,
    MpcWashout,
    NeutralWashout,
    OptimalWashout,
    WashoutAlgorithm,
)


def step_times_us(
    algorithm: WashoutAlgorithm, history: MotionHistory, steps: int, state: object | None = None
) -> list[float]:
    """Wall time of each ``step`` call, µs, over the first ``steps`` samples of ``history`` (from
    ``state``, or the algorithm's initial state)."""
    state = algorithm.initial_state() if state is None else state
    f, w, dt = history.specific_force_body_mps2, history.omega_body_radps, history.dt_s
    times = []
    for k in range(min(steps, len(w))):
        start = time.perf_counter()
        algorithm.step(state, f[k], w[k], dt)
        times.append((time.perf_counter() - start) * 1e6)
    return times


def safety_times_us(history: MotionHistory, steps: int) -> tuple[list[float], list[float]]:
    """µs per safety-stage step and per forward-kinematics solve, fed by the classical washout."""
    geometry = moog_6dof2000e()
    stage = SafetyStage(geometry)
    algorithm = ClassicalWashout()
    state, safety = algorithm.initial_state(), stage.initial_state()
    f, w, dt = history.specific_force_body_mps2, history.omega_body_radps, history.dt_s
    stage_us, fk_us = [], []
    pose = np.zeros(6)
    for k in range(min(steps, len(w))):
        command = algorithm.step(state, f[k], w[k], dt).pose
        start = time.perf_counter()
        legs = stage.step(safety, command, dt)
        middle = time.perf_counter()
        pose = forward_kinematics(geometry, legs, pose)
        stage_us.append((middle - start) * 1e6)
        fk_us.append((time.perf_counter() - middle) * 1e6)
    return stage_us, fk_us


def limiting_times_us(steps: int, dt_s: float = 1 / 60) -> list[float]:
    """µs per safety-stage step fed a random full-envelope pose every step (the limiter always binds)."""
    geometry = moog_6dof2000e()
    stage = SafetyStage(geometry)
    safety = stage.initial_state()
    rng = np.random.default_rng(0)
    times = []
    for _ in range(steps):
        command = rng.uniform(-1.0, 1.0, 6) * geometry.envelope.pose_max
        start = time.perf_counter()
        stage.step(safety, command, dt_s)
        times.append((time.perf_counter() - start) * 1e6)
    return times


def mpc_solvers() -> list[str]:
    return ["slsqp"] + (["osqp"] if importlib.util.find_spec("osqp") else [])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--steps", type=int, default=1000, help="steps per per-step measurement (default 1000)"
    )
    parser.add_argument(
        "--mpc-solver",
        choices=["slsqp", "osqp"],
        default=None,
        help="solver for the table (default: osqp if installed)",
    )
    parser.add_argument(
        "--worst-case-steps", type=int, default=None, help="cap per manoeuvre for SLSQP worst case"
    )
    args = parser.parse_args()
    history = turbulence(0.01)

    print(f"1. per-step cost, turbulence at 100 Hz, {args.steps} steps (µs: median, worst; ratio of medians)")
    baseline = statistics.median(step_times_us(NeutralWashout(), history, args.steps))
    rows = [("neutral (baseline)", step_times_us(NeutralWashout(), history, args.steps))]
    rows.append(("classical", step_times_us(ClassicalWashout(), history, args.steps)))
    rows.append(("optimal", step_times_us(OptimalWashout(), history, args.steps)))
    for solver in mpc_solvers():
        steps = args.steps if solver == "osqp" else min(args.steps, 300)
        rows.append(
            (f"mpc ({solver})", step_times_us(MpcWashout(MpcParameters(solver=solver)), history, steps))
        )
    stage_us, fk_us = safety_times_us(history, args.steps)
    rows += [("safety stage", stage_us), ("safety, bounds bind", limiting_times_us(args.steps))]
    rows += [("forward kinematics", fk_us)]
    for name, times in rows:
        median = statistics.median(times)
        print(f"   {name:20s} {median:9.1f} {max(times):10.1f}   ×{median / baseline:8.1f}  (n={len(times)})")

    print("2. MPC worst-case step (4 channel QPs) over the standard manoeuvre set, budget 1000 µs")
    for solver in mpc_solvers():
        cap = args.worst_case_steps or (400 if solver == "slsqp" else 10**9)
        first, times, overruns = [], [], 0
        for manoeuvre in standard_manoeuvres():
            algorithm = MpcWashout(MpcParameters(solver=solver))
            state = algorithm.initial_state()
            run = step_times_us(algorithm, manoeuvre, cap, state)
            first.append(run[0])
            times += run[1:]
            overruns += state.budget_overruns
        worst, p99 = max(times), float(np.percentile(times, 99))
        print(
            f"   {solver:6s} worst {worst:9.1f} µs, p99 {p99:8.1f}, mean {statistics.mean(times):8.1f} µs "
            f"({len(times)} steps; first step {max(first):.0f} µs): {'within' if worst <= 1000 else 'OVER'}; "
            f"{overruns} channel solves stopped at the budget (their shifted plan flown)"
        )

    solver = args.mpc_solver or mpc_solvers()[-1]
    geometry = moog_6dof2000e()
    print(f"3. perceived-error table, {geometry.name}, after the safety stage (MPC solver: {solver})")
    header = (
        f"   {'manoeuvre':17s} {'algorithm':9s} {'pf_err':>7s} {'pw_err':>7s} {'r_f':>5s} {'r_w':>5s} "
        f"{'false f/w':>10s} {'work':>5s} {'hits':>5s} {'viol':>4s} {'delay':>6s}"
    )
    print(header)
    print(
        "   (pf_err m/s², pw_err deg/s: RMS perceived error, norm over axes; r_f/r_w: perceived correlation"
    )
    print(
        "    on the dominant axis; false cues in samples; work: stroke fraction; delay s, dominant stimulus)"
    )
    for manoeuvre in standard_manoeuvres():
        for algorithm in (
            NeutralWashout(),
            ClassicalWashout(),
            OptimalWashout(),
            MpcWashout(MpcParameters(solver=solver)),
        ):
            s = score(manoeuvre, run_cueing(manoeuvre, algorithm, geometry), geometry)
            f_axis = int(np.argmax(np.std(manoeuvre.specific_force_body_mps2, axis=0)))
            w_axis = int(np.argmax(np.std(manoeuvre.omega_body_radps, axis=0)))
            print(
                f"   {manoeuvre.name:17s} {algorithm.name:9s} {s.perceived_specific_force_error_mps2:7.3f} "
                f"{np.degrees(s.perceived_angular_rate_error_radps):7.3f} "
                f"{s.perceived_correlation_specific_force[f_axis]:5.2f} "
                f"{s.perceived_correlation_angular_rate[w_axis]:5.2f} "
                f"{int(s.false_cues_specific_force.sum()):4d}/{int(s.false_cues_angular_rate.sum()):<5d} "
                f"{s.workspace_use:5.2f} {s.limit_hits:5d} {s.envelope_violations:4d} {s.delay_s:6.2f}"
            )


if __name__ == "__main__":
    main()
