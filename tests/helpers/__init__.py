"""What the tests share: the repo, the flightloop command, free ports; small programs run as processes."""

from __future__ import annotations

import socket
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FLIGHTLOOP = [sys.executable, "-m", "simulator.cli"]
"""The ``flightloop`` console script, run from this interpreter."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]
