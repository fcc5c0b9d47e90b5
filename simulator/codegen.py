"""Compiling the hot path's generated straight-line code.

The airframe's equations are kept once, as source lines next to the functions they describe
(:data:`simulator.rigid_body.TRANSLATIONAL_ACCELERATION_SOURCE`,
:data:`simulator.gear.WITH_GEAR_FORCES_SOURCE`, :meth:`simulator.actuators.Actuator.rates_source`, ...);
the functions and each aircraft's rates are compiled from them, so that one rate evaluation is one
Python frame with the equations written in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import NamedTuple


def compile_function(name: str, source_lines: list[str], namespace: dict[str, object]) -> Callable:
    """The function ``name`` defined by ``source_lines`` (its ``def`` line and body), compiled with the
    globals ``namespace`` (plus ``math``)."""
    scope: dict[str, object] = {"math": math, **namespace}
    exec(compile("\n".join(source_lines), f"<generated {name}>", "exec"), scope)
    return scope[name]  # type: ignore[return-value]


def indented(lines: Iterable[str], levels: int = 1) -> list[str]:
    """``lines`` indented by ``levels`` levels of four spaces (one: a function body)."""
    indent = "    " * levels
    return [f"{indent}{line}" for line in lines]


class FunctionSource(NamedTuple):
    """A generated function in parts: ``def <name>(<parameters>):``, the ``inputs`` and ``body`` lines
    (at function-body level, not indented), ``return <values>`` (the expressions, comma-separated: a
    tuple unless there is one; the last may be starred, ``*tail``), compiled with the globals
    ``namespace``. The parts let another generated function take the body in (e.g. the airframes' AB2
    step takes the rates')."""

    parameters: str
    body: list[str]
    values: tuple[str, ...]
    namespace: dict[str, object]
    inputs: tuple[str, ...] = ()
    """Lines before the body that give it its inputs from the parameters (a host that binds them its
    own way takes the body alone)."""

    def compile(self, name: str) -> Callable:
        """The function, named ``name``."""
        source = [
            f"def {name}({self.parameters}):",
            *indented((*self.inputs, *self.body)),
            f"    return {', '.join(self.values)}",
        ]
        return compile_function(name, source, self.namespace)
