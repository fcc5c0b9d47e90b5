"""The propeller's operating point as source lines (FixedPitchPropeller.operating_point_source): written
into another function under other names it gives operating_point's numbers, bit for bit; and the
C172's generated rates carry its thrust."""

from __future__ import annotations

import math
import random

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.atmosphere import isa
from simulator.codegen import compile_function, indented
from simulator.messages import Controls

C172 = load_aircraft("c172")
PROP = C172.propeller


def test_the_source_written_in_elsewhere_is_operating_point() -> None:
    lines, namespace = PROP.operating_point_source("zz_", "t", "density", "speed")
    shared = {"math", "bisect_left", "bisect_right", "RHO0_KGPM3", "GAGG_FERRAR_OFFSET"}
    assert {name for name in namespace if not name.startswith("zz_")} == shared
    host = compile_function(
        "host",
        ["def host(t, density, speed):", *indented(lines), "    return zz_n, zz_thrust"],
        namespace,
    )
    rng = random.Random(11)
    cases = [(0.0, 1.2, 40.0), (-0.1, 1.2, 40.0), (1.0, 1.2, 0.0), (1.0, 1.2, -3.0), (1.0, 1.2, 1e-7)]
    cases += [(1.0, 0.1, 30.0), (1.0, 1.2, 200.0), (0.5, 1.0, 84.0)]  # no power for the speed: J held
    for _ in range(20000):
        cases.append((rng.uniform(-0.2, 1.2), rng.uniform(0.05, 1.4), rng.uniform(-10.0, 120.0)))
    for case in cases:
        assert host(*case) == PROP.operating_point(*case), case
    for case in ((math.nan, 1.2, 40.0), (1.0, math.nan, 40.0), (1.0, 1.2, math.nan)):
        for a, b in zip(host(*case), PROP.operating_point(*case), strict=True):
            assert a == b or (math.isnan(a) and math.isnan(b)), case


def test_the_c172_rates_carry_the_propeller_thrust() -> None:
    """The C172's forces (thrust written in) minus the same forces at zero throttle: the operating
    point's thrust along body x, and its moment about the CG from the thrust line's offset."""
    x = (0.0, 0.0, -1000.0, 50.0, 1.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) + (0.0,) * 6
    forces = airframe.dynamics(C172).forces
    powered, idle = forces(x, 0.0, 0.0, 0.0, 0.7), forces(x, 0.0, 0.0, 0.0, 0.0)
    thrust = PROP.operating_point(0.7, isa(1000.0).density_kgm3, 50.0)[1]
    assert thrust > 500.0
    assert powered[0] - idle[0] == thrust  # nothing else in fx depends on the throttle
    assert powered[4] - idle[4] == PROP.thrust_offset_z_m * thrust
    outputs = airframe.outputs(C172, x, Controls(0.0, 0.0, 0.0, 0.7))
    assert outputs.force_propulsion_body_n == (thrust, 0.0, 0.0)
