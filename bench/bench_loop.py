"""Benchmark: the real-time loop's timing against this host's own noise, measured in the same run.

Run: ``.venv/bin/python bench/bench_loop.py [--rate 500] [--seconds 10]``. Three measurements, each
``--seconds`` of wall time:

1. spin baseline: a loop that only reads the clock; every gap above 100 µs is time the host took
   the core away (descheduling). This is the floor no loop on this machine can beat.
2. pacer baseline: the loop's pacer at ``--rate`` with no work: lateness and overruns of pacing alone.
3. sim: the real sim node (trimmed Navion, publishing every state on a private loopback bus) at
   ``--rate``, its figures read from its own LoopStats messages on the bus.
4. the same, flying the handling-qualities degradations (0.15 s of added control delay and the
   variable-stability feedback at a 0.3 short-period damping scale): their cost on the step, as the
   ratio of its mean to 3's.

Figures, not assertions: on a shared 2-core host they vary from run to run.
"""

from __future__ import annotations

import argparse
import socket
import threading
import time

from simulator import bus, messages
from simulator.loop import Pacer, tick_period_ns
from simulator.messages import LoopStats
from simulator.sim_node import SimConfig, SimNode

GAP_NS = 100_000


def spin_baseline(seconds: float) -> tuple[int, float, float]:
    """(gaps above 100 µs, their total as % of wall time, the longest in ms) of a clock-reading spin."""
    gaps, total, longest = 0, 0, 0
    end = time.perf_counter_ns() + int(seconds * 1e9)
    last = time.perf_counter_ns()
    while last < end:
        now = time.perf_counter_ns()
        gap = now - last
        if gap > GAP_NS:
            gaps += 1
            total += gap
            longest = max(longest, gap)
        last = now
    return gaps, 100.0 * total / (seconds * 1e9), longest / 1e6


def pacer_baseline(rate_hz: float, seconds: float) -> dict[str, float | int]:
    """The pacer alone at ``rate_hz`` (no work): its window summary over ``seconds``."""
    pacer = Pacer(dt_ns=tick_period_ns(rate_hz), mode="realtime")
    ticks = round(seconds * rate_hz)
    pacer.start()
    for tick in range(ticks):
        pacer.begin(tick)
        pacer.end(0)
    return pacer.window_summary(ticks)


def sim_figures(rate_hz: float, seconds: float, **config: float) -> list[LoopStats]:
    """LoopStats published by a real-time sim node at ``rate_hz`` flying for ``seconds`` (``config``:
    more SimConfig fields)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{probe.getsockname()[1]}"
    session = bus.open_session(endpoint)
    received: list[LoopStats] = []
    subscriber = session.declare_subscriber(
        bus.key("bench", "loop"),
        lambda sample: received.append(messages.decode(sample.payload.to_bytes(), LoopStats)),
    )
    node = SimNode(SimConfig(run="bench", rate_hz=rate_hz, duration_s=seconds, **config), session)
    node.run(threading.Event())
    time.sleep(0.2)
    node.close()
    subscriber.undeclare()
    session.close()
    return received


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rate", type=float, default=500.0, help="loop rate, Hz")
    parser.add_argument("--seconds", type=float, default=10.0, help="wall time of each measurement, s")
    args = parser.parse_args()

    gaps, share, longest = spin_baseline(args.seconds)
    print(f"spin baseline ({args.seconds:g} s): {gaps} gaps > 0.1 ms, {share:.2f} % of wall time, "
          f"longest {longest:.1f} ms")  # fmt: skip

    pace = pacer_baseline(args.rate, args.seconds)
    print(f"pacer alone at {args.rate:g} Hz: lateness mean {pace['lateness_mean_us']:.1f} µs, "
          f"max {pace['lateness_max_us']:.0f} µs; overruns {pace['overruns']}, "
          f"slips {pace['slips_total']}")  # fmt: skip

    plain = report("sim", args.rate, sim_figures(args.rate, args.seconds))
    degraded = sim_figures(args.rate, args.seconds, control_delay_s=0.15, sp_damping_scale=0.3)
    with_both = report("sim, delay 0.15 s + damping x0.3", args.rate, degraded)
    print(f"degradations: step mean {with_both / plain:.2f}x the plain sim's")


def report(name: str, rate_hz: float, stats: list[LoopStats]) -> float:
    """Print a sim run's figures; its mean step, µs."""
    ticks = sum(s.window_ticks for s in stats)
    step_mean = sum(s.step_mean_us * s.window_ticks for s in stats) / ticks
    physics_mean = sum(s.physics_mean_us * s.window_ticks for s in stats) / ticks
    lateness_mean = sum(s.lateness_mean_us * s.window_ticks for s in stats) / ticks
    last = stats[-1]
    print(f"{name} at {rate_hz:g} Hz ({ticks} ticks): step mean {step_mean:.1f} µs "
          f"(physics {physics_mean:.1f} µs), "
          f"max {max(s.step_max_us for s in stats):.0f} µs; lateness mean {lateness_mean:.1f} µs, "
          f"max {max(s.lateness_max_us for s in stats):.0f} µs; overruns {last.overruns_total}, "
          f"slips {last.slips_total} ({last.slipped_s_total:.3f} s)")  # fmt: skip
    budget = 1e6 / rate_hz
    print(f"  step uses {100 * step_mean / budget:.1f} % of the {budget:.0f} µs tick")
    return step_mean


if __name__ == "__main__":
    main()
