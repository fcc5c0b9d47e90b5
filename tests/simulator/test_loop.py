"""The fixed-rate loop's pacing: exact tick periods, no running ahead of wall time, the stall policy."""

from __future__ import annotations

import math
import time

import pytest

from simulator.loop import Pacer, tick_period_ns


def test_tick_period_is_exact_integer_nanoseconds() -> None:
    assert tick_period_ns(500) == 2_000_000
    assert tick_period_ns(50) == 20_000_000
    assert tick_period_ns(2000) == 500_000


@pytest.mark.parametrize("rate", [49.9, 2000.1, 0.0, -500.0, math.nan, math.inf])
def test_rates_outside_50_to_2000_hz_are_refused(rate: float) -> None:
    with pytest.raises(ValueError, match="outside 50-2000 Hz"):
        tick_period_ns(rate)


def _run(pacer: Pacer, ticks: int, stall_at: int | None = None, stall_s: float = 0.0) -> float:
    start = time.perf_counter()  # before the anchor, so elapsed >= the schedule exactly
    pacer.start()
    for tick in range(ticks):
        pacer.begin(tick)
        if tick == stall_at:
            time.sleep(stall_s)
        pacer.end(0)
    return time.perf_counter() - start


def test_realtime_never_runs_ahead_of_the_schedule() -> None:
    """Tick k may not start before k*dt of wall time: the last of 200 ticks at 500 Hz starts >= 398 ms."""
    pacer = Pacer(dt_ns=tick_period_ns(500), mode="realtime")
    elapsed = _run(pacer, 200)
    assert elapsed >= 199 * 0.002
    assert pacer.figures.window_ticks == 200


def test_short_stall_is_caught_up_without_slipping() -> None:
    """A 40 ms stall (under the 100 ms catch-up budget) is made up: the run ends on schedule."""
    pacer = Pacer(dt_ns=tick_period_ns(500), mode="realtime", max_catchup_s=0.1)
    elapsed = _run(pacer, 200, stall_at=50, stall_s=0.04)
    assert pacer.figures.slips_total == 0
    assert pacer.figures.overruns_total >= 1  # the stalled tick ended after the next deadline
    assert pacer.figures.lateness_max_ns >= 30e6  # the next tick started ~40 ms late, then caught up
    assert elapsed >= 199 * 0.002


def test_long_stall_slips_the_schedule_and_counts_it() -> None:
    """A 300 ms stall exceeds the catch-up budget: one slip of ~0.3 s, and no burst of late ticks after."""
    pacer = Pacer(dt_ns=tick_period_ns(500), mode="realtime", max_catchup_s=0.1)
    elapsed = _run(pacer, 100, stall_at=20, stall_s=0.3)
    figures = pacer.figures
    assert figures.slips_total >= 1
    assert figures.slipped_ns_total / 1e9 == pytest.approx(0.3, abs=0.1)
    assert elapsed >= 99 * 0.002 + 0.29  # the slipped time is not made up by running ahead


def test_fast_mode_does_not_wait_and_reports_its_factor() -> None:
    pacer = Pacer(dt_ns=tick_period_ns(500), mode="fast")
    pacer.start()
    for tick in range(1000):
        pacer.begin(tick)
        pacer.end(0)
    summary = pacer.window_summary(1000)
    assert summary["window_ticks"] == 1000
    assert summary["overruns"] == 0
    assert summary["realtime_factor"] > 1.0  # 2 s of sim time; no sleeping at all
