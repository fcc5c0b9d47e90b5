"""Modes, their targets and the all-or-nothing request rule, for a law whose modes are few and simple.

A law declares its modes as :class:`ModeSpec` (a description, its targets with their allowed SI
ranges — a target may belong to several modes — and an exclusion group: engaging a mode drops the
engaged mode of the same group). A :class:`ModeSet` checks an
:class:`~simulator.messages.AutopilotRequest` against them and gives the outcome, or raises
:class:`~simulator.autopilot.law.AutopilotError` naming what it refuses, before anything changes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from simulator.autopilot.law import AutopilotError
from simulator.messages import AutopilotRequest


@dataclass(frozen=True)
class ModeSpec:
    """One mode: what it does, its targets (name -> (low, high), SI) and its exclusion group."""

    description: str
    targets: Mapping[str, tuple[float, float]]
    group: str


@dataclass(frozen=True)
class Outcome:
    """What a request does: the engaged modes after it (in declaration order), those it newly engages,
    and the targets it sets (name -> SI value)."""

    engaged: tuple[str, ...]
    newly_engaged: tuple[str, ...]
    targets: dict[str, float]


class ModeSet:
    """The modes of a law, in a stable order."""

    def __init__(self, specs: Mapping[str, ModeSpec]) -> None:
        self.specs = dict(specs)

    def descriptions(self) -> dict[str, str]:
        """Mode name -> one line saying what it does."""
        return {name: spec.description for name, spec in self.specs.items()}

    def plan(self, request: AutopilotRequest, engaged: tuple[str, ...]) -> Outcome:
        """The outcome of ``request`` with ``engaged`` engaged now: disengage, then engage, then targets.

        Raises AutopilotError for an unknown mode, two modes of one group engaged together, an unknown
        target, a target of a mode that is not engaged after the request, or a target out of range.
        """
        now = set(engaged)
        for name in request.disengage:
            if name == "all":
                now.clear()
            elif name not in self.specs:
                raise AutopilotError(self._unknown_mode(name))
            else:
                now.discard(name)
        groups: dict[str, str] = {}
        for name in request.engage:
            if name not in self.specs:
                raise AutopilotError(self._unknown_mode(name))
            group = self.specs[name].group
            if groups.get(group, name) != name:
                raise AutopilotError(f"modes {groups[group]!r} and {name!r} cannot be engaged together")
            groups[group] = name
        for name in request.engage:
            now -= {m for m in now if self.specs[m].group == self.specs[name].group}
        now |= set(request.engage)
        for target, value in request.targets.items():
            owners = [m for m, spec in self.specs.items() if target in spec.targets]
            if not owners:
                known = sorted({t for spec in self.specs.values() for t in spec.targets})
                raise AutopilotError(f"unknown target {target!r}; the targets are {', '.join(known)}")
            active = [m for m in owners if m in now]
            if not active:
                raise AutopilotError(f"target {target!r} needs mode {' or '.join(map(repr, owners))} engaged")
            low, high = self.specs[active[0]].targets[target]
            if not (math.isfinite(value) and low <= value <= high):
                raise AutopilotError(
                    f"target {target} = {value!r} is out of range: allowed {low:g} to {high:g} (SI)"
                )
        order = tuple(m for m in self.specs if m in now)
        dropped = set(engaged) if "all" in request.disengage else set(request.disengage)
        fresh = tuple(m for m in order if m in request.engage and (m not in engaged or m in dropped))
        return Outcome(order, fresh, dict(request.targets))

    def _unknown_mode(self, name: str) -> str:
        return f"unknown mode {name!r}; the modes are {', '.join(self.specs)}"
