"""Benchmark: how the hand-flown ILS lands the C172 (``c172-landing`` flown by ``ils-landing``).

Run from the repo root: ``.venv/bin/python bench/bench_landing.py [--seeds 11-20] [--rate 200]
[--duration 90] [--pilot ils-landing]`` (``--pilot``: another script, e.g. a variant of the landing's
power). Flies the scenario fast, in process, on a loopback Zenoh session: in still air, in its light
turbulence once per seed, and in still air with 10 kt of crosswind from the right (and 6 kt
of headwind, at 20 ft). Prints every touchdown Event (sink, where on the runway, attitude, the nose's
angle to the runway), the first touchdowns' sink range and median, how many landings bounced, any
crash, and where the aircraft stopped. A landing bounced when a wheel touched down twice (it left the
ground after touching). Figures, not timings: the suite's landing tests fly the same
runs (tests/simulator/test_manoeuvre_scripts.py).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator import bus, messages
from simulator.scenario import load_scenario
from simulator.sim_node import SimConfig
from simulator.wind import LogarithmicShear
from tests.helpers import fly_and_collect, free_port

CROSSWIND_W20_NED_MPS = (-3.0, -5.14, 0.0)
"""10 kt from the right and 6 kt of headwind at 20 ft on runway 36 (the wind's velocity, NED)."""


def _fly(session, config: SimConfig) -> tuple[list[messages.Event], messages.State | None]:
    """The run's Events and its last State."""
    _, got = fly_and_collect(session, config, {"state": messages.State, "events": messages.Event})
    return got["events"], (got["state"][-1] if got["state"] else None)


def _report(label: str, events: list[messages.Event], last: messages.State | None) -> float | None:
    """Print one run; return its first touchdown's sink rate (m/s), None if it never touched down."""
    touchdowns = [e for e in events if e.kind == "touchdown"]
    crashes = [e for e in events if e.kind == "airframe_frozen"]
    print(f"{label}: {len(touchdowns)} touchdown(s){', CRASH: ' + crashes[0].text if crashes else ''}")
    for e in touchdowns:
        print(f"    {e.t_ns * 1e-9:7.2f} s  {e.text}")
    if last is not None:
        n, e, _ = last.position_ned_m
        speed = (last.v_ned_mps[0] ** 2 + last.v_ned_mps[1] ** 2) ** 0.5
        print(f"    end: {n:.0f} m past the threshold, {e:+.1f} m right of the centre line, {speed:.1f} m/s")
    return float(touchdowns[0].text.split()[2]) if touchdowns else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="11-20", help="turbulence seeds, e.g. 11-20 or 3,5,8")
    parser.add_argument("--rate", type=float, default=200.0, help="loop rate, Hz (the scenario: 500)")
    parser.add_argument("--duration", type=float, default=90.0, help="sim time per run, s")
    parser.add_argument("--pilot", default="ils-landing", help="pilot script (path or shipped name)")
    args = parser.parse_args()
    if "-" in args.seeds:
        first, last = (int(v) for v in args.seeds.split("-"))
        seeds = list(range(first, last + 1))
    else:
        seeds = [int(v) for v in args.seeds.split(",")]
    base = replace(
        load_scenario("c172-landing").config, run="bench-landing", mode="fast", pilot=args.pilot,
        duration_s=args.duration, rate_hz=args.rate,
    )  # fmt: skip
    session = bus.open_session(f"tcp/127.0.0.1:{free_port()}")
    try:
        _report("still air", *_fly(session, replace(base, turbulence="none")))
        sinks, bounced = [], 0
        for seed in seeds:
            events, last = _fly(session, replace(base, seed=seed))
            sinks.append(_report(f"light turbulence, seed {seed}", events, last))
            wheels = [e.text.split()[0] for e in events if e.kind == "touchdown"]
            bounced += len(wheels) > len(set(wheels))  # a wheel that left the ground and touched again
        landed = [s for s in sinks if s is not None]
        if landed:
            print(
                f"light turbulence: first touchdown sink {min(landed):.2f}..{max(landed):.2f} m/s, median "
                f"{statistics.median(landed):.2f} m/s over {len(landed)} of {len(seeds)} runs; "
                f"{bounced} bounced (a wheel touched down twice; each wheel's first touch is a touchdown "
                f"Event, so the other main and the nose wheel lowered after it are not bounces)"
            )
        crosswind = [
            replace(w, w20_ned_mps=CROSSWIND_W20_NED_MPS) if isinstance(w, LogarithmicShear) else w
            for w in base.wind
        ]
        _report("crosswind, still air", *_fly(session, replace(base, turbulence="none", wind=crosswind)))
    finally:
        session.close()


if __name__ == "__main__":
    main()
