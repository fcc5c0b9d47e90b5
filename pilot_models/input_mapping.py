"""Mapping from input-device axes and buttons to normalised controls, as pure functions over data.

An axis reading r in [−1, 1] goes through a dead zone (|r| ≤ dead_zone → 0, the rest rescaled to reach
±1 at full deflection, so the map stays continuous), expo (y = (1−expo)·x + expo·x³: finer control near
centre, same full deflection), scale, sign, then the trim is added and the result clipped to [−1, 1].
Trim buttons move the trim by ``trim_step`` within ±``trim_limit``. When device input stops arriving,
``select_controls`` falls back after ``timeout_s``: to the autopilot if one is engaged, else to the trims.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AxisMapping:
    """Shaping of one device axis; all fields dimensionless fractions of full deflection."""

    dead_zone: float = 0.05
    expo: float = 0.0
    scale: float = 1.0
    invert: bool = False
    trim_step: float = 0.01
    trim_limit: float = 0.5

    def __post_init__(self) -> None:
        for name, value, lo, hi in (
            ("dead_zone", self.dead_zone, 0.0, 0.99),
            ("expo", self.expo, 0.0, 1.0),
            ("scale", self.scale, 0.0, 1.0),
            ("trim_limit", self.trim_limit, 0.0, 1.0),
            ("trim_step", self.trim_step, 0.0, 1.0),
        ):
            if not lo <= value <= hi:
                raise ValueError(f"axis mapping: {name} must be within [{lo}, {hi}], got {value}")


def shape_axis(mapping: AxisMapping, raw: float) -> float:
    """Dead zone, expo, scale and sign of a raw reading (clipped to [−1, 1] first); no trim."""
    r = float(np.clip(raw, -1.0, 1.0))
    magnitude = max(abs(r) - mapping.dead_zone, 0.0) / (1.0 - mapping.dead_zone)
    x = np.copysign(magnitude, r)
    y = (1.0 - mapping.expo) * x + mapping.expo * x**3
    return float(-y if mapping.invert else y) * mapping.scale


def axis_to_control(mapping: AxisMapping, raw: float, trim: float) -> float:
    """The control for a raw reading with the current ``trim``, clipped to [−1, 1]."""
    return float(np.clip(shape_axis(mapping, raw) + trim, -1.0, 1.0))


def trim_button(mapping: AxisMapping, trim: float, direction: int) -> float:
    """The trim after one press of the trim button (``direction`` +1 or −1), within ±trim_limit."""
    if direction not in (-1, 1):
        raise ValueError(f"trim button direction must be +1 or −1, got {direction}")
    return float(np.clip(trim + direction * mapping.trim_step, -mapping.trim_limit, mapping.trim_limit))


@dataclass(frozen=True)
class ControlSelection:
    """Which controls the sim should fly and where they came from ("human", "autopilot" or "trim")."""

    controls: tuple[float, ...]
    source: str


def select_controls(
    human: tuple[float, ...] | None,
    age_s: float,
    trims: tuple[float, ...],
    timeout_s: float = 0.5,
    autopilot: tuple[float, ...] | None = None,
) -> ControlSelection:
    """The human's controls while fresh (``age_s`` since the last device input ≤ ``timeout_s``); after
    that the engaged autopilot's controls if any, else hold the trims."""
    if human is not None and age_s <= timeout_s:
        return ControlSelection(tuple(human), "human")
    if autopilot is not None:
        return ControlSelection(tuple(autopilot), "autopilot")
    return ControlSelection(tuple(trims), "trim")
