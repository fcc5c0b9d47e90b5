"""Washout (motion-cueing) algorithms behind one interface.

Every algorithm has immutable parameters and a small mutable state::

    algorithm = ClassicalWashout()                 # or OptimalWashout(), MpcWashout()
    state = algorithm.initial_state()
    command = algorithm.step(state, specific_force_head_body_mps2, omega_head_body_radps, dt_s)

Inputs are at the pilot's head in body axes FRD (use :func:`head_specific_force` to move the CG's
specific force there); the specific force includes gravity (at rest it is (0, 0, −g)). The output is a
:class:`PoseCommand` in the platform frame (NED-like, relative to neutral), to be passed through
:class:`cueing.safety.SafetyStage` before it reaches the legs.
"""

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from cueing.washout.base import NeutralWashout, PoseCommand, WashoutAlgorithm, head_specific_force
from cueing.washout.classical import ClassicalParameters, ClassicalWashout
from cueing.washout.mpc import MpcParameters, MpcWashout
from cueing.washout.optimal import OptimalParameters, OptimalWashout

ALGORITHMS = {
    "classical": ClassicalWashout,
    "optimal": OptimalWashout,
    "mpc": MpcWashout,
    "neutral": NeutralWashout,
}
"""The algorithms by name, constructible with default parameters ("neutral": no motion, the reference)."""
PARAMETERS: dict[str, type] = {
    "classical": ClassicalParameters,
    "optimal": OptimalParameters,
    "mpc": MpcParameters,
}
"""The parameter dataclass of each algorithm that has one ("neutral" has none)."""


def make_algorithm(name: str, parameters: Mapping[str, Any] | None = None) -> WashoutAlgorithm:
    """The algorithm called ``name``, its default parameters with the fields in ``parameters`` replaced
    (:func:`washout_parameters`); a ValueError naming the known algorithms, or the bad field."""
    if name not in ALGORITHMS:
        raise ValueError(f"unknown cueing algorithm {name!r}; known: {', '.join(ALGORITHMS)}")
    if not parameters:
        return ALGORITHMS[name]()
    return ALGORITHMS[name](washout_parameters(name, parameters))


def washout_parameters(name: str, parameters: Mapping[str, Any]) -> Any:
    """The parameter dataclass of algorithm ``name``: its defaults with the fields in ``parameters``
    replaced, in the fields' SI units (a 3- or 6-vector as a list of numbers, made a numpy array). An
    unknown field is a ValueError naming it, the algorithm and the known fields; a value of the wrong
    kind names the field; a wrong shape, a non-finite or out-of-range value is the dataclass's own
    ValueError (it names the field)."""
    if name not in PARAMETERS:
        raise ValueError(f"cueing algorithm {name!r} takes no parameters, given {', '.join(parameters)}")
    defaults = PARAMETERS[name]()
    known = [f.name for f in dataclasses.fields(defaults)]
    changes = {}
    for field, value in parameters.items():
        if field not in known:
            raise ValueError(f"{name} washout has no parameter {field!r} (known: {', '.join(known)})")
        changes[field] = _field_value(name, field, value, getattr(defaults, field))
    return dataclasses.replace(defaults, **changes)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)


def _field_value(name: str, field: str, value: Any, default: Any) -> Any:
    """``value`` as the kind of ``default`` (array, integer, number or string); a ValueError if it is not."""
    number = _is_number(value)
    if isinstance(default, np.ndarray):
        kind = "a list of numbers"
        if isinstance(value, list | tuple | np.ndarray) and all(_is_number(v) for v in value):
            return np.asarray(value, dtype=float)
    elif isinstance(default, str):
        kind = "a string"
        if isinstance(value, str):
            return value
    elif isinstance(default, int):
        kind = "an integer"
        if number and isinstance(value, int):
            return value
    else:
        kind = "a number"
        if number:
            return float(value)
    raise ValueError(f"{name} washout: field {field} must be {kind}, not {value!r}")


__all__ = [
    "ALGORITHMS",
    "PARAMETERS",
    "ClassicalParameters",
    "ClassicalWashout",
    "MpcParameters",
    "MpcWashout",
    "NeutralWashout",
    "OptimalParameters",
    "OptimalWashout",
    "PoseCommand",
    "WashoutAlgorithm",
    "head_specific_force",
    "make_algorithm",
    "washout_parameters",
]
