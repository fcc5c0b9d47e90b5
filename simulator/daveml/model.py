"""A DAVE-ML ``DAVEfunc`` file: parsed once, compiled once into generated Python, evaluated fast.

What is read: ``fileHeader`` (name), ``variableDef`` (varID, name, units, initialValue, minValue,
maxValue, isInput/isOutput/isState/isStateDeriv, MathML ``calculation``), ``breakpointDef``,
``griddedTableDef`` and ``ungriddedTableDef`` (inline in a ``functionDefn`` or at top level and
referenced by ``griddedTableRef``/``ungriddedTableRef``), ``function`` (``independentVarRef`` with
min/max/extrapolate/interpolate, ``dependentVarRef``; or the simple ``independentVarPts``/
``dependentVarPts`` form) and ``checkData`` static shots.

A variable is computed by its calculation or by the function whose dependentVarRef names it; every
other variable is an input whose default is its initialValue (0 when none). minValue/maxValue
clamp a variable wherever it is set. The calculations are ordered by their dependencies
(topological sort; a cycle is an error) and :meth:`DaveMLModel.compile` emits one Python function
that runs just the calculations the requested outputs need, as straight-line code over local
variables. Linear gridded tables are interpolated inline: each breakpoint set is located once per
input and clip interval, and the tables over the same located axes share one cell fetch (see
:mod:`simulator.daveml.tables`); other tables are closures.
"""

from __future__ import annotations

import ast
import math
import re
import xml.etree.ElementTree as ET
from bisect import bisect_right
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from simulator.daveml import tables
from simulator.daveml.errors import DaveMLError
from simulator.daveml.mathml import HELPERS, MathMLError, local, to_python

_SPLIT = re.compile(r"[\s,]+")


@dataclass(frozen=True)
class Variable:
    """One ``variableDef`` (units as the file declares them)."""

    var_id: str
    name: str
    units: str
    initial_value: float | None
    minimum: float | None
    maximum: float | None
    is_input: bool
    is_output: bool
    is_state: bool
    description: str


@dataclass(frozen=True)
class CheckSignal:
    """An expected value of a variable in a check case; ``tolerance`` None where the file gives none."""

    var_id: str
    value: float
    tolerance: float | None


@dataclass(frozen=True)
class CheckCase:
    """A ``staticShot``: inputs (varID → value), expected outputs and internal values."""

    name: str
    inputs: Mapping[str, float]
    outputs: tuple[CheckSignal, ...]
    internal_values: tuple[CheckSignal, ...]


@dataclass(frozen=True)
class _Node:
    """How one computed variable gets its value: a Python expression over variables and table
    closures, or (``grid`` set, ``expression`` empty) a linear grid over the variables ``reads``."""

    expression: str
    reads: tuple[str, ...]
    grid: tables.LinearGrid | None = None


def _describe(element: ET.Element) -> str:
    tag = local(element.tag)
    for key in ("varID", "gtID", "utID", "bpID", "name"):
        if element.get(key) is not None:
            return f"<{tag} {key}={element.get(key)!r}>"
    return f"<{tag}>"


def _float(text: str | None, source: str, element: ET.Element, what: str) -> float | None:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError as error:
        raise DaveMLError(source, _describe(element), f"{what} {text!r} is not a number") from error


def _numbers(text: str | None, source: str, element: ET.Element) -> list[float]:
    items = [item for item in _SPLIT.split(text or "") if item]
    try:
        return [float(item) for item in items]
    except ValueError as error:
        raise DaveMLError(source, _describe(element), f"not a list of numbers: {error}") from error


class DaveMLModel:
    """A parsed and checked DAVE-ML model. Immutable after construction."""

    def __init__(self, root: ET.Element, source: str) -> None:
        self.source = source
        if local(root.tag) != "DAVEfunc":
            raise DaveMLError(source, f"<{local(root.tag)}>", "root element must be <DAVEfunc>")
        header = self._find(root, "fileHeader")
        self.name: str = header.get("name", "") if header is not None else ""
        self.variables: dict[str, Variable] = {}
        for element in self._iter(root, "variableDef"):
            variable = self._variable(element)
            if variable.var_id in self.variables:
                raise DaveMLError(source, _describe(element), "duplicate varID")
            self.variables[variable.var_id] = variable
        self._breakpoints = self._breakpoint_sets(root)
        self._tables: dict[str, object] = {}  # table name in the generated code -> callable
        self._nodes: dict[str, _Node] = {}
        top_gridded = {e.get("gtID"): e for e in self._iter(root, "griddedTableDef")}
        top_ungridded = {e.get("utID"): e for e in self._iter(root, "ungriddedTableDef")}
        for element in root:
            if local(element.tag) == "variableDef":
                self._calculation(element)
            elif local(element.tag) == "function":
                self._function(element, top_gridded, top_ungridded)
        self._order = self._topological_order()
        self.inputs: tuple[str, ...] = tuple(v for v in self.variables if v not in self._nodes)
        """varIDs not computed by the file (defaults: their initialValue, else 0)."""
        self.outputs: tuple[str, ...] = tuple(v.var_id for v in self.variables.values() if v.is_output)
        self.check_cases: tuple[CheckCase, ...] = self._check_cases(root)
        self._compiled: dict[tuple[tuple[str, ...], tuple[str, ...]], Callable[..., tuple[float, ...]]] = {}

    # ---------------------------------------------------------------------------------------------
    # parsing
    # ---------------------------------------------------------------------------------------------

    @staticmethod
    def _iter(parent: ET.Element, tag: str) -> Iterable[ET.Element]:
        return (child for child in parent if local(child.tag) == tag)

    @staticmethod
    def _find(parent: ET.Element, tag: str) -> ET.Element | None:
        return next((child for child in parent if local(child.tag) == tag), None)

    def _variable(self, element: ET.Element) -> Variable:
        var_id = element.get("varID")
        if not var_id:
            raise DaveMLError(self.source, _describe(element), "missing varID attribute")
        flags = {local(child.tag) for child in element}
        description = self._find(element, "description")
        return Variable(
            var_id=var_id,
            name=element.get("name", var_id),
            units=element.get("units", ""),
            initial_value=_float(element.get("initialValue"), self.source, element, "initialValue"),
            minimum=_float(element.get("minValue"), self.source, element, "minValue"),
            maximum=_float(element.get("maxValue"), self.source, element, "maxValue"),
            is_input="isInput" in flags,
            is_output="isOutput" in flags,
            is_state="isState" in flags,
            description=" ".join((description.text or "").split()) if description is not None else "",
        )

    def _breakpoint_sets(self, root: ET.Element) -> dict[str, list[float]]:
        sets: dict[str, list[float]] = {}
        for element in self._iter(root, "breakpointDef"):
            bp_id = element.get("bpID")
            if not bp_id:
                raise DaveMLError(self.source, _describe(element), "missing bpID attribute")
            values_element = self._find(element, "bpVals")
            values = _numbers(values_element.text if values_element is not None else "", self.source, element)
            problem = tables.check_breakpoints(values)
            if problem:
                raise DaveMLError(self.source, _describe(element), problem)
            sets[bp_id] = values
        return sets

    def _local_name(self, var_id: str) -> str:
        return f"v_{list(self.variables).index(var_id)}"

    def _check_var(self, var_id: str, element: ET.Element, role: str) -> None:
        if var_id not in self.variables:
            raise DaveMLError(self.source, _describe(element), f"{role} refers to undefined varID {var_id!r}")

    def _define(self, var_id: str, node: _Node, element: ET.Element) -> None:
        if var_id in self._nodes:
            raise DaveMLError(self.source, _describe(element), f"varID {var_id!r} is computed twice")
        self._nodes[var_id] = node

    def _calculation(self, element: ET.Element) -> None:
        calculation = self._find(element, "calculation")
        if calculation is None:
            return
        math_element = self._find(calculation, "math")
        children = list(math_element) if math_element is not None else []
        if len(children) != 1:
            raise DaveMLError(
                self.source, _describe(element), "<calculation> needs one <math> with one child"
            )
        var_id = element.get("varID", "")
        names: dict[str, str] = {}

        def name_of(ref: str) -> str:
            self._check_var(ref, element, "<ci>")
            names[ref] = self._local_name(ref)
            return names[ref]

        try:
            expression, reads = to_python(children[0], name_of)
        except MathMLError as error:
            raise DaveMLError(self.source, f"{_describe(element)} {error.element}", str(error)) from error
        self._define(var_id, _Node(expression, tuple(sorted(reads))), element)

    def _axes(
        self, function: ET.Element, refs: list[ET.Element], bps: Sequence[Sequence[float]] | None
    ) -> list:
        axes = []
        for k, ref in enumerate(refs):
            extrapolate = ref.get("extrapolate", "neither")
            interpolation = ref.get("interpolate", "linear")
            if extrapolate not in tables.EXTRAPOLATIONS:
                raise DaveMLError(self.source, _describe(function), f"unknown extrapolate {extrapolate!r}")
            if interpolation not in tables.INTERPOLATIONS:
                raise DaveMLError(
                    self.source, _describe(function), f"unsupported interpolate {interpolation!r}"
                )
            axes.append(
                tables.make_axis(
                    bps[k] if bps is not None else None,
                    _float(ref.get("min"), self.source, function, "min"),
                    _float(ref.get("max"), self.source, function, "max"),
                    extrapolate,
                    interpolation,
                )
            )
        return axes

    def _function(self, element: ET.Element, top_gridded: dict, top_ungridded: dict) -> None:
        where = _describe(element)
        dependent = self._find(element, "dependentVarRef")
        simple_in = self._find(element, "independentVarPts")
        simple_out = self._find(element, "dependentVarPts")
        if simple_in is not None and simple_out is not None:
            inputs = [simple_in.get("varID", "")]
            output = simple_out.get("varID", "")
            bp = _numbers(simple_in.text, self.source, element)
            values = _numbers(simple_out.text, self.source, element)
            problem = tables.check_breakpoints(bp)
            if problem or len(bp) != len(values):
                raise DaveMLError(
                    self.source, where, problem or f"{len(bp)} breakpoints but {len(values)} values"
                )
            axes = self._axes(element, [simple_in], [bp])
            table = tables.linear_grid([bp], values, axes) or tables.gridded([bp], values, axes)
        else:
            if dependent is None:
                raise DaveMLError(self.source, where, "missing <dependentVarRef>")
            output = dependent.get("varID", "")
            refs = list(self._iter(element, "independentVarRef"))
            inputs = [ref.get("varID", "") for ref in refs]
            definition = self._find(element, "functionDefn")
            if definition is None or not list(definition):
                raise DaveMLError(self.source, where, "missing <functionDefn>")
            table = self._table(element, definition[0], refs, top_gridded, top_ungridded)
        for var_id in [*inputs, output]:
            self._check_var(var_id, element, "function")
        if isinstance(table, tables.LinearGrid):
            self._define(output, _Node("", tuple(inputs), table), element)
            return
        name = f"_t{len(self._tables)}"
        self._tables[name] = table
        args = ", ".join(self._local_name(v) for v in inputs)
        self._define(output, _Node(f"{name}({args})", tuple(inputs)), element)

    def _table(
        self, function: ET.Element, spec: ET.Element, refs: list, top_gridded: dict, top_ungridded: dict
    ) -> tables.LinearGrid | Callable:
        tag = local(spec.tag)
        if tag == "griddedTableRef":
            spec = top_gridded.get(spec.get("gtID"))
            if spec is None:
                raise DaveMLError(self.source, _describe(function), "griddedTableRef to an undefined gtID")
            tag = "griddedTableDef"
        elif tag == "ungriddedTableRef":
            spec = top_ungridded.get(spec.get("utID"))
            if spec is None:
                raise DaveMLError(self.source, _describe(function), "ungriddedTableRef to an undefined utID")
            tag = "ungriddedTableDef"
        where = f"{_describe(function)} {_describe(spec)}"
        if tag == "griddedTableDef":
            bp_refs = self._find(spec, "breakpointRefs")
            bp_ids = [ref.get("bpID") for ref in self._iter(bp_refs, "bpRef")] if bp_refs is not None else []
            missing = [b for b in bp_ids if b not in self._breakpoints]
            if missing:
                raise DaveMLError(self.source, where, f"bpRef to undefined bpID {missing[0]!r}")
            if len(bp_ids) != len(refs):
                raise DaveMLError(
                    self.source, where, f"{len(bp_ids)} breakpoint sets but {len(refs)} independentVarRefs"
                )
            bps = [self._breakpoints[b] for b in bp_ids]
            data_element = self._find(spec, "dataTable")
            data = _numbers(data_element.text if data_element is not None else "", self.source, spec)
            size = math.prod(len(bp) for bp in bps)
            if len(data) != size:
                raise DaveMLError(
                    self.source,
                    where,
                    f"table size mismatch: {len(data)} values for breakpoints "
                    f"{' x '.join(str(len(bp)) for bp in bps)} = {size}",
                )
            axes = self._axes(function, refs, bps)
            return tables.linear_grid(bps, data, axes) or tables.gridded(bps, data, axes)
        if tag == "ungriddedTableDef":
            rows = [_numbers(p.text, self.source, spec) for p in self._iter(spec, "dataPoint")]
            if not rows or any(len(row) != len(refs) + 1 for row in rows):
                raise DaveMLError(
                    self.source,
                    where,
                    f"every <dataPoint> needs {len(refs)} independent values and one result",
                )
            points, values, axes = (
                [row[:-1] for row in rows],
                [row[-1] for row in rows],
                self._axes(function, refs, None),
            )
            if len(refs) > 1:
                return tables.ungridded(points, values, axes)
            try:
                bp, values = tables.sorted_points(points, values)
            except ValueError as error:
                raise DaveMLError(self.source, where, str(error)) from error
            grid = tables.linear_grid([bp], values, axes)
            return grid if grid is not None else tables.gridded([bp], values, axes)
        raise DaveMLError(self.source, where, "unsupported function definition")

    def _topological_order(self) -> list[str]:
        order: list[str] = []
        state: dict[str, int] = {}  # 1 visiting, 2 done

        def visit(var_id: str, path: list[str]) -> None:
            if state.get(var_id) == 2 or var_id not in self._nodes:
                return
            if state.get(var_id) == 1:
                cycle = " -> ".join([*path[path.index(var_id) :], var_id])
                raise DaveMLError(
                    self.source, f"<variableDef varID={var_id!r}>", f"circular definition {cycle}"
                )
            state[var_id] = 1
            for ref in self._nodes[var_id].reads:
                visit(ref, [*path, var_id])
            state[var_id] = 2
            order.append(var_id)

        for var_id in self._nodes:
            visit(var_id, [])
        return order

    def _resolve(self, signal: ET.Element, case: ET.Element) -> str:
        var_id_element = self._find(signal, "varID")
        if var_id_element is not None:
            key = (var_id_element.text or "").strip()
            if key in self.variables:
                return key
        else:
            name_element = self._find(signal, "signalName")
            key = (name_element.text or "").strip() if name_element is not None else ""
            matches = [v.var_id for v in self.variables.values() if v.name == key]
            if len(matches) == 1:
                return matches[0]
            if key in self.variables:
                return key
        raise DaveMLError(self.source, f"{_describe(case)} <signal>", f"no variable named {key!r}")

    def _signals(self, parent: ET.Element | None, case: ET.Element) -> tuple[CheckSignal, ...]:
        if parent is None:
            return ()
        signals = []
        for signal in self._iter(parent, "signal"):
            value_element = self._find(signal, "signalValue")
            value = _float(
                value_element.text if value_element is not None else None, self.source, case, "value"
            )
            if value is None:
                raise DaveMLError(self.source, f"{_describe(case)} <signal>", "missing <signalValue>")
            tol_element = self._find(signal, "tol")
            tol = _float(tol_element.text if tol_element is not None else None, self.source, case, "tol")
            signals.append(CheckSignal(self._resolve(signal, case), value, tol))
        return tuple(signals)

    def _check_cases(self, root: ET.Element) -> tuple[CheckCase, ...]:
        check = self._find(root, "checkData")
        if check is None:
            return ()
        cases = []
        for case in self._iter(check, "staticShot"):
            inputs = {s.var_id: s.value for s in self._signals(self._find(case, "checkInputs"), case)}
            cases.append(
                CheckCase(
                    name=case.get("name", f"case {len(cases) + 1}"),
                    inputs=inputs,
                    outputs=self._signals(self._find(case, "checkOutputs"), case),
                    internal_values=self._signals(self._find(case, "internalValues"), case),
                )
            )
        return tuple(cases)

    # ---------------------------------------------------------------------------------------------
    # evaluation
    # ---------------------------------------------------------------------------------------------

    def _assignment(self, var_id: str, expression: str) -> list[str]:
        """Statements setting ``var_id``'s local to ``expression`` clamped to its minValue/maxValue: the
        comparisons of ``min(max(expression, low), high)``, inline (NaN passes, as through min/max)."""
        name = self._local_name(var_id)
        lines = [] if expression == name else [f"{name} = {expression}"]
        variable = self.variables[var_id]
        if variable.minimum is not None:
            lines.append(f"{name} = {variable.minimum!r} if {variable.minimum!r} > {name} else {name}")
        if variable.maximum is not None:
            lines.append(f"{name} = {variable.maximum!r} if {variable.maximum!r} < {name} else {name}")
        return lines

    def default(self, var_id: str) -> float:
        """The value an input has when not given: its initialValue, else 0."""
        initial = self.variables[var_id].initial_value
        return 0.0 if initial is None else initial

    def compile(self, inputs: Sequence[str], outputs: Sequence[str]) -> Callable[..., tuple[float, ...]]:
        """A function ``f(*input_values) -> tuple(output_values)`` (file units), compiled once.

        ``inputs`` are varIDs set by the caller, positionally; any other input variable keeps its
        default. Only the calculations ``outputs`` depend on are run. Raises KeyError for an
        unknown varID and ValueError for an input that the file computes.
        """
        key = (tuple(inputs), tuple(outputs))
        compiled = self._compiled.get(key)
        if compiled is not None:
            return compiled
        lines, namespace = self._function_source(inputs, outputs)
        exec(compile("\n".join(lines), f"<daveml {self.source}>", "exec"), namespace)
        compiled = namespace["_compiled"]
        self._compiled[key] = compiled  # type: ignore[assignment]
        return compiled  # type: ignore[return-value]

    def inline_source(
        self, inputs: Mapping[str, str], outputs: Sequence[str], prefix: str
    ) -> tuple[list[str], dict[str, object], list[str]]:
        """:meth:`compile`'s code to be written into another generated function: source lines computing
        ``outputs`` (file units) from the ``inputs`` (varID → a Python expression of the host's locals),
        every name of the code (locals and globals) prefixed with ``prefix``; the globals it reads and
        the names of the locals that hold the outputs, in order. The same statements as
        :meth:`compile`'s (renamed in the syntax tree, so the arithmetic is the same)."""
        lines, namespace = self._function_source(list(inputs), outputs)
        function = ast.parse("\n".join(lines)).body[0]
        assert isinstance(function, ast.FunctionDef) and isinstance(function.body[-1], ast.Return)
        names = {argument.arg for argument in function.args.args} | set(namespace)
        names |= {
            node.id
            for node in ast.walk(function)
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)
        }

        class Prefix(ast.NodeTransformer):
            def visit_Name(self, node: ast.Name) -> ast.Name:
                renamed = prefix + node.id if node.id in names else node.id
                return ast.copy_location(ast.Name(renamed, node.ctx), node)

        result = function.body[-1].value
        assert isinstance(result, ast.Tuple)
        returned = [prefix + element.id for element in result.elts if isinstance(element, ast.Name)]
        if len(returned) != len(outputs):
            raise ValueError(f"{self.source}: an output of {list(outputs)} is not a plain variable")
        arguments = zip(function.args.args, inputs.values(), strict=True)
        lines = [f"{prefix}{argument.arg} = {expression}" for argument, expression in arguments]
        for statement in function.body[:-1]:
            lines += ast.unparse(Prefix().visit(statement)).splitlines()
        return lines, {prefix + name: value for name, value in namespace.items()}, returned

    def _function_source(
        self, inputs: Sequence[str], outputs: Sequence[str]
    ) -> tuple[list[str], dict[str, object]]:
        """The source lines of :meth:`compile`'s function ``_compiled`` and its globals."""
        for var_id in [*inputs, *outputs]:
            if var_id not in self.variables:
                raise KeyError(f"{self.source}: no variable {var_id!r}")
        computed_inputs = [v for v in inputs if v in self._nodes]
        if computed_inputs:
            raise ValueError(f"{self.source}: {computed_inputs[0]!r} is computed by the file, not an input")
        needed: set[str] = set()
        stack = list(outputs)
        while stack:
            var_id = stack.pop()
            if var_id in needed:
                continue
            needed.add(var_id)
            if var_id in self._nodes:
                stack.extend(self._nodes[var_id].reads)
        # the given inputs are the parameters, under their variables' local names
        lines = [f"def _compiled({', '.join(self._local_name(v) for v in inputs)}):"]
        for var_id in self.inputs:
            if var_id in needed:
                value = self._local_name(var_id) if var_id in inputs else repr(self.default(var_id))
                lines.extend(f"    {line}" for line in self._assignment(var_id, value))
        order = [v for v in self._order if v in needed]
        grids = _GridCode({v: self._nodes[v] for v in order if self._nodes[v].grid}, self._local_name)
        for var_id in order:
            node = self._nodes[var_id]
            expression = node.expression
            if node.grid is not None:
                statements, expression = grids.source(var_id)
                lines.extend(f"    {line}" for line in statements)
            lines.extend(f"    {line}" for line in self._assignment(var_id, expression))
        names = [self._local_name(v) for v in outputs]
        lines.append(f"    return ({', '.join(names)}{',' if len(names) == 1 else ''})")
        return lines, {**HELPERS, **self._tables, **grids.namespace}

    def evaluate(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """Every variable (varID → value, file units) for the given inputs (others at defaults)."""
        values = dict(values or {})
        unknown = [v for v in values if v not in self.variables]
        if unknown:
            raise KeyError(f"{self.source}: no variable {unknown[0]!r}")
        names = tuple(values)
        everything = tuple(self.variables)
        result = self.compile(names, everything)(*(float(values[n]) for n in names))
        return {var_id: float(value) for var_id, value in zip(everything, result, strict=True)}


class _GridCode:
    """The linear-grid look-ups of one generated function.

    ``nodes`` (output varID → node with a grid, in the order the code computes them) are grouped by
    their located axes (breakpoints, input, clip interval): each axis is located once, before the
    first table that needs it, and each group's cell is fetched once, as one tuple holding every
    member's numbers. :attr:`namespace` holds the data the code refers to.
    """

    def __init__(self, nodes: Mapping[str, _Node], local_name: Callable[[str], str]) -> None:
        self.namespace: dict[str, object] = {"_bisect": bisect_right}
        self._local_name = local_name
        self._nodes = nodes
        self._axes: dict[tuple, tuple[str, str]] = {}  # axis key -> (index, weight) local names
        self._emitted: set[tuple] = set()
        groups: dict[tuple, list[str]] = {}
        for var_id, node in nodes.items():
            groups.setdefault(self._group_key(node), []).append(var_id)
        self._coefficients: dict[str, list[str]] = {}  # output varID -> names of its cell's numbers
        self._group_of: dict[str, tuple[tuple, str]] = {}  # output varID -> (group key, fetch statement)
        self._temporaries = 0
        for g, (key, members) in enumerate(groups.items()):
            names: list[str] = []
            for var_id in members:
                size = len(nodes[var_id].grid.cells[0])  # type: ignore[union-attr]
                self._coefficients[var_id] = [f"_c{g}_{len(names) + m}" for m in range(size)]
                names += self._coefficients[var_id]
            cells = zip(*(nodes[v].grid.cells for v in members), strict=True)  # type: ignore[union-attr]
            self.namespace[f"_g{g}"] = tuple(sum(cell, ()) for cell in cells)
            fetch = f"{', '.join(names)}, = _g{g}[{{}}]"
            for var_id in members:
                self._group_of[var_id] = (key, fetch)

    @staticmethod
    def _group_key(node: _Node) -> tuple:
        grid = node.grid
        assert grid is not None
        return tuple(
            (bp, var_id, axis.low, axis.high)
            for bp, var_id, axis in zip(grid.breakpoints, node.reads, grid.axes, strict=True)
        )

    def _temporary(self) -> str:
        self._temporaries += 1
        return f"_a{self._temporaries}"

    def source(self, var_id: str) -> tuple[list[str], str]:
        """(statements to run first, expression) of the value of the grid that computes ``var_id``."""
        key, fetch = self._group_of[var_id]
        grid = self._nodes[var_id].grid
        assert grid is not None
        lines = []
        for axis_key, axis, segments in zip(key, grid.axes, grid.segments, strict=True):
            if axis_key not in self._axes:
                a = len(self._axes)
                self._axes[axis_key] = (f"_i{a}", f"_w{a}")
                self.namespace[f"_p{a}"], self.namespace[f"_s{a}"] = list(axis_key[0]), segments
                names = (f"_p{a}", f"_s{a}", *self._axes[axis_key])
                lines.append(tables.locate_source(self._local_name(axis_key[1]), axis, axis_key[0], names))
        if key not in self._emitted:
            self._emitted.add(key)
            index, stride = [], 1
            for axis_key in reversed(key):
                index.append(
                    self._axes[axis_key][0] if stride == 1 else f"{stride} * {self._axes[axis_key][0]}"
                )
                stride *= len(axis_key[0]) - 1
            lines.append(fetch.format(" + ".join(reversed(index))))
        weights = [self._axes[axis_key][1] for axis_key in key]
        statements, expression = tables.interpolation_source(
            self._coefficients[var_id], weights, self._temporary
        )
        return lines + statements, expression


def parse_daveml(text: str | bytes, source: str = "<string>") -> DaveMLModel:
    """A model from the text of a DAVE-ML file; ``source`` names it in errors."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise DaveMLError(source, "XML", f"not well-formed XML ({error})") from error
    return DaveMLModel(root, source)


def load_daveml(path: str | Path) -> DaveMLModel:
    """A model from a DAVE-ML file: a path, or the name of a file shipped in ``simulator/data/daveml``."""
    candidate = Path(path)
    if not candidate.exists() and candidate.parent == Path("."):
        from importlib import resources

        resource = resources.files("simulator").joinpath("data").joinpath("daveml").joinpath(str(path))
        if resource.is_file():
            return parse_daveml(resource.read_bytes(), source=str(path))
    try:
        data = candidate.read_bytes()
    except OSError as error:
        raise DaveMLError(str(path), "file", f"cannot read: {error.strerror or error}") from error
    return parse_daveml(data, source=str(path))
