"""Run-control commands of the replay node: requests and replies as msgspec structs (JSON on the bus).

Each command is a Zenoh queryable ``flightloop/<run>/cmd/<name>``; the query's payload is the request
(none for ``pause``, ``resume``, ``status``) and the reply is a :class:`CommandReply`:
``{"ok": true, ...}`` with the player's state after the command, or ``{"ok": false, "error": "..."}``.

To move to ``simulator/messages.py`` (one module for every bus message) when the sim answers the same
commands.
"""

from __future__ import annotations

from typing import Annotated, Final

import msgspec


class SeekRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Jump to a sim time of the recording (s from its first message)."""

    t_s: Annotated[float, msgspec.Meta(ge=0.0, description="sim time to seek to, s")]


class SpeedRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Play at ``speed`` times real time."""

    speed: Annotated[float, msgspec.Meta(gt=0.0, le=1e6, description="replay speed, x real time")]


class CommandReply(msgspec.Struct, frozen=True, omit_defaults=True):
    """The answer to every command: success and the player's state, or the error."""

    ok: bool
    error: str | None = None
    t_s: float | None = None
    """Sim time of the next message to publish, s from the recording's first message."""
    speed: float | None = None
    paused: bool | None = None
    finished: bool | None = None


COMMANDS: Final[dict[str, type[msgspec.Struct] | None]] = {
    "pause": None,
    "resume": None,
    "status": None,
    "seek": SeekRequest,
    "speed": SpeedRequest,
}
"""Command name (last part of ``flightloop/<run>/cmd/<name>``) -> its request type (None: no payload)."""
