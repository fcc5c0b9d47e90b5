"""Fixtures shared by every test: free loopback ports, bus endpoints, and the flightloop command."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import zenoh

from simulator import bus
from tests.helpers import free_port


@pytest.fixture
def endpoint() -> str:
    """A bus endpoint on a free loopback port, so tests never meet each other or a user's flight."""
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def session(endpoint: str) -> Iterator[zenoh.Session]:
    """The test's own bus session; it listens on the endpoint (first node of the bus)."""
    opened = bus.open_session(endpoint)
    yield opened
    opened.close()
