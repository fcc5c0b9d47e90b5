"""The fixed-rate loop: pacing of ticks against wall time, and the loop's own figures.

Sim time is ``tick * dt_ns`` exactly; pacing only decides *when* a tick runs in wall time.

* Real time: tick k is due at ``anchor + k * dt_ns`` on the monotonic clock. The loop sleeps until
  shortly before the deadline, then spins to it, so there is no drift over a long run (deadlines are
  computed from the anchor, never from the previous tick).
* Fast: ticks run back to back, as fast as the work allows.

Stall policy (this host descheduled for tens of ms, a slow step): a tick that starts late is run at
once, and later ticks run back to back until the schedule is met again (catch-up). When a tick is
more than ``max_catchup_s`` behind, the loop does not try to make up the lost wall time: it moves the
anchor so that the tick is due now, and counts a *slip* and the seconds slipped. Sim time never jumps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

MIN_RATE_HZ = 50.0
MAX_RATE_HZ = 2000.0
SPIN_MARGIN_NS = 300_000
"""Wake this long before a deadline and spin the rest: OS sleeps overshoot by ~0.1 ms."""


def tick_period_ns(rate_hz: float) -> int:
    """The tick period in integer nanoseconds for a loop rate in Hz (50-2000 Hz)."""
    if not MIN_RATE_HZ <= rate_hz <= MAX_RATE_HZ:  # also rejects NaN
        raise ValueError(f"loop rate {rate_hz} Hz is outside {MIN_RATE_HZ:g}-{MAX_RATE_HZ:g} Hz")
    return round(1e9 / rate_hz)


@dataclass
class LoopFigures:
    """Accumulated figures of the loop over one reporting window (and totals over the run)."""

    window_ticks: int = 0
    step_sum_ns: int = 0
    step_max_ns: int = 0
    physics_sum_ns: int = 0
    lateness_sum_ns: int = 0
    lateness_max_ns: int = 0
    overruns: int = 0
    window_start_wall_ns: int = 0
    window_start_tick: int = 0
    overruns_total: int = 0
    slips_total: int = 0
    slipped_ns_total: int = 0

    def reset_window(self, now_ns: int, tick: int) -> None:
        """Start a new reporting window at wall time ``now_ns`` and ``tick`` (totals are kept)."""
        self.window_ticks = self.step_sum_ns = self.step_max_ns = self.physics_sum_ns = 0
        self.lateness_sum_ns = self.lateness_max_ns = self.overruns = 0
        self.window_start_wall_ns = now_ns
        self.window_start_tick = tick


@dataclass
class Pacer:
    """Decides when each tick runs and measures lateness, step time and overruns.

    Use: ``start()``, then per tick ``begin(tick)`` before the work and ``end(tick, physics_ns)`` after.
    """

    dt_ns: int
    mode: Literal["realtime", "fast"]
    max_catchup_s: float = 0.1
    figures: LoopFigures = field(default_factory=LoopFigures)
    _anchor_ns: int = 0
    _deadline_ns: int = 0
    _begin_ns: int = 0

    def start(self, tick: int = 0) -> None:
        """Anchor the schedule so that ``tick`` is due now."""
        now = time.perf_counter_ns()
        self._anchor_ns = now - tick * self.dt_ns
        self.figures.reset_window(now, tick)

    def begin(self, tick: int) -> None:
        """Wait until ``tick`` is due (real time) and note when its work starts."""
        if self.mode == "fast":
            self._begin_ns = time.perf_counter_ns()
            self._deadline_ns = self._begin_ns
            return
        deadline = self._anchor_ns + tick * self.dt_ns
        now = time.perf_counter_ns()
        remaining = deadline - now
        if remaining > SPIN_MARGIN_NS:
            time.sleep((remaining - SPIN_MARGIN_NS) * 1e-9)
        while (now := time.perf_counter_ns()) < deadline:
            pass
        behind = now - deadline
        if behind > self.max_catchup_s * 1e9:
            self._anchor_ns += behind
            deadline = now
            self.figures.slips_total += 1
            self.figures.slipped_ns_total += behind
        self._deadline_ns = deadline
        self._begin_ns = now

    def end(self, physics_ns: int) -> None:
        """Record the tick that began at the last ``begin``; ``physics_ns`` is its airframe time."""
        now = time.perf_counter_ns()
        f = self.figures
        step = now - self._begin_ns
        lateness = self._begin_ns - self._deadline_ns
        f.window_ticks += 1
        f.step_sum_ns += step
        f.step_max_ns = max(f.step_max_ns, step)
        f.physics_sum_ns += physics_ns
        f.lateness_sum_ns += lateness
        f.lateness_max_ns = max(f.lateness_max_ns, lateness)
        if self.mode == "realtime" and now > self._deadline_ns + self.dt_ns:
            f.overruns += 1
            f.overruns_total += 1

    def window_summary(self, tick: int) -> dict[str, float | int]:
        """Figures of the current window (ending before ``tick``), in µs and counts; starts a new one."""
        f = self.figures
        now = time.perf_counter_ns()
        n = max(f.window_ticks, 1)
        wall = max(now - f.window_start_wall_ns, 1)
        summary: dict[str, float | int] = {
            "window_ticks": f.window_ticks,
            "step_mean_us": f.step_sum_ns / n / 1e3,
            "step_max_us": f.step_max_ns / 1e3,
            "physics_mean_us": f.physics_sum_ns / n / 1e3,
            "lateness_mean_us": f.lateness_sum_ns / n / 1e3,
            "lateness_max_us": f.lateness_max_ns / 1e3,
            "overruns": f.overruns,
            "overruns_total": f.overruns_total,
            "slips_total": f.slips_total,
            "slipped_s_total": f.slipped_ns_total / 1e9,
            "realtime_factor": (tick - f.window_start_tick) * self.dt_ns / wall,
        }
        f.reset_window(now, tick)
        return summary
