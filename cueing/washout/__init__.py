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


def make_algorithm(name: str) -> WashoutAlgorithm:
    """The algorithm called ``name`` with its default parameters; a ValueError naming the known ones."""
    try:
        return ALGORITHMS[name]()
    except KeyError:
        raise ValueError(f"unknown cueing algorithm {name!r}; known: {', '.join(ALGORITHMS)}") from None


__all__ = [
    "ALGORITHMS",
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
]
