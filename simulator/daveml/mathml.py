"""MathML-content (the subset DAVE-ML uses) translated to one Python expression.

:func:`to_python` turns the single child of a ``<math>`` element into Python source over variables
named by ``name_of(varID)`` and the helpers in :data:`HELPERS`; it also returns the varIDs the
expression reads, so the caller can order the calculations. Relations give Python booleans, which
act as 1/0 in arithmetic; ``piecewise`` without ``otherwise`` gives NaN outside its pieces.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from xml.etree.ElementTree import Element

MATHML_NS = "http://www.w3.org/1998/Math/MathML"


class MathMLError(Exception):
    """Unsupported or malformed MathML; ``element`` is a short description of the offending element."""

    def __init__(self, element: str, problem: str) -> None:
        super().__init__(problem)
        self.element = element


def _quotient(a: float, b: float) -> float:
    return float(math.trunc(a / b))


def _root(x: float, degree: float) -> float:
    if x < 0.0 and float(degree).is_integer() and int(degree) % 2 == 1:
        return -((-x) ** (1.0 / degree))
    return math.pow(x, 1.0 / degree)


HELPERS: dict[str, object] = {
    "math": math,
    "_quotient": _quotient,
    "_root": _root,
    "_nan": math.nan,
    "_inf": math.inf,
}
"""Names the generated expressions may use besides the variables."""

_NARY = {"plus": " + ", "times": " * ", "and": " and ", "or": " or "}
_RELATIONS = {"lt": "<", "leq": "<=", "gt": ">", "geq": ">=", "eq": "==", "neq": "!="}
_UNARY = {
    "abs": "abs({})", "sin": "math.sin({})", "cos": "math.cos({})", "tan": "math.tan({})",
    "sec": "(1.0 / math.cos({}))", "csc": "(1.0 / math.sin({}))", "cot": "(1.0 / math.tan({}))",
    "arcsin": "math.asin({})", "arccos": "math.acos({})", "arctan": "math.atan({})",
    "sinh": "math.sinh({})", "cosh": "math.cosh({})", "tanh": "math.tanh({})",
    "exp": "math.exp({})", "ln": "math.log({})", "floor": "float(math.floor({}))",
    "ceiling": "float(math.ceil({}))", "not": "(not {})",
}  # fmt: skip
_BINARY = {
    "divide": "({} / {})", "power": "math.pow({}, {})", "quotient": "_quotient({}, {})",
    "rem": "math.fmod({}, {})", "atan2": "math.atan2({}, {})",
}  # fmt: skip
_CONSTANTS = {
    "pi": "math.pi", "exponentiale": "math.e", "notanumber": "_nan", "infinity": "_inf",
    "true": "True", "false": "False",
}  # fmt: skip


def local(tag: str) -> str:
    """Tag without its ``{namespace}``."""
    return tag.rsplit("}", 1)[-1]


def _describe(element: Element) -> str:
    text = (element.text or "").strip()
    return f"<{local(element.tag)}>{text}" if text else f"<{local(element.tag)}>"


def _number(element: Element) -> str:
    kind = element.get("type", "real")
    parts = [(element.text or "").strip()] + [(child.tail or "").strip() for child in element]
    try:
        if kind in ("real", "integer", "double"):
            value = float(parts[0])
        elif kind == "e-notation":
            value = float(parts[0]) * 10.0 ** float(parts[1])
        elif kind == "rational":
            value = float(parts[0]) / float(parts[1])
        else:
            raise MathMLError(_describe(element), f"unsupported <cn type={kind!r}>")
    except (ValueError, IndexError) as error:
        raise MathMLError(_describe(element), f"not a number: {' '.join(parts)!r}") from error
    return (
        repr(value)
        if math.isfinite(value)
        else ("_nan" if value != value else f"({'-' if value < 0 else ''}_inf)")
    )


def to_python(element: Element, name_of: Callable[[str], str]) -> tuple[str, set[str]]:
    """(Python expression, varIDs read) of one MathML content element."""
    reads: set[str] = set()

    def walk(node: Element) -> str:
        tag = local(node.tag)
        if tag == "ci":
            var_id = (node.text or "").strip()
            if not var_id:
                raise MathMLError("<ci>", "empty variable reference")
            reads.add(var_id)
            return name_of(var_id)
        if tag == "cn":
            return _number(node)
        if tag in _CONSTANTS:
            return _CONSTANTS[tag]
        if tag == "apply":
            return apply(node)
        if tag == "piecewise":
            return piecewise(node)
        raise MathMLError(_describe(node), "unsupported MathML element")

    def apply(node: Element) -> str:
        children = list(node)
        if not children:
            raise MathMLError("<apply>", "empty <apply>")
        head, args = (
            children[0],
            [walk(child) for child in children[1:] if local(child.tag) not in _QUALIFIERS],
        )
        qualifiers = {local(child.tag): child for child in children[1:] if local(child.tag) in _QUALIFIERS}
        op = local(head.tag)
        if op == "piecewise" and len(children) == 1:  # <apply><piecewise>...</piecewise></apply>
            return piecewise(head)
        if op == "csymbol":
            op = (head.text or "").strip()
            if op != "atan2":
                raise MathMLError(f"<csymbol>{op}", "unsupported csymbol (only atan2)")
        where = f"<apply><{op}/>"
        if op in _NARY:
            if not args:
                raise MathMLError(where, "needs at least one argument")
            if op == "plus" and len(args) == 1:
                return args[0]
            return "(" + _NARY[op].join(args) + ")"
        if op == "minus":
            if len(args) == 1:
                return f"(-{args[0]})"
            if len(args) == 2:
                return f"({args[0]} - {args[1]})"
            raise MathMLError(where, f"takes 1 or 2 arguments, got {len(args)}")
        if op in ("min", "max"):
            if not args:
                raise MathMLError(where, "needs at least one argument")
            return args[0] if len(args) == 1 else f"{op}({', '.join(args)})"
        if op == "xor":
            return "(" + " != ".join(f"bool({a})" for a in args) + ")"
        if op in _RELATIONS:
            if len(args) < 2:
                raise MathMLError(where, "needs at least two arguments")
            return "(" + f" {_RELATIONS[op]} ".join(args) + ")"
        if op == "root":
            if len(args) != 1:
                raise MathMLError(where, f"takes 1 argument, got {len(args)}")
            degree = walk(next(iter(qualifiers["degree"]))) if "degree" in qualifiers else "2.0"
            return f"math.sqrt({args[0]})" if degree == "2.0" else f"_root({args[0]}, {degree})"
        if op == "log":
            if len(args) != 1:
                raise MathMLError(where, f"takes 1 argument, got {len(args)}")
            base = walk(next(iter(qualifiers["logbase"]))) if "logbase" in qualifiers else "10.0"
            return f"math.log({args[0]}, {base})"
        if op in _UNARY:
            if len(args) != 1:
                raise MathMLError(where, f"takes 1 argument, got {len(args)}")
            return _UNARY[op].format(args[0])
        if op in _BINARY:
            if len(args) != 2:
                raise MathMLError(where, f"takes 2 arguments, got {len(args)}")
            return _BINARY[op].format(*args)
        raise MathMLError(where, "unsupported MathML operator")

    def piecewise(node: Element) -> str:
        pieces: list[tuple[str, str]] = []
        otherwise = "_nan"
        for child in node:
            tag = local(child.tag)
            parts = list(child)
            if tag == "piece":
                if len(parts) != 2:
                    raise MathMLError("<piece>", f"needs a value and a condition, got {len(parts)} elements")
                pieces.append((walk(parts[0]), walk(parts[1])))
            elif tag == "otherwise":
                if len(parts) != 1:
                    raise MathMLError("<otherwise>", f"needs one value, got {len(parts)} elements")
                otherwise = walk(parts[0])
            else:
                raise MathMLError(_describe(child), "unexpected element in <piecewise>")
        expression = otherwise
        for value, condition in reversed(pieces):
            expression = f"({value} if {condition} else {expression})"
        return expression

    return walk(element), reads


_QUALIFIERS = frozenset({"degree", "logbase"})
