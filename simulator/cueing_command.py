"""``flightloop cueing compare`` and ``tune``: washout algorithms side by side, and their tuning.

::

    flightloop cueing compare [--log FLIGHT.mcap | --scenario FILE] --algorithms classical,optimal,mpc
                              --platform moog [--rate HZ] [--json] [--report DIR]
    flightloop cueing tune --algorithm classical --platform moog [--manoeuvres NAME,...] [--budget N]
                           [--rate HZ] [--json]
    flightloop cueing pilot [--axis roll|pitch] [--algorithms classical,...] [--platform moog]
                            [--visual-delay S] [--motion-delay S] [--seed N] [--json]

The motion: without ``--log``, the standard manoeuvre set (:func:`cueing.manoeuvres.standard_manoeuvres`:
take-off roll, pitch doublet, coordinated turn, turbulence); with ``--log``, the recorded States' specific
force and angular rate at the CG, resampled to ``--rate`` and moved to the pilot's head
(:data:`simulator.cueing_stage.DEFAULT_HEAD_FROM_CG_BODY_M`, ω̇ by central differences); with
``--scenario``, the scenario (path or shipped name) is flown first, headless and as fast as it goes
(``flightloop run SCENARIO --fast --record``, for ``--duration`` s or the scenario's own duration, 60 s
without one) into a temporary log, and that log's motion is used.

Each algorithm (built as in the sim, :func:`cueing.washout.make_algorithm`) runs through the safety
stage onto the platform (:func:`cueing.experiment.run_cueing`) and is scored
(:func:`cueing.metrics.score`). The table: RMS error of specific force and angular rate, raw and
perceived (vestibular models), the correlation on the aircraft's most excited axis, false cues, workspace
use, limit hits, delay, ``envelope_violations`` (legs outside stroke/speed/acceleration after the safety
stage: must be 0) and the wall time per step. ``--json`` prints every score per axis instead.

``--report DIR`` writes ``scores.json``, ``table.txt``, one CSV of time histories per manoeuvre and
algorithm (aircraft vs platform vs perceived, legs) and one SVG per manoeuvre (drawn with
:mod:`simulator.svg_plot`: matplotlib is not a dependency) of the most excited specific-force and
angular-rate axes, aircraft vs each platform, raw and perceived, with each algorithm's workspace use.

``tune`` minimises the perceived-error cost (:func:`cueing.tuning.tune`: threshold units, mean over the
manoeuvres; default the whole standard set) over the algorithm's tunable parameters
(:data:`cueing.tuning.KNOBS`) from its defaults, in at most ``--budget`` cost evaluations, and prints
the default and best parameters and the same table as ``compare`` for both (``envelope_violations``
must stay 0), with each manoeuvre's cost; ``--json`` prints all of it as JSON. The table's names are
the knobs' (``w_scale_roll``: one index of a field); what a scenario takes is the fields, printed last
as a ``[cueing.parameters]`` table to paste (``tuned_parameters`` in the JSON).

``pilot`` judges the algorithms by how the multimodal pilot (:mod:`pilot_models.multimodal`) flies a
roll (or pitch) disturbance-rejection task on 4/s² with them, beside no motion and one-to-one motion
(:func:`cueing.motion_benefit.judge`): per condition the identified disturbance crossover, the rule's,
phase margin, effective delay, RMS error, the pilot's gains and lead, the share of the rate the platform
gave and the safety stage's limit hits.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cueing.experiment import CueingRun, run_cueing
from cueing.manoeuvres import MotionHistory, standard_manoeuvres
from cueing.metrics import CueingScores, score
from cueing.platform import PlatformGeometry
from cueing.tuning import ALGORITHMS as TUNABLE
from cueing.tuning import threshold_cost, tune
from cueing.washout import WashoutAlgorithm, head_specific_force, make_algorithm
from pilot_models.vestibular import perceived_angular_rate, perceived_specific_force
from simulator.cueing_stage import DEFAULT_HEAD_FROM_CG_BODY_M, platform_geometry
from simulator.svg_plot import COLOURS, Frame, document

AXES = ("x", "y", "z")
MANOEUVRES = tuple(history.name for history in standard_manoeuvres(0.5))
"""The standard manoeuvre set's names."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``cueing compare``, ``cueing tune`` and their options."""
    sub = parser.add_subparsers(dest="cueing_command", required=True, metavar="SUBCOMMAND")
    tune = sub.add_parser("tune", help="tune a washout's parameters against the perceived-error metric")
    tune.add_argument("--algorithm", default="classical", help="classical or optimal (default classical)")
    tune.add_argument("--platform", default="moog", help="platform preset (default moog)")
    tune.add_argument(
        "--manoeuvres",
        default=",".join(MANOEUVRES),
        help=f"comma-separated standard manoeuvres to tune on (default all: {','.join(MANOEUVRES)})",
    )
    tune.add_argument("--budget", type=int, default=100, help="cost evaluations (default 100)")
    tune.add_argument("--rate", type=float, default=60.0, help="cueing rate, Hz (default 60, the Moog host)")
    tune.add_argument("--json", action="store_true", help="print the result as JSON")
    pilot = sub.add_parser("pilot", help="judge washout algorithms by the multimodal pilot's tracking")
    pilot.add_argument("--axis", default="roll", help="task axis: roll or pitch (default roll)")
    pilot.add_argument("--algorithms", default="classical", help="comma-separated (default classical)")
    pilot.add_argument("--platform", default="moog", help="platform preset (default moog)")
    pilot.add_argument("--visual-delay", type=float, default=None, metavar="S", help="τv, s (default 0.25)")
    pilot.add_argument("--motion-delay", type=float, default=None, metavar="S", help="τm, s (default 0.15)")
    pilot.add_argument("--seed", type=int, default=0, help="seed of the pilot's remnant (default 0)")
    pilot.add_argument(
        "--no-thresholds", action="store_true", help="the pilot feels motion without perception thresholds"
    )
    pilot.add_argument(
        "--disturbance-std", type=float, default=None, metavar="U",
        help="the task's disturbance, RMS at the element input (control units, default 0.05: attitude "
        "rates ≈ 3.8 deg/s RMS, near the rotation thresholds)",
    )  # fmt: skip
    pilot.add_argument("--json", action="store_true", help="print the results as JSON")
    compare = sub.add_parser("compare", help="run washout algorithms on the same motion and score them")
    source = compare.add_mutually_exclusive_group()
    source.add_argument("--log", metavar="FLIGHT.mcap", help="the motion of a recorded flight's States")
    source.add_argument(
        "--scenario",
        metavar="FILE",
        help="fly this scenario (path or shipped name) headless and use its motion",
    )
    compare.add_argument(
        "--duration", type=float, default=None, metavar="S",
        help="with --scenario: sim time to fly, s (default: the scenario's, or 60 s)",
    )  # fmt: skip
    compare.add_argument(
        "--algorithms",
        default="classical,optimal,mpc",
        help="comma-separated (default classical,optimal,mpc)",
    )
    compare.add_argument("--platform", default="moog", help="platform preset (default moog)")
    compare.add_argument(
        "--rate", type=float, default=60.0, help="cueing rate, Hz (default 60, the Moog host)"
    )
    compare.add_argument("--json", action="store_true", help="print every score as JSON")
    compare.add_argument(
        "--report", metavar="DIR", help="write scores, CSV time histories and SVG plots here"
    )


def history_from_log(path: str, rate_hz: float) -> MotionHistory:
    """The motion at the pilot's head of a recording's States, resampled to ``rate_hz``."""
    from recordings import dataset

    states = dataset.load(path)["state"]
    if len(states) < 3:
        raise ValueError(f"{path}: {len(states)} States; a cueing comparison needs at least 3")
    t = np.arange(states.t_s[0], states.t_s[-1], 1.0 / rate_hz)

    def resampled(field: str) -> np.ndarray:
        return np.column_stack([np.interp(t, states.t_s, states[f"{field}.{axis}"]) for axis in AXES])

    omega = resampled("omega_body_radps")
    omega_dot = np.gradient(omega, 1.0 / rate_hz, axis=0)
    f_cg = resampled("specific_force_body_mps2")
    f_head = head_specific_force(f_cg, omega, omega_dot, DEFAULT_HEAD_FROM_CG_BODY_M)
    return MotionHistory(Path(path).stem, 1.0 / rate_hz, f_head, omega)


SCENARIO_DEFAULT_DURATION_S = 60.0
"""Sim time a scenario without its own duration is flown for by ``--scenario``, s."""


def history_from_scenario(scenario: str, duration_s: float | None, rate_hz: float) -> MotionHistory:
    """Fly ``scenario`` headless, fast, into a temporary log (``flightloop run``, a process of its own on
    a free loopback port) and return the motion at the pilot's head of its States."""
    import socket
    import subprocess
    import sys
    import tempfile

    from simulator.scenario import load_scenario

    config = load_scenario(scenario).config  # a bad scenario is its one-line error, before any flight
    seconds = duration_s if duration_s is not None else (config.duration_s or SCENARIO_DEFAULT_DURATION_S)
    if not (math.isfinite(seconds) and seconds > 0.0):
        raise ValueError(f"--duration must be a positive number of seconds, got {seconds!r}")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with tempfile.TemporaryDirectory(prefix="flightloop-cueing-") as folder:
        log = Path(folder) / "scenario.mcap"
        command = [
            sys.executable, "-m", "simulator.cli", "run", scenario, "--fast", "--duration", str(seconds),
            "--record", str(log), "--bus", f"tcp/127.0.0.1:{port}", "--run", "cueing-scenario",
        ]  # fmt: skip
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise ValueError(f"--scenario {scenario}: the flight failed: {last}")
        history = history_from_log(str(log), rate_hz)
    return dataclasses.replace(history, name=Path(scenario).stem)


def _histories(args: argparse.Namespace) -> list[MotionHistory]:
    if args.scenario is not None:
        return [history_from_scenario(args.scenario, args.duration, args.rate)]
    if args.log is not None:
        return [history_from_log(args.log, args.rate)]
    return standard_manoeuvres(1.0 / args.rate)


def _algorithm_names(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ValueError("--algorithms: name at least one algorithm")
    for name in names:
        make_algorithm(name)  # ValueError naming the known ones
    return names


def _main_axis(signal: np.ndarray) -> int:
    return int(np.argmax(np.std(signal, axis=0)))


def _row(history: MotionHistory, scores: CueingScores, step_us: float) -> dict:
    f_axis = _main_axis(history.specific_force_body_mps2)
    w_axis = _main_axis(history.omega_body_radps)
    return {
        "manoeuvre": scores.manoeuvre,
        "algorithm": scores.algorithm,
        "rms_f_mps2": float(np.linalg.norm(scores.rms_specific_force_error_mps2)),
        "perceived_rms_f_mps2": scores.perceived_specific_force_error_mps2,
        "rms_omega_radps": float(np.linalg.norm(scores.rms_angular_rate_error_radps)),
        "perceived_rms_omega_radps": scores.perceived_angular_rate_error_radps,
        f"corr_f_{AXES[f_axis]}": float(scores.correlation_specific_force[f_axis]),
        f"corr_omega_{AXES[w_axis]}": float(scores.correlation_angular_rate[w_axis]),
        "false_cues": int(scores.false_cues_specific_force.sum() + scores.false_cues_angular_rate.sum()),
        "workspace_use": scores.workspace_use,
        "limit_hits": scores.limit_hits,
        "delay_s": scores.delay_s if math.isfinite(scores.delay_s) else None,  # null: none measured
        "envelope_violations": scores.envelope_violations,
        "step_us": step_us,
    }


def _delay_cell(delay_s: float | None) -> str:
    """The delay column: seconds, or a dash where none was measured (no lag within 1 s correlates)."""
    return f"{'—':>6s}" if delay_s is None else f"{delay_s:6.3f}"


def _table(rows: list[dict]) -> str:
    header = (
        f"{'manoeuvre':17s} {'algorithm':9s} {'f rms':>6s} {'f perc':>6s} {'w rms':>6s} {'w perc':>6s} "
        f"{'corr f':>9s} {'corr w':>9s} {'false':>5s} {'work':>5s} {'hits':>5s} {'delay':>6s} {'viol':>4s} "
        f"{'step':>7s}"
    )
    units = (
        f"{'':27s} {'m/s²':>6s} {'m/s²':>6s} {'rad/s':>6s} {'rad/s':>6s} {'':>9s} {'':>9s} {'cues':>5s} "
        f"{'%':>5s} {'':>5s} {'s':>6s} {'':>4s} {'µs':>7s}"
    )
    lines = [header, units]
    for r in rows:
        corr_f = next((k, v) for k, v in r.items() if k.startswith("corr_f_"))
        corr_w = next((k, v) for k, v in r.items() if k.startswith("corr_omega_"))
        lines.append(
            f"{r['manoeuvre']:17s} {r['algorithm']:9s} {r['rms_f_mps2']:6.3f} "
            f"{r['perceived_rms_f_mps2']:6.3f} {r['rms_omega_radps']:6.4f} "
            f"{r['perceived_rms_omega_radps']:6.4f} "
            f"{corr_f[0][7:]:>2s}{corr_f[1]:+7.3f} {corr_w[0][11:]:>2s}{corr_w[1]:+7.3f} "
            f"{r['false_cues']:5d} {100 * r['workspace_use']:5.1f} {r['limit_hits']:5d} "
            f"{_delay_cell(r['delay_s'])} "
            f"{r['envelope_violations']:4d} {r['step_us']:7.0f}"
        )
    return "\n".join(lines)


def _time_history_csv(path: Path, history: MotionHistory, run: CueingRun) -> None:
    dt = history.dt_s
    f_a, w_a = history.specific_force_body_mps2, history.omega_body_radps
    f_p, w_p = run.platform_specific_force_mps2, run.platform_omega_radps
    blocks = {
        "aircraft_f_{}_mps2": f_a,
        "platform_f_{}_mps2": f_p,
        "perceived_aircraft_f_{}_mps2": perceived_specific_force(f_a, dt),
        "perceived_platform_f_{}_mps2": perceived_specific_force(f_p, dt),
        "aircraft_omega_{}_radps": w_a,
        "platform_omega_{}_radps": w_p,
        "perceived_aircraft_omega_{}_radps": perceived_angular_rate(w_a, dt),
        "perceived_platform_omega_{}_radps": perceived_angular_rate(w_p, dt),
    }
    names = ["t_s"] + [name.format(axis) for name in blocks for axis in AXES]
    names += [f"leg_{i + 1}_m" for i in range(6)]
    data = np.column_stack([history.time_s, *blocks.values(), run.leg_lengths_m])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")


def _svg(history: MotionHistory, runs: list[CueingRun], workspace: list[float]) -> str:
    """Four panels (raw and perceived, specific force and angular rate on the most excited axes)."""
    dt, t = history.dt_s, history.time_s
    f_a, w_a = history.specific_force_body_mps2, history.omega_body_radps
    f_p = [r.platform_specific_force_mps2 for r in runs]
    w_p = [r.platform_omega_radps for r in runs]
    fi, wi = _main_axis(f_a), _main_axis(w_a)
    panels = [
        (f"specific force {AXES[fi]}, m/s²", f_a[:, fi], [f[:, fi] for f in f_p]),
        (
            f"perceived specific force {AXES[fi]}",
            perceived_specific_force(f_a, dt)[:, fi],
            [perceived_specific_force(f, dt)[:, fi] for f in f_p],
        ),
        (f"angular rate {AXES[wi]}, rad/s", w_a[:, wi], [w[:, wi] for w in w_p]),
        (
            f"perceived angular rate {AXES[wi]}",
            perceived_angular_rate(w_a, dt)[:, wi],
            [perceived_angular_rate(w, dt)[:, wi] for w in w_p],
        ),
    ]
    width, panel_h, left = 900, 170, 70
    title = f"{history.name}: aircraft (black) vs platform, {t[-1] + dt:.1f} s"
    legend = ", ".join(
        f'<tspan fill="{COLOURS[i % len(COLOURS)]}">{r.algorithm} (workspace {100 * w:.0f} %)</tspan>'
        for i, (r, w) in enumerate(zip(runs, workspace, strict=True))
    )
    parts = [f'<text x="{left}" y="38">{legend}</text>']
    for k, (title_k, aircraft, platforms) in enumerate(panels):
        top = 50 + k * (panel_h + 30)
        values = np.concatenate([aircraft, *platforms])
        low, high = float(np.min(values)), float(np.max(values))
        pad = 0.05 * max(high - low, 1e-6)
        frame = Frame(left, top + 14, width - left - 20, panel_h - 14, (t[0], t[-1]), (low - pad, high + pad))
        parts.append(f'<text x="{left}" y="{top + 10}">{title_k}</text>')
        parts.append(frame.border())
        parts.append(f'<text x="5" y="{frame.y0 + 10}">{high + pad:.3g}</text>')
        parts.append(f'<text x="5" y="{frame.y0 + frame.height}">{low - pad:.3g}</text>')
        parts.append(frame.polyline(t, aircraft, 'stroke="black" stroke-width="1.5"'))
        for i, platform in enumerate(platforms):
            parts.append(frame.polyline(t, platform, f'stroke="{COLOURS[i % len(COLOURS)]}"'))
    return document(width, 60 + 4 * (panel_h + 30), parts, title)


def compare(args: argparse.Namespace) -> int:
    """Run, score, print and (``--report``) write the comparison; returns the exit code."""
    _checked_rate(args.rate)
    geometry: PlatformGeometry = platform_geometry(args.platform)
    names = _algorithm_names(args.algorithms)
    report = Path(args.report) if args.report else None
    if report is not None:
        report.mkdir(parents=True, exist_ok=True)
    histories = _histories(args)
    rows, details = [], []
    for history in histories:
        runs, workspace = [], []
        for name in names:
            start = time.perf_counter()
            run = run_cueing(history, make_algorithm(name), geometry)
            step_us = (time.perf_counter() - start) / len(history.time_s) * 1e6
            scores = score(history, run, geometry)
            rows.append(_row(history, scores, step_us))
            details.append({**scores.as_dict(), "step_us": step_us})
            runs.append(run)
            workspace.append(scores.workspace_use)
            if report is not None:
                _time_history_csv(report / f"{history.name}_{name}.csv", history, run)
        if report is not None:
            (report / f"{history.name}.svg").write_text(_svg(history, runs, workspace))
    table = _table(rows)
    if args.json:
        print(json.dumps({"platform": geometry.name, "rate_hz": args.rate, "runs": details}, indent=1))
    else:
        print(f"platform {geometry.name}, cueing at {args.rate:g} Hz")
        print(table)
    if report is not None:
        (report / "table.txt").write_text(table + "\n")
        (report / "scores.json").write_text(json.dumps(details, indent=1))
        if not args.json:
            print(f"report written to {report}/ (table.txt, scores.json, CSV time histories, SVG plots)")
    return 0


def _checked_rate(rate_hz: float) -> float:
    if not (np.isfinite(rate_hz) and 1.0 <= rate_hz <= 1000.0):
        raise ValueError(f"--rate {rate_hz}: must be 1-1000 Hz")
    return rate_hz


def _scored_rows(
    histories: list[MotionHistory],
    build: Callable[[], WashoutAlgorithm],
    geometry: PlatformGeometry,
    label: str,
) -> list[dict]:
    """``compare``'s table rows of one algorithm on each history, its algorithm column set to ``label``,
    with the tuning cost of each run."""
    rows = []
    for history in histories:
        start = time.perf_counter()
        run = run_cueing(history, build(), geometry)
        step_us = (time.perf_counter() - start) / len(history.time_s) * 1e6
        scores = score(history, run, geometry)
        rows.append({**_row(history, scores, step_us), "algorithm": label, "cost": threshold_cost(scores)})
    return rows


def tune_command(args: argparse.Namespace) -> int:
    """Tune, then print the parameters and the before/after table; returns the exit code."""
    rate = _checked_rate(args.rate)
    geometry = platform_geometry(args.platform)
    if args.algorithm not in TUNABLE:
        raise ValueError(f"--algorithm {args.algorithm!r}: tunable algorithms are {', '.join(TUNABLE)}")
    names = [name.strip() for name in args.manoeuvres.split(",") if name.strip()]
    unknown = [name for name in names if name not in MANOEUVRES]
    if unknown or not names:
        raise ValueError(f"--manoeuvres {args.manoeuvres!r}: choose from {', '.join(MANOEUVRES)}")
    if args.budget < 1:
        raise ValueError(f"--budget {args.budget}: must be at least 1 evaluation")
    histories = [h for h in standard_manoeuvres(1.0 / rate) if h.name in names]
    start = time.perf_counter()
    result = tune(args.algorithm, histories, geometry, budget=args.budget)
    wall_s = time.perf_counter() - start
    _, build = TUNABLE[args.algorithm]
    rows = _scored_rows(histories, lambda: build(result.start), geometry, "default")
    rows += _scored_rows(histories, lambda: build(result.best), geometry, "tuned")
    default, best = result.values(result.start), result.values(result.best)
    if args.json:
        out = {
            "platform": geometry.name, "rate_hz": rate, "algorithm": args.algorithm, "manoeuvres": names,
            "evaluations": result.evaluations, "wall_s": wall_s, "default": default, "tuned": best,
            "default_cost": result.start_cost, "tuned_cost": result.best_cost, "runs": rows,
            "tuned_parameters": result.fields(result.best),
        }  # fmt: skip
        print(json.dumps(out, indent=1))
        return 0
    print(
        f"platform {geometry.name}, cueing at {rate:g} Hz: {args.algorithm} tuned on {', '.join(names)}, "
        f"{result.evaluations} evaluations in {wall_s:.0f} s"
    )
    print(f"{'parameter (SI)':24s} {'default':>10s} {'tuned':>10s}")
    for name, value in default.items():
        print(f"{name:24s} {value:10.4g} {best[name]:10.4g}")
    print(
        f"perceived-error cost (threshold units, mean over the manoeuvres): default {result.start_cost:.3f}, "
        f"tuned {result.best_cost:.3f} ({100 * (result.best_cost / result.start_cost - 1):+.1f} %)"
    )
    print(_table(rows))
    print("for a scenario (the tuned fields, whole):\n[cueing.parameters]")
    for name, value in result.fields(result.best).items():
        print(f"{name} = {json.dumps(value)}")
    print(
        "cost per manoeuvre: " + ", ".join(f"{r['manoeuvre']} {r['algorithm']} {r['cost']:.3f}" for r in rows)
    )
    return 0


def pilot_command(args: argparse.Namespace) -> int:
    """Fly the multimodal pilot's task with each motion condition and print the table (or JSON)."""
    from cueing import motion_benefit
    from pilot_models import forcing, multimodal

    delays = {"--visual-delay": args.visual_delay, "--motion-delay": args.motion_delay}
    for option, value in delays.items():
        if value is not None and not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise ValueError(f"{option} {value}: must be 0-1 s")
    std = motion_benefit.DEFAULT_DISTURBANCE_STD if args.disturbance_std is None else args.disturbance_std
    if not (math.isfinite(std) and 0.0 < std <= 1.0):
        raise ValueError(f"--disturbance-std {std}: must be above 0 and at most 1 (control units)")
    results = motion_benefit.judge(
        tuple(_algorithm_names(args.algorithms)),
        platform_geometry(args.platform),
        args.axis,
        seed=args.seed,
        visual_delay_s=multimodal.VISUAL_DELAY_S if args.visual_delay is None else args.visual_delay,
        motion_delay_s=multimodal.MOTION_DELAY_S if args.motion_delay is None else args.motion_delay,
        disturbance=forcing.disturbance_forcing(seed=1, std=std),
        thresholds=not args.no_thresholds,
    )
    if args.json:
        print(json.dumps([motion_benefit.as_dict(r) for r in results], indent=1))
        return 0
    print(
        f"multimodal pilot, {args.axis} disturbance task on {motion_benefit.DEFAULT_ELEMENT_GAIN:g}/s² "
        f"(disturbance {std:g} RMS), platform {args.platform}, "
        f"{'no perception thresholds' if args.no_thresholds else 'rotation perception threshold'}"
    )
    print(motion_benefit.table(results))
    return 0


def run(args: argparse.Namespace) -> int:
    """Entry point of ``flightloop cueing``."""
    commands = {"tune": tune_command, "pilot": pilot_command}
    return commands.get(args.cueing_command, compare)(args)
