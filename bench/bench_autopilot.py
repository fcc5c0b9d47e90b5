"""Benchmark and figures of our autopilot ("flightloop" law) on every library aircraft.

Run from the repo root: ``.venv/bin/python bench/bench_autopilot.py [--rate 200] [--seeds 3]``. Per
aircraft, on the nonlinear airframe (:func:`simulator.autopilot.simulate.fly`, the sim loop's order),
with altitude, heading and CAS hold engaged at the trim:

* design time (``design_gains``: three design points; cached afterwards);
* +100 ft altitude step: overshoot (ft), settling time into ±5 ft and ±2 ft (s);
* +15 deg heading change: overshoot (deg), largest bank (deg, limit 25), settling into ±0.5 deg (s);
* −5 kt CAS step: largest deviation from the new target after 20 s (kt), settling into ±1 kt (s);
* the same flight in moderate Dryden turbulence over ``--seeds`` seeds: RMS deviations of altitude
  (ft), heading (deg) and CAS (kt) once each step has settled;
* per-tick cost of the law's update with the three modes engaged (µs, median of 20000 calls).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.aircraft import available_aircraft, load_aircraft
from simulator.atmosphere import calibrated_airspeed_mps, isa
from simulator.autopilot.design import design_gains
from simulator.autopilot.flightloop_law import FlightloopLaw
from simulator.autopilot.simulate import Flight, StepChecks, fly
from simulator.messages import AutopilotRequest
from simulator.runway import Runway
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level

FT = 0.3048
KT = 1852.0 / 3600.0
STEP_S, HEADING_S, CAS_S, END_S = 1.0, 41.0, 81.0, 141.0


def _settling(t: np.ndarray, error: np.ndarray, band: float, start: float) -> float:
    """Time after ``start`` from which |error| stays within ``band`` (NaN if it never does)."""
    outside = np.nonzero(np.abs(error) > band)[0]
    if not outside.size:
        return 0.0
    if outside[-1] == len(t) - 1:
        return math.nan
    return float(t[outside[-1] + 1] - start)


def _fly(aircraft: str, rate_hz: float, turbulence: str | None, seed: int) -> tuple[Flight, dict]:
    model = load_aircraft(aircraft)
    result = trim_straight_level(model)
    dt = 1.0 / rate_hz
    law = FlightloopLaw(model, result, dt, Runway())
    steps = StepChecks(dt, STEP_S, HEADING_S, CAS_S)
    flight = fly(
        model, result.state, law, result.controls, dt, END_S, steps, turbulence=turbulence, seed=seed
    )
    return flight, steps.targets


def _figures(flight: Flight, targets: dict) -> dict[str, float]:
    t = flight.t_s
    h = (flight.h_m - targets["altitude_m"] - 100 * FT) / FT
    psi = np.degrees(flight.euler_rad[:, 2]) - 15.0
    cas = np.array(
        [calibrated_airspeed_mps(v, isa(z)) for v, z in zip(flight.tas_mps, flight.h_m, strict=True)]
    )
    cas_error = (cas - targets["cas_mps"] + 5 * KT) / KT
    a, b, c = (t >= STEP_S) & (t < HEADING_S), (t >= HEADING_S) & (t < CAS_S), t >= CAS_S
    return {
        "alt overshoot ft": float(h[a].max()),
        "alt settle 5ft s": _settling(t[a], h[a], 5.0, STEP_S),
        "alt settle 2ft s": _settling(t[a], h[a], 2.0, STEP_S),
        "hdg overshoot deg": float(psi[b].max()),
        "bank max deg": float(np.degrees(np.abs(flight.euler_rad[b, 0]).max())),
        "hdg settle 0.5deg s": _settling(t[b], psi[b], 0.5, HEADING_S),
        "cas dev after 20s kt": float(np.abs(cas_error[t >= CAS_S + 20.0]).max()),
        "cas settle 1kt s": _settling(t[c], cas_error[c], 1.0, CAS_S),
        "alt rms ft": float(np.sqrt(np.mean(h[t >= STEP_S + 30.0] ** 2))),
        "hdg rms deg": float(np.sqrt(np.mean(psi[t >= HEADING_S + 30.0] ** 2))),
        "cas rms kt": float(np.sqrt(np.mean(cas_error[t >= CAS_S + 20.0] ** 2))),
    }


def _tick_cost_us(aircraft: str, rate_hz: float) -> float:
    model = load_aircraft(aircraft)
    result = trim_straight_level(model)
    law = FlightloopLaw(model, result, 1.0 / rate_hz, Runway())
    state = state_message(model, result.state, result.controls, 0, round(1e9 / rate_hz))
    law.request(AutopilotRequest(engage=("altitude_hold", "heading_hold", "cas_hold")), state)
    times = []
    for _ in range(200):
        start = time.perf_counter_ns()
        for _ in range(100):
            law.update(state, result.controls)
        times.append((time.perf_counter_ns() - start) / 100 / 1e3)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=200.0, help="loop rate, Hz (default 200)")
    parser.add_argument("--seeds", type=int, default=3, help="turbulence seeds (default 3)")
    args = parser.parse_args()
    for aircraft in available_aircraft():
        model = load_aircraft(aircraft)
        start = time.perf_counter()
        design_gains(model)
        design_s = time.perf_counter() - start
        still = _figures(*_fly(aircraft, args.rate, None, 0))
        rough = [_figures(*_fly(aircraft, args.rate, "moderate", seed)) for seed in range(args.seeds)]
        print(f"\n{model.name} ({aircraft}) at {args.rate:g} Hz; design {design_s:.2f} s")
        print("  still air: " + ", ".join(f"{k} {v:.2f}" for k, v in still.items() if "rms" not in k))
        rms = {k: statistics.mean(r[k] for r in rough) for k in rough[0] if "rms" in k}
        print(
            f"  moderate turbulence (mean of {args.seeds} seeds): "
            + ", ".join(f"{k} {v:.2f}" for k, v in rms.items())
        )
        worst = {
            k: max(r[k] for r in rough) for k in ("alt overshoot ft", "hdg overshoot deg", "bank max deg")
        }
        print("  moderate turbulence, worst seed: " + ", ".join(f"{k} {v:.2f}" for k, v in worst.items()))
        cost_us = _tick_cost_us(aircraft, args.rate)
        print(f"  law update: {cost_us:.1f} us per tick (altitude, heading, CAS hold)")


if __name__ == "__main__":
    main()
