"""DaveMLModel.inline_source: the compiled tables' code written into another function gives the same
numbers as DaveMLModel.compile, bit for bit (the F-16's aero and engine, the shipped files)."""

from __future__ import annotations

import random

import pytest

from simulator.aircraft import load_aircraft
from simulator.codegen import compile_function
from simulator.daveml.aircraft import AERO_INPUTS, AERO_OUTPUTS, PROP_INPUTS, PROP_OUTPUTS

F16 = load_aircraft("f16")


@pytest.mark.parametrize(
    ("model", "inputs", "outputs", "ranges"),
    [
        (
            F16.aero,
            AERO_INPUTS,
            AERO_OUTPUTS,
            [(-50, 1500), (-20, 90), (-30, 30), *[(-3, 3)] * 3, *[(-30, 30)] * 3],
        ),
        (F16.propulsion, PROP_INPUTS, PROP_OUTPUTS, [(-10, 110), (-1000, 60000), (-0.2, 1.2)]),
    ],
)
def test_inline_source_is_the_compiled_function(model, inputs, outputs, ranges) -> None:
    compiled = model.compile(inputs, outputs)
    parameters = [f"p{k}" for k in range(len(inputs))]
    lines, namespace, names = model.inline_source(dict(zip(inputs, parameters, strict=True)), outputs, "t_")
    assert all(name.startswith("t_") for name in (*namespace, *names))
    source = [
        f"def host({', '.join(parameters)}):",
        *(f"    {line}" for line in lines),
        f"    return ({', '.join(names)},)",
    ]
    host = compile_function("host", source, namespace)
    rng = random.Random(7)
    for _ in range(2000):
        values = [rng.uniform(low, high) for low, high in ranges]
        assert host(*values) == compiled(*values), values
