"""Inline linear-grid look-ups (the compiled fast path) against the general table closure."""

from __future__ import annotations

import itertools
import math
import random

import pytest

from simulator.daveml import parse_daveml, tables

HEADER = '<DAVEfunc xmlns="http://daveml.org/2010/DAVEML"><fileHeader name="t"/>'


def var(var_id: str) -> str:
    return f'<variableDef varID="{var_id}" name="{var_id}" units="nd"/>'


def breakpoint_def(bp_id: str, values: list[float]) -> str:
    return f'<breakpointDef bpID="{bp_id}"><bpVals>{", ".join(map(repr, values))}</bpVals></breakpointDef>'


def function(name: str, refs: list[tuple[str, str, str]], out: str, data: list[float]) -> str:
    """A gridded function; ``refs`` = (input varID, bpID, extra independentVarRef attributes)."""
    independents = "".join(f'<independentVarRef varID="{v}" {attrs}/>' for v, _, attrs in refs)
    bp_refs = "".join(f'<bpRef bpID="{b}"/>' for _, b, _ in refs)
    return (
        f'<function name="{name}">{independents}<dependentVarRef varID="{out}"/><functionDefn>'
        f'<griddedTableDef gtID="{name}_t"><breakpointRefs>{bp_refs}</breakpointRefs>'
        f"<dataTable>{' '.join(map(repr, data))}</dataTable></griddedTableDef></functionDefn></function>"
    )


BPS = {"A": [-2.0, 0.0, 1.0, 4.0], "B": [0.0, 10.0, 30.0], "C": [-1.0, 1.0, 2.0, 3.0, 5.0]}


def three_axis_model(rng: random.Random):
    """Two 3-D tables on the same axes, a 1-D table on A with another clip interval than theirs, and
    a 2-D table sharing B and C; returns the compiled model and the reference closures."""
    size = math.prod(len(bp) for bp in BPS.values())
    data = {name: [rng.uniform(-5.0, 5.0) for _ in range(n)] for name, n in
            (("f", size), ("g", size), ("h", 4), ("k", 15))}  # fmt: skip
    both = 'extrapolate="both"'
    body = "".join(var(v) for v in ("x", "y", "z", "f", "g", "h", "k"))
    body += "".join(breakpoint_def(k, v) for k, v in BPS.items())
    body += function(
        "f", [("x", "A", both), ("y", "B", ""), ("z", "C", 'min="0" extrapolate="max"')], "f", data["f"]
    )
    body += function(
        "g", [("x", "A", both), ("y", "B", ""), ("z", "C", 'min="0" extrapolate="max"')], "g", data["g"]
    )
    body += function("h", [("x", "A", 'min="-1" max="2"')], "h", data["h"])
    body += function("k", [("y", "B", ""), ("z", "C", "")], "k", data["k"])
    model = parse_daveml(HEADER + body + "</DAVEfunc>")
    axis = tables.make_axis
    a_both = axis(BPS["A"], None, None, "both", "linear")
    b_neither = axis(BPS["B"], None, None, "neither", "linear")
    c_from_0 = axis(BPS["C"], 0.0, None, "max", "linear")
    c_neither = axis(BPS["C"], None, None, "neither", "linear")
    reference = {
        "f": tables.gridded(list(BPS.values()), data["f"], [a_both, b_neither, c_from_0]),
        "g": tables.gridded(list(BPS.values()), data["g"], [a_both, b_neither, c_from_0]),
        "h": tables.gridded([BPS["A"]], data["h"], [axis(BPS["A"], -1.0, 2.0, "neither", "linear")]),
        "k": tables.gridded([BPS["B"], BPS["C"]], data["k"], [b_neither, c_neither]),
    }
    return model.compile(["x", "y", "z"], ["f", "g", "h", "k"]), reference


def test_inline_grids_match_the_general_closure_inside_outside_and_on_breakpoints() -> None:
    rng = random.Random(3)
    compiled, reference = three_axis_model(rng)
    points = [(rng.uniform(-5, 7), rng.uniform(-10, 40), rng.uniform(-3, 8)) for _ in range(300)]
    points += list(itertools.product(BPS["A"], BPS["B"], BPS["C"]))  # every grid node, cell edges
    for x, y, z in points:
        expected = (reference["f"](x, y, z), reference["g"](x, y, z), reference["h"](x), reference["k"](y, z))
        # the closure sums weighted corners, the inline code interpolates axis by axis: equal to rounding
        assert compiled(x, y, z) == pytest.approx(expected, rel=1e-12, abs=1e-12), (x, y, z)


def test_inline_grids_reproduce_lower_nodes_exactly_and_give_nan_for_nan() -> None:
    compiled, reference = three_axis_model(random.Random(4))
    # weight 0 of every upper neighbour: the node's own value (at a last breakpoint, v + 1 * dv rounds)
    for x, y, z in itertools.product(BPS["A"][:-1], BPS["B"][:-1], BPS["C"][1:-1]):  # z >= 0: not clipped
        assert compiled(x, y, z)[0] == reference["f"](x, y, z)
    for point in ((math.nan, 5.0, 1.5), (0.5, math.nan, 1.5), (0.5, 5.0, math.nan)):
        f, g, h, k = compiled(*point)
        assert math.isnan(f) and math.isnan(g)
        assert math.isnan(h) == math.isnan(point[0])
        assert math.isnan(k) == math.isnan(point[1] + point[2])


def test_linear_grid_cells_hold_values_and_last_axis_differences() -> None:
    grid = tables.linear_grid(
        [[0.0, 1.0, 3.0], [0.0, 2.0]], [1.0, 2.0, 3.0, 5.0, 4.0, 8.0], [tables.Axis(0, 3)] * 2
    )
    assert grid is not None
    assert grid.segments == (((0.0, 1.0), (1.0, 2.0)), ((0.0, 2.0),))
    assert grid.cells == ((1.0, 1.0, 3.0, 2.0), (3.0, 2.0, 4.0, 4.0))
    floor = tables.Axis(0, 3, "floor")
    assert tables.linear_grid([[0.0, 1.0]], [1.0, 2.0], [floor]) is None  # left to the closure
    assert tables.linear_grid([[0.0]], [1.0], [tables.Axis(0, 0)]) is None


def test_one_dimensional_ungridded_table_is_a_sorted_grid_and_rejects_repeats() -> None:
    body = (
        var("a")
        + var("out")
        + (
            '<function name="u"><independentVarRef varID="a"/><dependentVarRef varID="out"/><functionDefn>'
            '<ungriddedTableDef utID="U"><dataPoint>2 20</dataPoint><dataPoint>0 0</dataPoint>'
            "<dataPoint>1 5</dataPoint></ungriddedTableDef></functionDefn></function>"
        )
    )
    f = parse_daveml(HEADER + body + "</DAVEfunc>").compile(["a"], ["out"])
    assert f(0.5) == (2.5,) and f(1.5) == (12.5,)
    assert f(3.0) == (35.0,) and f(-1.0) == (-5.0,)  # end segments extended, as before
    with pytest.raises(ValueError, match="repeated independent value"):
        tables.sorted_points([[1.0], [1.0]], [0.0, 1.0])
