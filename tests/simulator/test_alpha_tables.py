"""Rate derivatives tabled in α (simulator/alpha_tables.py, an aircraft file's [aero_by_alpha]): the
lookup between and beyond the breakpoints, the generated lookup against it, bad tables refused by name,
and the airframe flying a tabled model as the constant model with the tables' values at that α. The
C172's tables against JSBSim's c172p: tests/simulator/test_c172.py (doublets), test_linearise.py."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.alpha_tables import SOURCE_NAMES, AlphaTables
from simulator.flaps import configured
from simulator.trim import trim_straight_level

C172 = load_aircraft("c172")
THREE = AlphaTables((-0.1, 0.0, 0.2), ("croll_rhat_nd", "cn_phat_nd"), ((0.1, 0.2, 0.6), (-0.05, 0.0, 0.1)))


def test_the_lookup_is_linear_between_breakpoints_and_held_beyond() -> None:
    assert THREE.at(-0.05) == pytest.approx({"croll_rhat_nd": 0.15, "cn_phat_nd": -0.025}, rel=1e-12)
    assert THREE.at(0.1) == pytest.approx({"croll_rhat_nd": 0.4, "cn_phat_nd": 0.05}, rel=1e-12)
    assert THREE.at(0.0) == {"croll_rhat_nd": 0.2, "cn_phat_nd": 0.0}
    assert THREE.at(-1.0) == {"croll_rhat_nd": 0.1, "cn_phat_nd": -0.05}
    assert THREE.at(1.0) == {"croll_rhat_nd": 0.6, "cn_phat_nd": 0.1}


def test_the_generated_lookup_is_the_lookup() -> None:
    namespace: dict[str, float] = {}
    code = compile("\n".join(THREE.source("alpha")), "<alpha tables>", "exec")
    for alpha in np.linspace(-0.3, 0.4, 71):
        namespace["alpha"] = float(alpha)
        exec(code, {}, namespace)  # our own generated lines
        expected = THREE.at(float(alpha))
        for name, value in expected.items():
            assert namespace[f"{SOURCE_NAMES[name]}_alpha"] == pytest.approx(value, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize(
    ("alpha", "names", "values", "message"),
    [
        ((0.0,), ("cy_phat_nd",), ((1.0,),), "at least two increasing"),
        ((0.1, 0.0), ("cy_phat_nd",), ((1.0, 2.0),), "at least two increasing"),
        ((0.0, 0.1), (), (), "no coefficient given"),
        ((0.0, 0.1), ("cm_qhat_nd",), ((1.0, 2.0),), "'cm_qhat_nd' cannot be tabled"),
        ((0.0, 0.1), ("cy_rhat_nd",), ((1.0, 2.0, 3.0),), "cy_rhat_nd has 3 values for 2"),
        ((0.0, 0.1), ("cy_rhat_nd",), ((1.0, math.nan),), "finite"),
    ],
)
def test_bad_tables_are_refused_by_name(alpha, names, values, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        AlphaTables(alpha, names, values)


@pytest.mark.parametrize(
    ("flap_deg", "tas_mps"), [(0.0, 30.0), (0.0, 45.0), (0.0, 60.0), (30.0, 28.0), (30.0, 35.0), (30.0, 45.0)]
)
def test_the_airframe_flies_the_tables_at_its_alpha(flap_deg: float, tas_mps: float) -> None:
    """The C172 (its CYp, CYr and Clr tabled) with sideslip, roll and yaw rate gives the rates of the
    same model with those three constants at the state's α, to round-off: beyond, between and before
    the breakpoints (trim α 0.15, 0.036, −0.006 rad at 30, 45 and 60 m/s clean; 0.11, 0.031, −0.030 rad
    at 28, 35 and 45 m/s with the flaps at 30°, their increments added to the tables)."""
    tabled = configured(C172, flap_deg) if flap_deg else C172
    trim = trim_straight_level(tabled, 1000.0, tas_mps)
    x = list(trim.state)
    x[4], x[10], x[12] = 1.5, 0.2, -0.1
    x = tuple(x)
    alpha = airframe.outputs(tabled, x, trim.controls).alpha_rad
    constants = dataclasses.replace(C172, alpha_tables=None, **C172.alpha_tables.at(alpha))
    constants = configured(constants, flap_deg) if flap_deg else constants
    ours = airframe.derivatives(tabled, x, trim.controls)
    theirs = airframe.derivatives(constants, x, trim.controls)
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)
    no_tables = dataclasses.replace(C172, alpha_tables=None)
    no_tables = configured(no_tables, flap_deg) if flap_deg else no_tables
    moments = airframe.derivatives(no_tables, x, trim.controls)[10:13]
    assert np.max(np.abs(np.subtract(moments, ours[10:13]))) > 1e-3  # the tables do act
