"""Benchmark: what a tick's State costs beside the airframe step, and the round Earth beside the flat one.

Run: ``.venv/bin/python bench/bench_state.py [--repeat 7]``. CPU time of the loop's thread
(``time.thread_time``, best of ``--repeat``), so other processes on a shared host disturb it less
than wall time would. Per aircraft (trimmed straight and level, in a 1 m/s wind): the State message
(airframe outputs with geodetic position, EAS/CAS, aerodynamic and propulsive forces and moments)
and its JSON encoding, one flat-Earth RK4 step, and one round-Earth (WGS-84) RK4 step of the same
local state. Figures, not assertions.
"""

from __future__ import annotations

import argparse
import time
import timeit

from simulator import airframe, messages, round_earth
from simulator.aircraft import load_aircraft
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level

ORIGIN = (45.0, 7.0)
DT_S = 0.002


def cpu_us(work, number: int, repeat: int) -> float:
    """Best CPU time of one call of ``work`` over ``repeat`` runs of ``number`` calls, µs."""
    return min(timeit.Timer(work, timer=time.thread_time).repeat(number=number, repeat=repeat)) / number * 1e6


def figures(key: str, repeat: int) -> tuple[float, float, float]:
    """(State + encode, flat RK4 step, round-Earth RK4 step) CPU µs of aircraft ``key`` at its trim."""
    model = load_aircraft(key)
    trim = trim_straight_level(model)
    x, u = trim.state, trim.controls
    air = airframe.AirMotion((1.0, 0.0, 0.0))
    state = cpu_us(
        lambda: messages.encode(state_message(model, x, u, 5, 2_000_000, air, ORIGIN)), 5000, repeat
    )
    flat = cpu_us(lambda: airframe.step(model, x, u, DT_S, air), 2000, repeat)
    rnd = cpu_us(
        lambda: round_earth.step_local(model, x, u, DT_S, air, origin_lat_lon_deg=ORIGIN), 1000, repeat
    )
    return state, flat, rnd


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs of each measurement (best is kept)")
    args = parser.parse_args()
    for key in ("navion", "c172", "f16"):
        state, flat, rnd = figures(key, args.repeat)
        print(
            f"{key}: State + encode {state:.1f} µs, flat RK4 step {flat:.1f} µs, "
            f"round-Earth RK4 step {rnd:.1f} µs ({rnd / flat:.1f}x the flat step)"
        )


if __name__ == "__main__":
    main()
