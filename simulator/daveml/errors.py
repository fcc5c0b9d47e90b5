"""The one error type of the DAVE-ML package."""

from __future__ import annotations


class DaveMLError(ValueError):
    """A DAVE-ML file is malformed or uses something unsupported; the message names file and element."""

    def __init__(self, source: str, element: str, problem: str) -> None:
        super().__init__(f"DAVE-ML file {source!r}: {element}: {problem}")
        self.source = source
        self.element = element
        self.problem = problem
