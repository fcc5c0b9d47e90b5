"""Typed reads of one table of a TOML file (scenarios, pilot scripts), with errors that say where.

A subclass gives ``data`` (the table as parsed) and ``fail(key, problem)`` (the error to raise, naming
the file, the line and the element in its own format); this class checks the values.
"""

from __future__ import annotations

import math
from typing import Any


class TomlTable:
    """Checked values of one TOML table (see the module docstring)."""

    data: dict[str, Any]

    def fail(self, key: str | None, problem: str) -> ValueError:
        """The error for ``key`` of this table (None: the table itself)."""
        raise NotImplementedError

    def check_keys(self, allowed: set[str]) -> None:
        """An error for the first key that is not ``allowed``, listing the known ones."""
        for key in self.data:
            if key not in allowed:
                raise self.fail(key, f"unknown key {key!r} (known: {', '.join(sorted(allowed))})")

    def number(
        self, key: str, default: float | None = None, low: float | None = None, high: float | None = None,
        positive: bool = False,
    ) -> float | None:  # fmt: skip
        """A finite number (``default`` when absent), > 0 with ``positive``, within ``low``..``high``."""
        if key not in self.data:
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, not {value!r}")
        if positive and value <= 0:
            raise self.fail(key, f"must be > 0, not {value!r}")
        if (low is not None and value < low) or (high is not None and value > high):
            raise self.fail(key, f"{value!r} is outside {low:g}..{high:g}")
        return float(value)

    def vector(
        self, key: str, default: tuple[float, float, float] | None = None
    ) -> tuple[float, float, float]:
        """Three finite numbers (``default`` when absent; required when there is none)."""
        if key not in self.data:
            if default is None:
                raise self.fail(None, f"missing key {key!r} (three numbers)")
            return default
        value = self.data[key]
        if not (
            isinstance(value, list)
            and len(value) == 3
            and all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value
            )
        ):
            raise self.fail(key, f"must be a list of three finite numbers, not {value!r}")
        return (float(value[0]), float(value[1]), float(value[2]))

    def flag(self, key: str, default: bool) -> bool:
        """True or false (``default`` when absent)."""
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, not {value!r}")
        return value
