"""An added time delay on the pilot's controls: the input of tick k reaches the controls at tick k + n.

The "added time delay" of handling-qualities experiments (the Neal–Smith and LAHOS in-flight
simulator series, MIL-STD-1797A's equivalent time delay; REFERENCES.md): the pilot's stick, pedal,
throttle and brake, whoever gives them (a human on the bus, a pilot script, a synthetic pilot), reach
the airframe (and the autopilot stage, which sees the same input) ``n`` ticks late, n = round(delay/dt);
the autopilot's own commands are not delayed. A synthetic pilot adjusts itself to the aircraft without
the delay, as a pilot meeting it for the first time: a delay it has not allowed for may drive the loop
into a PIO (``flightloop log pio``). The line is preallocated and holds references: no allocation on
the real-time step.
"""

from __future__ import annotations

import math

from simulator.messages import PilotInput

MAX_CONTROL_DELAY_S = 1.0
"""Largest added delay, s (the FAA's transport-delay limits are 0.1–0.3 s; beyond a second nothing flies)."""


def control_delay_ticks(delay_s: float, dt_ns: int) -> int:
    """Whole ticks of ``dt_ns`` nearest ``delay_s``; ValueError for a delay that is not a number within
    0..``MAX_CONTROL_DELAY_S``."""
    if not (
        isinstance(delay_s, int | float) and math.isfinite(delay_s) and 0.0 <= delay_s <= MAX_CONTROL_DELAY_S
    ):
        raise ValueError(f"control delay must be 0-{MAX_CONTROL_DELAY_S:g} s, got {delay_s!r}")
    return round(delay_s * 1e9 / dt_ns)


class ControlDelay:
    """A delay line of ``ticks`` pilot inputs (None: no input, the trim)."""

    def __init__(self, ticks: int) -> None:
        self._line: list[PilotInput | None] = [None] * ticks
        self._index = 0

    @property
    def ticks(self) -> int:
        """The delay, ticks."""
        return len(self._line)

    def delayed(self, pilot: PilotInput | None) -> PilotInput | None:
        """Put this tick's input in and take out the one given ``ticks`` ticks ago (None for the first
        ``ticks`` ticks of the run or since a reset)."""
        if not self._line:
            return pilot
        i = self._index
        out, self._line[i] = self._line[i], pilot
        self._index = (i + 1) % len(self._line)
        return out

    def reset(self) -> None:
        """Forget every input in the line (a reset of the run)."""
        for i in range(len(self._line)):
            self._line[i] = None
        self._index = 0
