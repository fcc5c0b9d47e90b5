"""Benchmark: the LQR and NDI laws on every library aircraft — design time, per-tick cost, step responses.

Run from the repo root: ``.venv/bin/python bench/bench_control_design.py [--rate 500] [--repeats 2000]``.
Prints, per aircraft:

* design time: the LQR gain schedule (3 trims × 5 designs, with margins) and the NDI law's setup;
* per-tick cost of each law's ``update`` (median over ``--repeats`` ticks, µs) beside the baseline of
  one RK4 airframe step of the same aircraft, and the ratio;
* the LQR design: closed-loop modes of the SAS designs at the trim and the smallest implemented
  loop-at-input margins over all designs and schedule points (at the ``--rate`` step);
* step responses on the nonlinear airframe at ``--rate``: LQR ``attitude_hold`` 30° bank and +2° pitch,
  NDI 30° bank and +3° flight path (rise 10–90 % s, overshoot % of the step, settling to within 5 % s,
  and for the NDI the largest deviation from its reference model, deg);
* 30 s of moderate Dryden turbulence (seed 7): RMS bank, pitch (from trim) and sideslip (deg) and
  airspeed (m/s) hands-off, under LQR ``attitude_hold`` and under NDI ``attitude`` + ``airspeed``.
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

from simulator import airframe
from simulator.aircraft import available_aircraft, load_aircraft
from simulator.autopilot import lqr, ndi
from simulator.autopilot.simulate import fly
from simulator.messages import AutopilotRequest
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level


def step_figures(t: np.ndarray, y: np.ndarray, start_s: float, y0: float, y1: float) -> dict[str, float]:
    """Rise time 10–90 % (s), overshoot (% of the step) and settling time to within 5 % (s) of a step
    from ``y0`` to ``y1`` commanded at ``start_s``."""
    after = t >= start_s
    t, y = t[after] - start_s, (y[after] - y0) / (y1 - y0)
    rise = t[np.argmax(y >= 0.9)] - t[np.argmax(y >= 0.1)]
    outside = np.nonzero(np.abs(y - 1.0) > 0.05)[0]
    settle = (
        t[outside[-1] + 1]
        if outside.size and outside[-1] + 1 < t.size
        else (0.0 if not outside.size else math.inf)
    )
    return {
        "rise_s": float(rise),
        "overshoot_pct": float(max(0.0, 100.0 * (y.max() - 1.0))),
        "settle_s": float(settle),
    }


def per_tick_us(fn, repeats: int) -> float:
    """Median wall time of ``fn()`` in blocks of 100 calls, µs per call."""
    blocks = []
    for _ in range(max(repeats // 100, 1)):
        start = time.perf_counter()
        for _ in range(100):
            fn()
        blocks.append((time.perf_counter() - start) / 100)
    return 1e6 * statistics.median(blocks)


def bench(name: str, dt: float, repeats: int) -> None:
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    print(
        f"\n== {name} (trim {trim.state[3]:.1f} m/s body u, {-trim.state[2]:.0f} m; law step {1e3 * dt:g} ms)"
    )

    start = time.perf_counter()
    schedule = lqr.design_schedule(model, trim, dt)
    lqr_design_s = time.perf_counter() - start
    start = time.perf_counter()
    ndi.NdiLaw(model, trim, dt)._linearise(trim.state)
    ndi_design_s = time.perf_counter() - start
    print(f"design: LQR schedule {1e3 * lqr_design_s:.0f} ms ({len(schedule)} trims), "
          f"NDI {1e3 * ndi_design_s:.1f} ms")  # fmt: skip

    state = state_message(model, trim.state, trim.controls, 0, round(dt * 1e9))
    x, controls = trim.state, trim.controls
    step_us = per_tick_us(lambda: airframe.step(model, x, controls, dt), repeats)
    laws = {
        "lqr attitude_hold": (lqr.LqrLaw(model, trim, dt, schedule=schedule), ("attitude_hold",)),
        "ndi flight_path+airspeed": (ndi.NdiLaw(model, trim, dt), ("flight_path", "airspeed")),
    }
    for label, (law, modes) in laws.items():
        law.request(AutopilotRequest(engage=modes), state)
        cost = per_tick_us(lambda law=law: law.update(state, controls), repeats)
        print(f"per tick: {label:26s} {cost:7.1f} us   airframe RK4 step {step_us:6.1f} us   "
              f"ratio {cost / step_us:.2f}")  # fmt: skip

    middle = min(schedule, key=lambda p: abs(p.tas_mps - math.hypot(*trim.state[3:6])))
    for design_name in ("lon_sas", "lat_sas"):
        d = middle.designs[design_name]
        text = ", ".join(
            f"{m['name']} {m['eigenvalue'][0]:.2f}{m['eigenvalue'][1]:+.2f}j (zeta {m['damping_ratio']:.2f})"
            for m in lqr._mode_list(d)
        )
        print(f"LQR {design_name} closed loop: {text}")
    worst = min(
        ((m, p.tas_mps, n) for p in schedule for n, d in p.designs.items() for m in d.margins_implemented),
        key=lambda item: item[0].phase_deg,
    )
    worst_gm = min(
        ((m, p.tas_mps, n) for p in schedule for n, d in p.designs.items() for m in d.margins_implemented),
        key=lambda item: item[0].gain_db,
    )
    m, v, n = worst
    print(f"LQR implemented margins: least phase {m.phase_deg:.1f} deg ({n}/{m.input} at {v:.0f} m/s, "
          f"crossover {m.crossover_radps:.2f} rad/s); least gain {worst_gm[0].gain_db:.1f} dB "
          f"({worst_gm[2]}/{worst_gm[0].input} at {worst_gm[1]:.0f} m/s)")  # fmt: skip

    seconds = 20.0
    bank, pitch = math.radians(30.0), trim.theta_rad + math.radians(2.0)

    def lqr_law() -> lqr.LqrLaw:
        return lqr.LqrLaw(model, trim, dt, schedule=schedule)

    for label, law, modes, targets in (
        ("LQR bank 30 deg", lqr_law(), ("attitude_hold",), {"bank_rad": bank}),
        ("LQR pitch +2 deg", lqr_law(), ("attitude_hold",), {"pitch_rad": pitch}),
        ("NDI bank 30 deg", ndi.NdiLaw(model, trim, dt), ("attitude",), {"bank_rad": bank}),
        ("NDI path +3 deg", ndi.NdiLaw(model, trim, dt), ("flight_path", "airspeed"),
         {"flight_path_rad": math.radians(3.0)}),
    ):  # fmt: skip
        refs: list[dict[str, float]] = []
        at = round(1.0 / dt)

        def event(tick, st, law, modes=modes, targets=targets, refs=refs, at=at) -> None:
            if tick == 0:
                law.request(AutopilotRequest(engage=modes), st)
            elif tick == at:
                law.request(AutopilotRequest(targets=targets), st)
            if hasattr(law, "reference"):
                refs.append(law.reference())

        flight = fly(model, trim.state, law, trim.controls, dt, seconds, event)
        if "bank_rad" in targets:
            y, y0, y1, key = flight.euler_rad[:, 0], 0.0, bank, "bank_rad"
        elif "pitch_rad" in targets:
            y, y0, y1, key = flight.euler_rad[:, 1], trim.theta_rad, pitch, "pitch_rad"
        else:
            y, y0, y1, key = flight.air_rad[:, 2], 0.0, math.radians(3.0), "flight_path_rad"
        figures = step_figures(flight.t_s, y, 1.0, y0, y1)
        extra = ""
        if refs:
            reference = np.array([r[key] for r in refs])
            extra = f"  max |y - reference| {math.degrees(np.abs(y - reference).max()):.2f} deg"
        rise, overshoot, settle = figures["rise_s"], figures["overshoot_pct"], figures["settle_s"]
        figures_text = f"rise {rise:5.2f} s  overshoot {overshoot:5.1f} %  settle(5%) {settle:5.2f} s"
        print(f"step {label:17s} {figures_text}{extra}")

    def rms(a: np.ndarray) -> float:
        return float(np.sqrt(np.mean(a * a)))

    for label, law, modes in (
        ("hands off", lqr_law(), ()),
        ("LQR attitude_hold", lqr_law(), ("attitude_hold",)),
        ("NDI attitude+airspeed", ndi.NdiLaw(model, trim, dt), ("attitude", "airspeed")),
    ):

        def engage(tick, st, law, modes=modes) -> None:
            if tick == 0 and modes:
                law.request(AutopilotRequest(engage=modes), st)

        try:
            f = fly(model, trim.state, law, trim.controls, dt, 30.0, engage, turbulence="moderate", seed=7)
        except ValueError as error:
            print(f"turbulence {label}: {error}")
            continue
        print(f"moderate turbulence, {label:22s} RMS bank {math.degrees(rms(f.euler_rad[:, 0])):5.2f} deg  "
              f"pitch {math.degrees(rms(f.euler_rad[:, 1] - trim.theta_rad)):5.2f} deg  "
              f"sideslip {math.degrees(rms(f.air_rad[:, 1])):5.2f} deg  "
              f"airspeed {rms(f.tas_mps - np.mean(f.tas_mps)):5.2f} m/s")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=500.0, help="the loop rate the laws run at, Hz")
    parser.add_argument("--repeats", type=int, default=2000, help="ticks timed per law")
    parser.add_argument("--aircraft", default=",".join(available_aircraft()), help="comma-separated keys")
    args = parser.parse_args()
    if not args.rate > 0.0:
        parser.error(f"--rate must be positive, got {args.rate}")
    for name in args.aircraft.split(","):
        bench(name, 1.0 / args.rate, args.repeats)


if __name__ == "__main__":
    main()
