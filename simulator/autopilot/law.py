"""What the loop needs of a flight-control law, whoever designed it.

The sim's autopilot stage holds one :class:`ControlLaw` (ours, designed from the aircraft's
linearisation, or an aircraft's reference law such as the F-16's DAVE-ML autopilot) and calls it from
the loop's thread only: ``request`` when a command or a scenario asks for modes and targets, ``update``
once per tick. Targets are SI (see :class:`simulator.messages.AutopilotStatus`).
"""

from __future__ import annotations

from typing import Protocol

from simulator.messages import AutopilotRequest, Controls, State


class AutopilotError(ValueError):
    """A request the law refuses: an unknown mode or target, or a target outside its range (the
    message names it and gives the allowed range). Nothing of the request has been applied."""


class ControlLaw(Protocol):
    """A flight-control law flown by the loop at a fixed step."""

    name: str
    """The law's name as published in ``AutopilotStatus.law`` (e.g. ``"flightloop"``, ``"f16_daveml"``)."""

    def modes(self) -> dict[str, str]:
        """Every mode the law offers -> one line saying what it does."""
        ...

    def request(self, request: AutopilotRequest, state: State) -> None:
        """Apply a request (disengage, then engage, then targets) all or nothing, from the aircraft's
        current ``state`` (a mode engaged without a target holds the present value; engagement is
        bumpless). Raises :class:`AutopilotError` when any part of it is refused."""
        ...

    def update(self, state: State, pilot: Controls) -> Controls:
        """The controls for this tick: the law's commands where a mode is engaged, the pilot's
        (``pilot``: trim plus the pilot's input) elsewhere. ``state`` is the tick's published State."""
        ...

    def engaged(self) -> tuple[str, ...]:
        """The engaged modes, in a stable order."""
        ...

    def targets(self) -> dict[str, float]:
        """The engaged modes' targets, SI."""
        ...

    def disengage_all(self, reason: str) -> None:
        """Drop every mode (pilot override, reset, airframe frozen); the next update flies the pilot."""
        ...
