"""An aircraft flown from DAVE-ML aero, propulsion and inertia files (the F-16 as NASA ships it).

The files keep their imperial units and degrees; everything is converted here, once per evaluation,
to SI at the edge (ft → m, slug → kg, lbf → N, deg → rad). Aero: body-axis coefficients
(``cx cy cz cl cm cn``) about the moment reference centre from true airspeed (ft/s), α, β (deg),
body rates (rad/s) and the surface positions (deg). Moments are moved to the CG with the inertia
file's CG position (``DXCG, DYCG, DZCG``, ft, from ``vrsPositionOfCM`` in % MAC): M_cg = M_mrc + r × F
with r = −(DXCG, DYCG, DZCG) (MRC relative to CG, body FRD). Propulsion: thrust tables in power
lever angle (%), altitude (ft) and Mach, evaluated at the engine's power state (see
:mod:`simulator.propulsion`; the throttle 0–1 commands PLA = 100 × throttle, the gearing of
``F16_control.dml``). No engine angular momentum (the files give none).

State layout (17 floats, + 2 per gear leg): the 13 rigid-body states of :mod:`simulator.rigid_body`,
then the elevator, aileron and rudder positions (rad; first-order actuators,
:mod:`simulator.actuators`), then the engine power state (percent), then, with landing gear, each
leg's tyre deflections along and across the wheel (m, :mod:`simulator.gear`).

Landing gear (optional, :mod:`simulator.gear`, from the aircraft file's ``[gear.*]`` tables): the
wheel forces of :func:`simulator.gear.gear_reactions` join the aero and engine forces in :meth:`rates`
when the CG is within ``GEAR_REACH_M`` of the ground, as in the derivative model, and the tyre
deflections' rates end the state rates; the rudder command steers (fraction of ``rudder.max_rad``),
``brake`` 0..1 brakes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from simulator.actuators import Actuator
from simulator.atmosphere import ISA_NAMESPACE, ISA_SOURCE
from simulator.codegen import FunctionSource, compile_function, indented
from simulator.daveml.model import DaveMLModel
from simulator.gear import (
    GEAR_SOURCE_NAMESPACE,
    WITH_GEAR_FORCES_SOURCE,
    LandingGear,
    n_tyre_states,
    rest_deflections,
)
from simulator.propulsion import power_rate
from simulator.rigid_body import (
    AIR_RELATIVE_OF_STATE_SOURCE,
    ATTITUDE_TERMS_SOURCE,
    RIGID_BODY_LOCALS,
    RIGID_BODY_NAMESPACE,
    TRANSLATIONAL_ACCELERATION_SOURCE,
    MassProperties,
    State,
    inertia_tensor,
    rigid_body_rates_source,
)

FT_M = 0.3048
SLUG_KG = 14.59390294
LBF_N = 4.4482216152605
SLUGFT2_KGM2 = SLUG_KG * FT_M * FT_M
DEG = math.pi / 180.0
_V_MIN_MPS = 1e-3

AERO_INPUTS = ("vt", "alpha", "beta", "p", "q", "r", "el", "ail", "rdr")
AERO_OUTPUTS = ("cx", "cy", "cz", "cl", "cm", "cn")
PROP_INPUTS = ("PWR", "ALT", "RMACH")
PROP_OUTPUTS = ("FEX", "FEY", "FEZ", "TEL", "TEM", "TEN")
N_STATES = 17
"""State length without landing gear (the gear adds ``gear.n_tyre_states``)."""


@dataclass(frozen=True)
class DaveMLAircraft:
    """An aircraft whose aero, propulsion and mass come from DAVE-ML models (SI at this interface)."""

    key: str
    name: str
    aero: DaveMLModel = field(repr=False, compare=False)
    propulsion: DaveMLModel = field(repr=False, compare=False)
    inertia: DaveMLModel = field(repr=False, compare=False)
    cg_percent_mac: float
    elevator: Actuator
    aileron: Actuator
    rudder: Actuator
    alpha_stall_rad: float
    trim_altitude_m: float
    trim_tas_mps: float
    gear: LandingGear | None = None
    mass_properties: MassProperties = field(init=False, repr=False, compare=False)
    n_states: int = field(init=False, default=N_STATES)

    def __post_init__(self) -> None:
        i = self.inertia.evaluate({"CG_PCT_MAC": self.cg_percent_mac})
        inertia = inertia_tensor(
            *(i[k] * SLUGFT2_KGM2 for k in ("XIXX", "XIYY", "XIZZ", "XIXY", "XIZX", "XIYZ"))
        )
        object.__setattr__(self, "mass_properties", MassProperties(i["XMASS"] * SLUG_KG, inertia))
        object.__setattr__(self, "n_states", N_STATES + n_tyre_states(self.gear))
        object.__setattr__(self, "_cg_m", (i["DXCG"] * FT_M, i["DYCG"] * FT_M, i["DZCG"] * FT_M))
        a = self.aero.evaluate()
        geometry = (a["sref"] * FT_M * FT_M, a["bspan"] * FT_M, a["cbar"] * FT_M)
        object.__setattr__(self, "_geometry", geometry)
        object.__setattr__(self, "_aero_fn", self.aero.compile(AERO_INPUTS, AERO_OUTPUTS))
        object.__setattr__(self, "_prop_fn", self.propulsion.compile(PROP_INPUTS, PROP_OUTPUTS))
        object.__setattr__(self, "_propulsion_fn", _propulsion_function(self))
        object.__setattr__(self, "_forces_fn", _forces_function(self))
        object.__setattr__(self, "_rates_source", _rates_source(self))
        object.__setattr__(self, "_rates_fn", self._rates_source.compile("rates"))  # type: ignore[attr-defined]

    @property
    def mass_kg(self) -> float:
        return self.mass_properties.mass_kg

    @property
    def wing_area_m2(self) -> float:
        return self._geometry[0]  # type: ignore[attr-defined]

    @property
    def elevator_max_rad(self) -> float:
        return self.elevator.max_rad

    @property
    def aileron_max_rad(self) -> float:
        return self.aileron.max_rad

    @property
    def rudder_max_rad(self) -> float:
        return self.rudder.max_rad

    def equilibrium_extra(self, de: float, da: float, dr: float, throttle: float) -> tuple[float, ...]:
        """Actuator and engine states at rest on these commands, and unloaded tyres (for trim)."""
        return (
            *self.elevator.equilibrium(de),
            *self.aileron.equilibrium(da),
            *self.rudder.equilibrium(dr),
            100.0 * throttle,
            *rest_deflections(self.gear),
        )

    def trim_guess(self, altitude_m: float, tas_mps: float) -> tuple[float, float, float]:
        """(α rad, δe rad, throttle) to start the trim solver from."""
        return 3.0 * DEG, -3.0 * DEG, 0.2

    def forces(self, x: State, de: float, da: float, dr: float, throttle: float) -> tuple:
        """(fx, fy, fz N, mx, my, mz N·m about the CG, α, β rad, V m/s, q̄ Pa, a m/s); commands unused
        except through the state (the surfaces are at their actuator positions)."""
        return self._forces_fn(x)  # type: ignore[attr-defined]

    def propulsion_forces(self, x: State, mach: float) -> tuple[float, float, float, float, float, float]:
        """The engine's force (N) and moment about the CG (N·m), body axes, at the power state ``x[16]``
        (percent), the altitude ``-x[2]`` and ``mach``."""
        return self._propulsion_fn(x, mach)  # type: ignore[attr-defined]

    def rates(
        self,
        x: State,
        de: float,
        da: float,
        dr: float,
        throttle: float,
        xa: State | None = None,
        brake: float = 0.0,
    ) -> State:
        """All state rates (SI; power state in percent/s) under these surface and throttle commands
        (rad, throttle 0..1), with the wheel brakes ``brake`` 0..1. The aero and engine forces are those
        of ``xa``, the state relative to the air (default ``x``: still air); the kinematics and the gear
        are those of ``x``."""
        return self._rates_fn(x, de, da, dr, throttle, xa, brake)  # type: ignore[attr-defined]


# The hot path, compiled once per aircraft from source lines with its numbers bound as globals.


FT_LBF_NM = FT_M * LBF_N


def _propulsion_source(aircraft: DaveMLAircraft) -> tuple[list[str], dict[str, object]]:
    """The engine's force (tx, ty, tz N) and moment about the CG (tl, tm, tn N·m), body axes, at the
    power state ``xa[16]`` (percent), the altitude ``-xa[2]`` and the local ``mach``, as source lines
    (the engine tables' generated code written in, :meth:`DaveMLModel.inline_source`) and their
    globals: the one copy behind :meth:`DaveMLAircraft.propulsion_forces` and the forces."""
    inputs = dict(zip(PROP_INPUTS, ("xa[16]", "-xa[2] / FT_M", "mach"), strict=True))
    lines, namespace, outputs = aircraft.propulsion.inline_source(inputs, PROP_OUTPUTS, "engine_")
    tx, ty, tz, tl, tm, tn = outputs
    lines += [
        f"tx, ty, tz = {tx} * LBF_N, {ty} * LBF_N, {tz} * LBF_N",
        f"tl, tm, tn = {tl} * FT_LBF_NM, {tm} * FT_LBF_NM, {tn} * FT_LBF_NM",
    ]
    return lines, {**namespace, "FT_M": FT_M, "LBF_N": LBF_N, "FT_LBF_NM": FT_LBF_NM}


def _propulsion_function(aircraft: DaveMLAircraft) -> Callable[[State, float], tuple]:
    """:meth:`DaveMLAircraft.propulsion_forces` of ``aircraft``."""
    lines, namespace = _propulsion_source(aircraft)
    source = ["def propulsion(xa, mach):", *indented(lines), "    return tx, ty, tz, tl, tm, tn"]
    return compile_function("propulsion", source, namespace)


_AERO_ARGUMENTS = (
    "vt / FT_M", "alpha / DEG", "beta / DEG", "pa", "qa", "ra", "xa[13] / DEG", "xa[14] / DEG",
    "xa[15] / DEG",
)  # fmt: skip
"""The aero tables' inputs (``AERO_INPUTS``, file units) as expressions of the forces' locals."""


def _forces_source(aircraft: DaveMLAircraft) -> tuple[list[str], dict[str, object]]:
    """The aero and engine forces of the air-relative state ``xa`` as source lines: body force (fx, fy,
    fz N) and moment about the CG (mx, my, mz N·m), α, β (rad), V (m/s), q̄ (Pa) and the speed of
    sound ``a_sound`` (m/s); and their globals. The one copy behind :meth:`DaveMLAircraft.forces` and
    the generated rates."""
    inputs = dict(zip(AERO_INPUTS, _AERO_ARGUMENTS, strict=True))
    aero_lines, aero_namespace, (cx, cy, cz, cl, cm, cn) = aircraft.aero.inline_source(
        inputs, AERO_OUTPUTS, "aero_"
    )
    engine_lines, engine_namespace = _propulsion_source(aircraft)
    lines = [
        "h = -xa[2]",
        "if h == h:",
        "    isa_h, isa_dt = h, 0.0",
        *indented(ISA_SOURCE),
        "    vt2 = ua * ua + va * va + wa * wa",
        "    vt = sqrt(vt2)",
        "    vs = vt if vt > _V_MIN_MPS else _V_MIN_MPS",
        "    alpha = atan2(wa, ua)",
        "    sb = va / vs",
        "    beta = asin(sb if -1.0 <= sb <= 1.0 else (1.0 if sb > 0.0 else -1.0))",
        *indented(aero_lines),
        "    a_sound = isa_a",
        "    mach = vt / a_sound",
        *indented(engine_lines),
        "    qbar = 0.5 * isa_rho * vt2",
        "    qs = qbar * s",
        f"    ax, ay, az = qs * {cx}, qs * {cy}, qs * {cz}",
        "    fx, fy, fz = ax + tx, ay + ty, az + tz",
        "    # r = MRC relative to CG = -(dx, dy, dz); M += r x F_aero",
        f"    mx = qs * b * {cl} + (-dy * az + dz * ay) + tl",
        f"    my = qs * c * {cm} + (-dz * ax + dx * az) + tm",
        f"    mz = qs * b * {cn} + (-dx * ay + dy * ax) + tn",
        "else:  # a NaN altitude propagates (see airframe.is_finite), not raises",
        "    fx = fy = fz = mx = my = mz = alpha = beta = vt = qbar = a_sound = NAN",
    ]
    s, b, c = aircraft._geometry  # type: ignore[attr-defined]
    dx, dy, dz = aircraft._cg_m  # type: ignore[attr-defined]
    namespace = {
        **aero_namespace,
        **engine_namespace,
        **ISA_NAMESPACE,
        "sqrt": math.sqrt,
        "atan2": math.atan2,
        "asin": math.asin,
        "NAN": math.nan,
        "DEG": DEG,
        "_V_MIN_MPS": _V_MIN_MPS,
        "s": s,
        "b": b,
        "c": c,
        "dx": dx,
        "dy": dy,
        "dz": dz,
    }
    return lines, namespace


def _forces_function(aircraft: DaveMLAircraft) -> Callable[[State], tuple]:
    """:meth:`DaveMLAircraft.forces` of ``aircraft`` as a function of the state alone."""
    lines, namespace = _forces_source(aircraft)
    source = [
        "def forces(xa):",
        f"    {AIR_RELATIVE_OF_STATE_SOURCE}",
        *indented(lines),
        "    return fx, fy, fz, mx, my, mz, alpha, beta, vt, qbar, a_sound",
    ]
    return compile_function("forces", source, namespace)


def _rates_source(aircraft: DaveMLAircraft) -> FunctionSource:
    """:meth:`DaveMLAircraft.rates` of ``aircraft`` as a function source, (x, de, da, dr, thr, xa=None,
    brake=0.0), with the forces (:func:`_forces_source`, the DAVE-ML tables' code included), the gear's
    hook, the rigid body's equations and the actuators' written in (:mod:`simulator.gear`'s,
    :mod:`simulator.rigid_body`'s and :meth:`simulator.actuators.Actuator.rates_source`'s source
    lines)."""
    props = aircraft.mass_properties
    forces_lines, forces_namespace = _forces_source(aircraft)
    namespace = {
        **forces_namespace,
        **GEAR_SOURCE_NAMESPACE,
        **RIGID_BODY_NAMESPACE,
        "power_rate": power_rate,
        "gear": aircraft.gear,
        "tyre_start": N_STATES,
        "rudder_max_rad": aircraft.rudder.max_rad,
        "inv_mass": 1.0 / props.mass_kg,
    }
    actuator_lines, actuator_rates = [], []
    surfaces = (("elevator", "el", "de"), ("aileron", "ail", "da"), ("rudder", "rdr", "dr"))
    for name, position, command in surfaces:  # one actuator state each (order 1, see N_STATES)
        lines, names, rates = getattr(aircraft, name).rates_source(name, (position,), command)
        actuator_lines += lines
        namespace.update(names)
        actuator_rates += rates
    rigid_body_lines, rigid_body_rates, inertia = rigid_body_rates_source(props.flat)
    namespace.update(inertia)
    rates = (*rigid_body_rates, *actuator_rates, "power_rate(power, 100.0 * thr)", "*tail")
    return FunctionSource(
        "x, de, da, dr, thr, xa=None, brake=0.0",
        [
            *forces_lines,
            "steer_fraction = dr / rudder_max_rad",
            *WITH_GEAR_FORCES_SOURCE,
            f"{RIGID_BODY_LOCALS}, el, ail, rdr, power = x[3:17]",
            *ATTITUDE_TERMS_SOURCE,
            *TRANSLATIONAL_ACCELERATION_SOURCE,
            *rigid_body_lines,
            *actuator_lines,
        ],
        rates,
        namespace,
        ("if xa is None:", "    xa = x", AIR_RELATIVE_OF_STATE_SOURCE),
    )
