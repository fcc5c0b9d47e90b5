"""AIAA S-119 (DAVE-ML 2.0) models: parse a ``DAVEfunc`` file, compile it once, evaluate it fast.

>>> model = load_daveml("F16_prop.dml")                       # doctest: +SKIP
>>> model.evaluate({"PWR": 50.0, "ALT": 0.0, "RMACH": 0.0})["FEX"]   # doctest: +SKIP
12680.0
>>> thrust = model.compile(["PWR", "ALT", "RMACH"], ["FEX"])   # positional, returns a tuple
>>> thrust(50.0, 0.0, 0.0)                                    # doctest: +SKIP
(12680.0,)

Variables are named by their ``varID``. Units are the file's own (see each variable's ``units``);
conversion to SI belongs to the caller. Errors in a file raise :class:`DaveMLError` naming the file
and the element.
"""

from simulator.daveml.errors import DaveMLError
from simulator.daveml.model import CheckCase, CheckSignal, DaveMLModel, load_daveml, parse_daveml

__all__ = ["CheckCase", "CheckSignal", "DaveMLError", "DaveMLModel", "load_daveml", "parse_daveml"]
