# ruff: noqa: E501  (inline XML test data reads better on one line)
"""DAVE-ML: every embedded checkData case to its stated tolerance, the MathML subset, tables, errors."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from simulator.daveml import DaveMLError, load_daveml, parse_daveml

FILES = ("F16_aero.dml", "F16_prop.dml", "F16_inertia.dml", "F16_control.dml", "F16_gnc.dml",
         "brick_aero.dml", "brick_inertia.dml", "cannonball_aero.dml", "cannonball_inertia.dml")  # fmt: skip
MODELS = {name: load_daveml(name) for name in FILES}
CASES = [(name, k) for name in FILES for k in range(len(MODELS[name].check_cases))]


def test_case_counts() -> None:
    assert len(MODELS["F16_aero.dml"].check_cases) == 16
    assert len(MODELS["F16_prop.dml"].check_cases) == 9


@pytest.mark.parametrize(
    ("file", "index"), CASES, ids=[f"{f}:{MODELS[f].check_cases[k].name}" for f, k in CASES]
)
def test_check_case(file: str, index: int) -> None:
    """Each checkOutputs signal within its own <tol>. The internalValues carry no tolerance in the
    files; they are held to the largest output tolerance of the same case (1e-6 or 1e-5), relative
    above magnitude 1, which is the precision they are printed with."""
    model = MODELS[file]
    case = model.check_cases[index]
    result = model.evaluate(case.inputs)
    assert case.outputs
    for signal in case.outputs:
        assert signal.tolerance is not None
        assert abs(result[signal.var_id] - signal.value) <= signal.tolerance, signal
    tol = max(s.tolerance for s in case.outputs)
    for signal in case.internal_values:
        assert abs(result[signal.var_id] - signal.value) <= tol * max(1.0, abs(signal.value)), signal


def test_compiled_matches_evaluate() -> None:
    model = MODELS["F16_aero.dml"]
    inputs = ("vt", "alpha", "beta", "p", "q", "r", "el", "ail", "rdr")
    fast = model.compile(inputs, model.outputs)
    values = (500.0, 7.3, -3.1, 0.2, -0.1, 0.05, -4.0, 6.0, -10.0)
    full = model.evaluate(dict(zip(inputs, values, strict=True)))
    assert fast(*values) == tuple(full[v] for v in model.outputs)
    assert model.compile(inputs, model.outputs) is fast  # compiled once


def test_control_law_with_sas_and_autopilot_off_gives_the_trim_surfaces() -> None:
    """SAS and autopilot off, centred stick: surfaces and power lever from the file's trim values."""
    model = MODELS["F16_control.dml"]
    result = model.evaluate({"sasOn": 0.0, "apOn": 0.0, "throttle": 0.0, "longStk": 0.0, "latStk": 0.0,
                             "pedal": 0.0, "altMsl": 10_000.0, "Vequiv": 287.8, "alpha": 2.65, "theta": 2.65})  # fmt: skip
    assert result["el"] == pytest.approx(-25.0 * 0.1296382327486013, rel=1e-12)
    assert result["ail"] == 0.0 and result["rdr"] == 0.0
    assert result["PWR"] == pytest.approx(13.90191130965607, rel=1e-12)
    pulled = model.evaluate({"sasOn": 0.0, "apOn": 0.0, "longStk": 0.5, "latStk": 0.2, "pedal": -0.1})
    assert pulled["el"] < result["el"]  # aft stick: trailing edge up
    assert pulled["ail"] == pytest.approx(-21.5 * 0.2) and pulled["rdr"] > 0.0


def test_gnc_evaluates_every_output_finite() -> None:
    model = MODELS["F16_gnc.dml"]
    result = model.evaluate({"sasOn": 0.0, "apOn": 0.0, "altMsl": 10_000.0, "Vequiv": 287.8})
    assert result["el"] == pytest.approx(-25.0 * 0.1296382327486013, rel=1e-12)
    assert all(math.isfinite(result[v]) for v in model.outputs)


def test_inertia_cg_at_25_percent_mac() -> None:
    model = MODELS["F16_inertia.dml"]
    assert model.evaluate({"CG_PCT_MAC": 25.0})["DXCG"] == pytest.approx(0.1 * 11.32)
    assert model.evaluate()["DXCG"] == 0.0  # file default 35 % = the moment reference


def dml(body: str) -> str:
    return f'<?xml version="1.0"?><DAVEfunc xmlns="http://daveml.org/2010/DAVEML"><fileHeader name="t"/>{body}</DAVEfunc>'


def calc(var_id: str, mathml: str, extra: str = "") -> str:
    return (f'<variableDef name="{var_id}" varID="{var_id}" units="nd" {extra}><calculation>'
            f'<math xmlns="http://www.w3.org/1998/Math/MathML">{mathml}</math></calculation></variableDef>')  # fmt: skip


def var(var_id: str, initial: float | None = None, extra: str = "") -> str:
    value = "" if initial is None else f' initialValue="{initial}"'
    return f'<variableDef name="{var_id}" varID="{var_id}" units="nd"{value} {extra}/>'


def ap(op: str, *args: str) -> str:
    return f"<apply><{op}/>{''.join(args)}</apply>"


def ci(name: str) -> str:
    return f"<ci>{name}</ci>"


def cn(value: float) -> str:
    return f"<cn>{value}</cn>"


OPERATORS = [
    (ap("plus", ci("x"), ci("y"), cn(1)), lambda x, y: x + y + 1),
    (ap("minus", ci("x")), lambda x, y: -x),
    (ap("minus", ci("x"), ci("y")), lambda x, y: x - y),
    (ap("times", ci("x"), ci("y"), cn(2)), lambda x, y: 2 * x * y),
    (ap("divide", ci("x"), ci("y")), lambda x, y: x / y),
    (ap("power", ci("y"), cn(2.5)), lambda x, y: y**2.5),
    (ap("abs", ci("x")), lambda x, y: abs(x)),
    (ap("sin", ci("x")), lambda x, y: math.sin(x)),
    (ap("cos", ci("x")), lambda x, y: math.cos(x)),
    (ap("tan", ci("x")), lambda x, y: math.tan(x)),
    (ap("arcsin", cn(0.3)), lambda x, y: math.asin(0.3)),
    (ap("arccos", cn(0.3)), lambda x, y: math.acos(0.3)),
    (ap("arctan", ci("x")), lambda x, y: math.atan(x)),
    (
        '<apply><csymbol definitionURL="http://daveml.org/function_spaces.html#atan2" encoding="text">atan2</csymbol>'
        f"{ci('x')}{ci('y')}</apply>",
        lambda x, y: math.atan2(x, y),
    ),
    (ap("exp", ci("x")), lambda x, y: math.exp(x)),
    (ap("ln", ci("y")), lambda x, y: math.log(y)),
    (f"<apply><log/><logbase>{cn(2)}</logbase>{ci('y')}</apply>", lambda x, y: math.log2(y)),
    (ap("floor", ci("x")), lambda x, y: math.floor(x)),
    (ap("ceiling", ci("x")), lambda x, y: math.ceil(x)),
    (ap("min", ci("x"), ci("y"), cn(0)), lambda x, y: min(x, y, 0)),
    (ap("max", ci("x"), ci("y")), lambda x, y: max(x, y)),
    (ap("quotient", cn(-7), cn(2)), lambda x, y: -3),
    (ap("rem", cn(-7), cn(2)), lambda x, y: -1),
    (ap("root", ci("y")), lambda x, y: math.sqrt(y)),
    (f"<apply><root/><degree>{cn(3)}</degree>{cn(-8)}</apply>", lambda x, y: -2.0),
    (ap("lt", ci("x"), ci("y")), lambda x, y: x < y),
    (ap("leq", ci("x"), ci("x")), lambda x, y: 1.0),
    (ap("gt", ci("x"), ci("y")), lambda x, y: x > y),
    (ap("geq", ci("x"), ci("y")), lambda x, y: x >= y),
    (ap("eq", ci("x"), ci("y")), lambda x, y: x == y),
    (ap("neq", ci("x"), ci("y")), lambda x, y: x != y),
    (ap("and", ap("lt", ci("x"), ci("y")), ap("gt", ci("y"), cn(0))), lambda x, y: x < y and y > 0),
    (ap("or", ap("gt", ci("x"), ci("y")), ap("gt", ci("y"), cn(0))), lambda x, y: x > y or y > 0),
    (ap("not", ap("lt", ci("x"), ci("y"))), lambda x, y: not x < y),
    (
        "<piecewise><piece>"
        + cn(1)
        + ap("lt", ci("x"), cn(0))
        + "</piece><piece>"
        + cn(2)
        + ap("lt", ci("x"), cn(1))
        + "</piece><otherwise>"
        + cn(3)
        + "</otherwise></piecewise>",
        lambda x, y: 1 if x < 0 else (2 if x < 1 else 3),
    ),
    ('<cn type="e-notation">1.5<sep/>3</cn>', lambda x, y: 1500.0),
    ("<pi/>", lambda x, y: math.pi),
]


@pytest.mark.parametrize("x", [-1.7, 0.4, 2.2])
def test_mathml_operators(x: float) -> None:
    body = var("x", x) + var("y", 3.3) + "".join(calc(f"o{k}", m) for k, (m, _) in enumerate(OPERATORS))
    result = parse_daveml(dml(body)).evaluate({"x": x})
    for k, (mathml, expected) in enumerate(OPERATORS):
        assert result[f"o{k}"] == pytest.approx(float(expected(x, 3.3)), rel=1e-12, abs=1e-15), mathml


TABLE = """
<breakpointDef bpID="A"><bpVals>0, 10, 20</bpVals></breakpointDef>
<breakpointDef bpID="B"><bpVals>-1 1</bpVals></breakpointDef>
<function name="f"><independentVarRef varID="a" min="0" max="20" extrapolate="{ext}" {interp}/>
  <independentVarRef varID="b" min="-1" max="1" extrapolate="neither"/><dependentVarRef varID="out"/>
  <functionDefn><griddedTableDef gtID="T"><breakpointRefs><bpRef bpID="A"/><bpRef bpID="B"/></breakpointRefs>
  <dataTable>{data}</dataTable></griddedTableDef></functionDefn></function>
"""


def table_model(ext: str = "neither", interp: str = "", data: str = "0 2, 10 12, 40 42"):
    body = var("a") + var("b") + var("out") + TABLE.format(ext=ext, interp=interp, data=data)
    return parse_daveml(dml(body)).compile(["a", "b"], ["out"])


def test_gridded_interpolation_and_extrapolation_rules() -> None:
    f = table_model()
    assert f(5.0, 0.0) == (6.0,)  # bilinear: (0+2+10+12)/4
    assert f(15.0, -1.0) == (25.0,)
    assert f(-5.0, 0.0) == (1.0,) and f(30.0, 0.0) == (41.0,)  # clipped at both ends
    assert f(0.0, 5.0) == (2.0,)
    assert table_model("min")(-5.0, -1.0) == (0.0,)  # extrapolation allowed, but min="0" still bounds a
    unbounded = TABLE.format(ext="both", interp="", data="0 2, 10 12, 40 42").replace('min="0" max="20"', "")
    g = parse_daveml(dml(var("a") + var("b") + var("out") + unbounded)).compile(["a", "b"], ["out"])
    assert g(-5.0, -1.0) == (-5.0,) and g(30.0, -1.0) == (70.0,)  # end segments extended
    assert table_model(interp='interpolate="floor"')(15.0, -1.0) == (10.0,)
    assert table_model(interp='interpolate="ceiling"')(11.0, -1.0) == (40.0,)
    assert table_model(interp='interpolate="discrete"')(14.0, -1.0) == (10.0,)
    assert math.isnan(f(math.nan, 0.0)[0])


def test_ungridded_table() -> None:
    body = (
        var("a")
        + var("b")
        + var("out")
        + """
    <function name="u"><independentVarRef varID="a" extrapolate="neither"/><independentVarRef varID="b"/>
    <dependentVarRef varID="out"/><functionDefn><ungriddedTableDef utID="U">
    <dataPoint>0 0 0</dataPoint><dataPoint>1 0 1</dataPoint><dataPoint>0 1 2</dataPoint><dataPoint>1 1 3</dataPoint>
    </ungriddedTableDef></functionDefn></function>"""
    )
    f = parse_daveml(dml(body)).compile(["a", "b"], ["out"])
    assert f(0.5, 0.5)[0] == pytest.approx(1.5)  # 1 a + 2 b is linear: exact on any triangulation
    assert f(0.25, 0.0)[0] == pytest.approx(0.25)
    assert f(5.0, 5.0)[0] == pytest.approx(3.0)  # outside the hull: the nearest point


def test_min_max_value_clamp_and_defaults() -> None:
    body = var("x", 5.0, 'minValue="0" maxValue="3"') + calc("y", ap("times", ci("x"), cn(2)), 'maxValue="4"')
    model = parse_daveml(dml(body))
    assert model.evaluate() == {"x": 3.0, "y": 4.0}
    assert model.evaluate({"x": -1.0}) == {"x": 0.0, "y": 0.0}
    assert model.inputs == ("x",)


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("<DAVEfunc><variableDef", r"'bad\.dml': XML: not well-formed XML"),
        (dml(calc("y", ci("nope"))), r"<variableDef varID='y'>: <ci> refers to undefined varID 'nope'"),
        (dml(var("x") + calc("y", ap("sinc", ci("x")))), r"<variableDef varID='y'> <apply><sinc/>: unsupported"),
        (dml(var("x") + calc("y", "<matrix/>")), r"<variableDef varID='y'> <matrix>: unsupported MathML element"),
        (dml(var("a") + var("b") + var("out") + TABLE.format(ext="neither", interp="", data="1 2 3")),
         r"<function name='f'> <griddedTableDef gtID='T'>: table size mismatch: 3 values for breakpoints 3 x 2 = 6"),
        (dml(calc("x", ci("y")) + calc("y", ci("x"))), r"circular definition x -> y -> x"),
        (dml(var("x") + var("x")), r"<variableDef varID='x'>: duplicate varID"),
        (dml('<breakpointDef bpID="A"><bpVals>1 0</bpVals></breakpointDef>'), r"<breakpointDef bpID='A'>: .*increasing"),
        (dml(var("a") + var("b") + var("out") + TABLE.format(ext="sideways", interp="", data="0 0 0 0 0 0")),
         r"unknown extrapolate 'sideways'"),
    ],
)  # fmt: skip
def test_malformed_files_name_file_and_element(text: str, pattern: str) -> None:
    with pytest.raises(DaveMLError, match=pattern) as info:
        parse_daveml(text, source="bad.dml")
    assert isinstance(info.value, ValueError)
    assert "bad.dml" in str(info.value)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DaveMLError, match=r"nothing\.dml.*cannot read"):
        load_daveml(tmp_path / "nothing.dml")
