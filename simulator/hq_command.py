"""``flightloop hq AIRCRAFT``: handling-qualities prediction from the aircraft's own linearisation.

The flight-condition options are those of ``flightloop trim`` (SI). The aircraft is trimmed and
linearised (stability axes) and the criteria of :mod:`pilot_models.handling_qualities` are applied to:

* pitch: θ per pitch command, where the pitch command is −δe (the elevator is positive trailing edge
  down, so a nose-up command is −δe: the criteria want the positive sense), from the longitudinal set at
  constant speed (V removed: the short-term response the criteria were built on, phugoid suppressed),
  with the model's own longitudinal states (actuator, engine) kept;
* roll: φ per roll command −δa (positive aileron rolls left) from the lateral-directional set.

Criteria: Neal–Smith (at ``--ns-bandwidth``, default 3.5 rad/s), bandwidth and phase delay
(MIL-STD-1797A, pitch with the Category C boundaries, roll figures without a Level: the references carry
no roll boundaries), Smith–Geddes; each with its Level and Cooper–Harper range. ``--json`` prints every
figure with its unit. ``--plot DIR`` writes ``neal_smith.svg``, ``bandwidth.svg`` and
``smith_geddes.svg``: the criterion charts with their Level boundaries and the aircraft's point.

A deliberately degraded aircraft: ``--added-delay S`` adds a pure time delay to the pitch and roll
responses; ``--sp-damping-scale K`` scales the short-period damping ratio by K at the same natural
frequency (the eigenvalue pair of the short-term model moved, eigenvectors kept: A' = V Λ' V⁻¹).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pilot_models import handling_qualities as hq
from simulator.flaps import describe
from simulator.linearise import LinearModel, linearise
from simulator.svg_plot import COLOURS, Frame, document
from simulator.trim import describe_condition, trim
from simulator.trim_command import (
    add_condition_arguments,
    aircraft_figures,
    condition_figures,
    figure,
    model_and_condition,
)


def _non_negative(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number ≥ 0, not {text}")
    return value


def _positive(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, not {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flightloop hq``."""
    parser.description = (
        "Predict handling qualities of an aircraft at a trim from its linearisation: Neal–Smith, bandwidth "
        "and phase delay, Smith–Geddes, with Level and Cooper–Harper range. Options are SI."
    )
    add_condition_arguments(parser)
    parser.add_argument(
        "--plot", metavar="DIR", help="write the criterion charts (SVG) with the aircraft's point"
    )
    parser.add_argument(
        "--added-delay",
        type=_non_negative,
        default=0.0,
        metavar="S",
        help="pure time delay added to the pitch and roll responses, s (default 0)",
    )
    parser.add_argument(
        "--sp-damping-scale",
        type=_positive,
        default=1.0,
        metavar="K",
        help="scale the short-period damping ratio by K, same frequency (default 1)",
    )
    parser.add_argument("--ns-bandwidth", type=_positive, default=3.5, metavar="RADPS",
                        help="Neal–Smith bandwidth, rad/s (default 3.5: fighters, Category A)")  # fmt: skip


@dataclass(frozen=True)
class Responses:
    """What the criteria see: the pitch and roll transfer functions (rad/rad, positive sense, s in 1/s),
    the added delay (s) and the short period (ωn rad/s, ζ) of the short-term model as analysed."""

    pitch: tuple[np.ndarray, np.ndarray]
    roll: tuple[np.ndarray, np.ndarray]
    delay_s: float
    short_period_rad_s: float
    short_period_zeta: float


def short_term_pitch(lin: LinearModel) -> LinearModel:
    """The longitudinal set at constant speed (V removed) with the elevator as its only input."""
    lon = lin.longitudinal()
    return lon.subset([s for s in lon.states if s != "V"], ["elevator"])


def scale_short_period_damping(model: LinearModel, scale: float) -> tuple[LinearModel, complex]:
    """``model`` with the damping ratio of its fastest oscillatory eigenvalue pair (the short period of
    a short-term pitch model) scaled by ``scale`` at the same natural frequency, and the new eigenvalue
    (Im > 0). ValueError if there is no such pair or the damping would reach 1 (the pair would split)."""
    values, vectors = np.linalg.eig(model.a)
    pairs = [k for k in range(len(values)) if values[k].imag > 1e-9]
    if not pairs:
        raise ValueError("no oscillatory short period in the short-term pitch model (its roots are real)")
    k = max(pairs, key=lambda i: abs(values[i]))
    omega, zeta = abs(values[k]), -values[k].real / abs(values[k])
    new_zeta = scale * zeta
    if scale == 1.0:
        return model, complex(values[k])
    if not -1 < new_zeta < 1:
        raise ValueError(
            f"--sp-damping-scale {scale:g}: short-period damping {zeta:.3f} would become {new_zeta:.3f}; "
            "keep it inside (−1, 1)"
        )
    new = complex(-new_zeta * omega, omega * math.sqrt(1 - new_zeta**2))
    conjugate = int(np.argmin(np.abs(values - np.conj(values[k]))))
    moved = values.copy()
    moved[k], moved[conjugate] = new, np.conj(new)
    a = (vectors @ np.diag(moved) @ np.linalg.inv(vectors)).real
    return dataclasses.replace(model, a=a), new


def responses(lin: LinearModel, added_delay_s: float = 0.0, sp_damping_scale: float = 1.0) -> Responses:
    """The pitch and roll responses of a stability-axis linear model for the criteria (module doc)."""
    pitch_model, sp = scale_short_period_damping(short_term_pitch(lin), sp_damping_scale)
    pitch = pitch_model.transfer_function("theta", "elevator")
    roll = lin.lateral().transfer_function("phi", "aileron")
    return Responses(
        (-np.asarray(pitch.num), np.asarray(pitch.den)),
        (-np.asarray(roll.num), np.asarray(roll.den)),
        added_delay_s,
        abs(sp),
        -sp.real / abs(sp),
    )


@dataclass(frozen=True)
class Prediction:
    """The criteria's results; Neal–Smith is a one-line reason where no pilot compensation exists."""

    neal_smith: hq.NealSmith | str
    ns_bandwidth_rad_s: float
    pitch_bandwidth: hq.Bandwidth
    roll_bandwidth: hq.Bandwidth | str
    smith_geddes: hq.SmithGeddes


def predict(r: Responses, ns_bandwidth_rad_s: float = 3.5) -> Prediction:
    """Apply the criteria to the responses."""
    try:
        ns: hq.NealSmith | str = hq.neal_smith(r.pitch, r.delay_s, ns_bandwidth_rad_s)
    except ValueError as error:
        ns = str(error)
    try:
        roll: hq.Bandwidth | str = hq.bandwidth(r.roll, r.delay_s)
    except ValueError as error:
        roll = str(error).replace("pitch", "roll")
    return Prediction(
        ns, ns_bandwidth_rad_s, hq.bandwidth(r.pitch, r.delay_s), roll, hq.smith_geddes(r.pitch, r.delay_s)
    )


def _cooper_harper(level: int | None) -> dict | None:
    if level is None:
        return None
    low, high = hq.COOPER_HARPER_BY_LEVEL[level]
    return {"min": low, "max": high, "unit": "Cooper–Harper rating"}


def _bandwidth_json(b: hq.Bandwidth | str, with_level: bool) -> dict:
    if isinstance(b, str):
        return {"error": b}
    return {
        "bandwidth": figure(b.bandwidth_rad_s, "rad/s"),
        "limited_by": b.limited_by,
        "omega_180": None if b.omega_180_rad_s is None else figure(b.omega_180_rad_s, "rad/s"),
        "phase_delay": figure(b.phase_delay_s, "s"),
        "level": b.level if with_level else None,
        "cooper_harper": _cooper_harper(b.level if with_level else None),
        **({"boundaries": {"bandwidth_min": figure(list(hq.BANDWIDTH_LIMITS_RAD_S), "rad/s"),
                           "phase_delay_max": figure(list(hq.PHASE_DELAY_LIMITS_S), "s"),
                           "category": "C"}} if with_level
           else {"note": "no roll bandwidth boundaries in the references: figures only"}),
    }  # fmt: skip


def prediction_json(p: Prediction) -> dict:
    """The criteria as JSON figures with units."""
    ns = p.neal_smith
    if isinstance(ns, str):
        ns_json: dict = {"bandwidth": figure(p.ns_bandwidth_rad_s, "rad/s"), "error": ns, "level": None}
    else:
        ns_json = {
            "bandwidth": figure(p.ns_bandwidth_rad_s, "rad/s"),
            "pilot_gain": figure(ns.gain, "rad/rad"),
            "pilot_lead": figure(ns.lead_s, "s"),
            "pilot_lag": figure(ns.lag_s, "s"),
            "pilot_delay": figure(hq.PILOT_DELAY_S, "s"),
            "compensation": figure(ns.compensation_deg, "deg"),
            "resonant_peak": figure(ns.resonant_peak_db, "dB"),
            "droop": figure(ns.droop_db, "dB"),
            "level": ns.level,
            "cooper_harper": _cooper_harper(ns.level),
        }
    sg = p.smith_geddes
    return {
        "neal_smith": ns_json,
        "bandwidth_pitch": _bandwidth_json(p.pitch_bandwidth, True),
        "bandwidth_roll": _bandwidth_json(p.roll_bandwidth, False),
        "smith_geddes": {
            "slope": figure(sg.slope_db_per_octave, "dB/octave"),
            "criterion_frequency": figure(sg.criterion_frequency_rad_s, "rad/s"),
            "phase": figure(sg.phase_deg, "deg"),
            "level": sg.level,
            "cooper_harper": _cooper_harper(sg.level),
            "average_cooper_harper": figure(sg.average_cooper_harper, "Cooper–Harper rating"),
        },
        "worst_level": max(levels(p)),
    }


def levels(p: Prediction) -> list[int]:
    """The Level of each pitch criterion (3 for Neal–Smith without a pilot compensation)."""
    ns = 3 if isinstance(p.neal_smith, str) else p.neal_smith.level
    return [ns, p.pitch_bandwidth.level, p.smith_geddes.level]


def _lines(p: Prediction) -> list[str]:
    def ch(level: int) -> str:
        low, high = hq.COOPER_HARPER_BY_LEVEL[level]
        return f"Level {level}  (Cooper–Harper {low:g}–{high:g})"

    ns = p.neal_smith
    lines = [f"Neal–Smith at {p.ns_bandwidth_rad_s:g} rad/s (pilot delay {hq.PILOT_DELAY_S:g} s)"]
    if isinstance(ns, str):
        lines.append(f"  {ns}: Level 3")
    else:
        lines += [
            f"  pilot gain {ns.gain:.4g} rad/rad, lead {ns.lead_s:.4g} s, lag {ns.lag_s:.4g} s",
            f"  compensation {ns.compensation_deg:8.2f} deg   resonant peak {ns.resonant_peak_db:7.2f} dB   "
            f"droop {ns.droop_db:5.2f} dB",
            f"  {ch(ns.level)}",
        ]
    b = p.pitch_bandwidth
    w180 = "none" if b.omega_180_rad_s is None else f"{b.omega_180_rad_s:.3f} rad/s"
    lines += [
        "Bandwidth and phase delay, pitch (MIL-STD-1797A, Category C boundaries)",
        f"  bandwidth {b.bandwidth_rad_s:.3f} rad/s ({b.limited_by}-limited)   w180 {w180}   "
        f"phase delay {b.phase_delay_s:.4f} s",
        f"  {ch(b.level)}",
    ]
    r = p.roll_bandwidth
    lines.append("Bandwidth and phase delay, roll (figures only: no boundaries in the references)")
    if isinstance(r, str):
        lines.append(f"  {r}")
    else:
        lines.append(f"  bandwidth {r.bandwidth_rad_s:.3f} rad/s ({r.limited_by}-limited)   "
                     f"phase delay {r.phase_delay_s:.4f} s")  # fmt: skip
    sg = p.smith_geddes
    lines += [
        "Smith–Geddes",
        f"  slope {sg.slope_db_per_octave:.2f} dB/octave   criterion frequency "
        f"{sg.criterion_frequency_rad_s:.3f} rad/s   phase {sg.phase_deg:.1f} deg",
        f"  {ch(sg.level)}; average Cooper–Harper {sg.average_cooper_harper:.1f}",
        f"Worst Level {max(levels(p))}",
    ]
    return lines


# --- charts --------------------------------------------------------------------------------------------

_W, _H = 640, 480
_LEVEL_FILL = {1: "#e8f5e9", 2: "#fff8e1", 3: "#ffebee"}


def _frame(x_limits: tuple[float, float], y_limits: tuple[float, float]) -> Frame:
    return Frame(80, 40, _W - 110, _H - 100, x_limits, y_limits)


def neal_smith_svg(p: Prediction, label: str) -> str:
    """The Neal–Smith chart (compensation vs resonant peak) with its boundaries and the point."""
    f = _frame((-40.0, 100.0), (-20.0, 20.0))
    parts = f.axes(list(range(-40, 101, 20)), list(range(-20, 21, 5)), "pilot compensation, deg",
                   "closed-loop resonant peak, dB")  # fmt: skip
    x = np.linspace(-30.0, 100.0, 131)
    level_1 = np.array([hq.neal_smith_boundary(1, v) for v in x])
    parts.append(f.polyline(np.concatenate([[-30.0], x]), np.concatenate([[-20.0], level_1]),
                            'class="boundary" stroke="black" stroke-width="2"'))  # fmt: skip
    x2 = np.linspace(-40.0, 100.0, 141)
    dashed = 'class="boundary" stroke="black" stroke-width="2" stroke-dasharray="6,3"'
    parts.append(f.polyline(x2, np.array([hq.neal_smith_boundary(2, v) for v in x2]), dashed))
    parts += [f.label(0, -12, "Level 1"), f.label(45, 5, "Level 2"), f.label(40, 16, "Level 3")]
    ns = p.neal_smith
    if isinstance(ns, str):
        parts.append(
            f.label(
                -35, 18, f"{label}: no lead/lag meets −90°, ≤ 3 dB droop and stability: Level 3", COLOURS[0]
            )
        )
    else:
        parts += f.point(ns.compensation_deg, ns.resonant_peak_db, f"{label}: Level {ns.level}")
    return document(_W, _H, parts, f"Neal–Smith, ωBW = {p.ns_bandwidth_rad_s:g} rad/s, pilot delay 0.3 s")


def bandwidth_svg(p: Prediction, label: str) -> str:
    """The bandwidth vs phase delay chart (pitch, Category C boundaries) with the point."""
    b = p.pitch_bandwidth
    x_high = max(10.0, math.ceil(b.bandwidth_rad_s * 1.1))
    y_high = max(0.3, math.ceil(b.phase_delay_s * 11) / 10)
    f = _frame((0.0, x_high), (0.0, y_high))
    x_ticks = [float(v) for v in np.linspace(0, x_high, 6)]
    y_ticks = [round(float(v), 2) for v in np.arange(0, y_high + 1e-9, 0.05)]
    parts = f.axes(x_ticks, y_ticks, "pitch bandwidth ωBW, rad/s", "phase delay τp, s")
    for level in (2, 1):
        w_min, tau_max = hq.BANDWIDTH_LIMITS_RAD_S[level - 1], hq.PHASE_DELAY_LIMITS_S[level - 1]
        style = 'class="boundary" stroke="black" stroke-width="2"' + (
            ' stroke-dasharray="6,3"' * (level == 2)
        )
        parts.append(
            f.polyline(np.array([w_min, w_min, x_high]), np.array([y_high, tau_max, tau_max]), style)
        )
        parts.append(f.label(w_min + 0.2, tau_max - 0.01, f"Level {level}"))
    parts.append(f.label(0.2, y_high * 0.95, "Level 3"))
    parts += f.point(b.bandwidth_rad_s, b.phase_delay_s, f"{label}: Level {b.level}")
    return document(_W, _H, parts, "Bandwidth and phase delay, pitch (MIL-STD-1797A, Category C)")


def smith_geddes_svg(p: Prediction, label: str) -> str:
    """Smith–Geddes: average Cooper–Harper against the phase at ωc, the Level limits and the point."""
    sg = p.smith_geddes
    x_low = min(-260.0, math.floor(sg.phase_deg / 20) * 20 - 20)
    f = _frame((x_low, -60.0), (1.0, 10.0))
    x_ticks = [float(v) for v in np.arange(x_low, -59, 20)]
    x_label = "phase of θ/δ at the criterion frequency ωc, deg"
    parts = f.axes(x_ticks, list(range(1, 11)), x_label, "average Cooper–Harper rating")
    ch = np.array(hq.SMITH_GEDDES_CH)
    x = np.linspace(x_low, -60.0, 200)
    parts.append(f.polyline(x, np.interp(x, *ch.T), 'class="boundary" stroke="black" stroke-width="2"'))
    limits = (*hq.SMITH_GEDDES_LEVEL_LIMITS_DEG, -180.0)
    for limit, text in zip(limits, ("Level 1 | 2", "Level 2 | 3", "type III"), strict=True):
        parts.append(f.polyline(np.array([limit, limit]), np.array([1.0, 10.0]),
                                'class="boundary" stroke="#555" stroke-dasharray="6,3"'))  # fmt: skip
        if text == "type III":  # the PIO-prone side, left of −180°, clear of the Level 2 | 3 line's label
            parts.append(f.label(limit - 2, 9.6, text, anchor="end"))
        else:
            parts.append(f.label(limit + 2, 9.6, text))
    parts += f.point(sg.phase_deg, sg.average_cooper_harper, f"{label}: Level {sg.level}")
    return document(_W, _H, parts, f"Smith–Geddes: ωc = {sg.criterion_frequency_rad_s:.2f} rad/s")


def write_charts(p: Prediction, directory: Path, label: str) -> list[Path]:
    """Write the three criterion charts into ``directory`` (created if missing); their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in (("neal_smith", neal_smith_svg), ("bandwidth", bandwidth_svg),
                       ("smith_geddes", smith_geddes_svg)):  # fmt: skip
        path = directory / f"{name}.svg"
        path.write_text(draw(p, label))
        paths.append(path)
    return paths


def run(args: argparse.Namespace) -> int:
    """Trim, linearise, apply the criteria, print (and plot); errors are ValueErrors (exit 2)."""
    model, condition = model_and_condition(args)
    result = trim(model, condition)
    lin = linearise(model, result, "stability")
    r = responses(lin, args.added_delay, args.sp_damping_scale)
    p = predict(r, args.ns_bandwidth)
    degraded = args.added_delay > 0 or args.sp_damping_scale != 1.0
    label = model.key + (" degraded" if degraded else "")
    paths = write_charts(p, Path(args.plot), label) if args.plot else []
    if args.json:
        print(json.dumps({
            **aircraft_figures(model),
            "condition": condition_figures(condition),
            "trim": {"alpha": figure(result.alpha_rad, "rad"),
                     "elevator": figure(result.controls.elevator_rad, "rad"),
                     "throttle": figure(result.controls.throttle, "1")},
            "degradation": {"added_delay": figure(args.added_delay, "s"),
                            "sp_damping_scale": figure(args.sp_damping_scale, "1")},
            "short_period": {"natural_frequency": figure(r.short_period_rad_s, "rad/s"),
                             "damping_ratio": figure(r.short_period_zeta, "1")},
            "pitch_response": {"num": r.pitch[0].tolist(), "den": r.pitch[1].tolist(), "unit": "rad/rad",
                               "s_unit": "1/s", "input": "pitch command = -elevator",
                               "set": "longitudinal at constant speed"},
            "roll_response": {"num": r.roll[0].tolist(), "den": r.roll[1].tolist(), "unit": "rad/rad",
                              "s_unit": "1/s", "input": "roll command = -aileron"},
            **prediction_json(p),
            "plots": [str(path) for path in paths],
        }, indent=1))  # fmt: skip
        return 0
    print(f"{describe(model)} ({model.key}): {describe_condition(condition)}")
    extra = f"; degraded: added delay {args.added_delay:g} s, damping × {args.sp_damping_scale:g}"
    print(
        f"short period {r.short_period_rad_s:.3f} rad/s, damping {r.short_period_zeta:.3f}" + extra * degraded
    )
    print("\n".join(_lines(p)))
    if paths:
        print("charts: " + ", ".join(str(path) for path in paths))
    return 0
