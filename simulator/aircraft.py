"""Aircraft models: immutable data records, loaded from TOML aircraft files.

Two kinds of file, told apart by their sections: a derivative model (below, :class:`FixedWingModel`)
and a DAVE-ML aircraft (a ``[daveml]`` section, :class:`simulator.daveml.aircraft.DaveMLAircraft`;
see :func:`parse_daveml_aircraft` for its keys). Both give the airframe, trim and sim node the same
surface: ``key``, ``name``, ``mass_properties``, ``elevator_max_rad``/``aileron_max_rad``/
``rudder_max_rad``, ``alpha_stall_rad``, ``trim_altitude_m``/``trim_tas_mps``.

An aircraft file (``simulator/data/aircraft/<name>.toml``, read with :mod:`tomllib`) has the sections
``[mass]``, ``[geometry]``, ``[aero]``, ``[propulsion]``, ``[limits]`` and an optional ``[trim]``;
every key states its unit in its name (``mass_kg``, ``wing_area_m2``, ``cl_alpha_per_rad``; ``_nd``
marks a nondimensional number). The keys are the field names of :class:`FixedWingModel`. The moment
coefficients are about the CG unless ``[aero]`` gives another point, ``moment_reference_x_m``,
``_y_m``, ``_z_m`` (body axes from the CG; optional, 0 by default): JSBSim's aerodynamic reference
point, where the aerodynamic force then acts.

``[propulsion]`` is the simple thrust law along body x through the CG: constant power
(``max_power_w``, ``prop_efficiency_nd``, ``static_speed_mps``) or constant thrust (``max_thrust_n``
alone), each with the Gagg–Ferrar density lapse (see :mod:`simulator.airframe`).

Optional sections of a derivative model:

* ``[propeller]`` (instead of ``[propulsion]``): a piston engine and fixed-pitch propeller,
  :class:`simulator.propulsion.FixedPitchPropeller`: ``diameter_m``, ``rated_power_w`` (sea level),
  ``rated_speed_rpm`` (at rated power), ``thrust_offset_z_m`` (thrust line below the CG) and the
  arrays ``advance_ratio_nd`` (from 0, increasing), ``thrust_coefficient_nd``,
  ``power_coefficient_nd`` (CT = T/(ρ n² D⁴), CP = P/(ρ n³ D⁵) at those J = V/(n D)), and optionally
  ``tail_in_slipstream`` (true: the elevator and rudder act at the slipstream's dynamic pressure),
  ``rotation`` seen from behind (``"clockwise"``, the default, or ``"anticlockwise"``: the shaft's
  torque rolls the aircraft the other way), ``p_factor_m_per_rad`` (JSBSim's ``p_factor``, in m),
  ``thrust_offset_y_m`` (thrust line right of the CG) and ``polar_inertia_kgm2`` (the propeller's
  inertia about its shaft: its gyroscopic moment).
* ``[gear.<leg>]``, one table per wheel (:class:`simulator.gear.GearLeg`): ``x_m``, ``y_m``, ``z_m``
  (contact point, body axes about the CG), ``stiffness_npm``, ``damping_nspm``,
  ``rolling_friction_nd``, ``braking_friction_nd``, ``side_friction_nd`` (kinetic), ``steer_max_rad``,
  and optionally the tyre's ``tyre_stiffness_npm``, ``tyre_damping_nspm`` (along and across the
  wheel) and ``static_friction_factor_nd`` (static over kinetic friction).
* ``[ground_effect]``: lift and drag factors near the ground against h/b, the height of the
  aerodynamic reference point (``x_m``, ``y_m``, ``z_m``, body axes about the CG) over the span, as
  JSBSim's kCLge and kCDge: the arrays ``height_over_span_nd`` (increasing from ≥ 0),
  ``lift_factor_nd``, ``drag_factor_nd`` (:class:`simulator.ground_effect.GroundEffect`).
* ``[flaps]``: trailing-edge flaps' lift, drag and pitching-moment increments against their deflection,
  as JSBSim's CLDf, CDDf and Cmdf (the last about the moment reference point of ``[aero]``): the
  arrays ``deflection_deg`` (from 0, increasing), ``lift_nd``, ``drag_nd``, ``pitch_moment_nd`` and
  ``transit_s`` (the time from the previous setting to each, s; :class:`simulator.flaps.Flaps`). A
  run starts with them where it sets them (:func:`simulator.flaps.configured`; the file's model has
  them up) and the pilot's lever moves them.
* ``[structure.<point>]`` (``x_m``, ``y_m``, ``z_m``): points that must not touch the ground
  (wingtips, tail, propeller), and ``[ground] max_sink_rate_mps``: touchdown faster is a crash. Both
  need ``[gear]``. These three (gear, structure, ground) are optional in a DAVE-ML aircraft file too.

Aerodynamic coefficient names: ``cl_`` lift, ``cd_`` drag, ``cy_`` side force, ``cm_`` pitching
moment, ``croll_`` rolling moment (the textbook's Cl), ``cn_`` yawing moment. Rate derivatives are
with respect to the nondimensional rates q̂ = q c̄/(2V), p̂ = p b/(2V), r̂ = r b/(2V), α̇̂ = α̇ c̄/(2V).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

from simulator.actuators import Actuator
from simulator.alpha_tables import TABLED, AlphaTables
from simulator.daveml import DaveMLError, load_daveml
from simulator.daveml.aircraft import DaveMLAircraft
from simulator.flaps import LATERAL_TABLES, Flaps
from simulator.gear import GearLeg, LandingGear
from simulator.ground_effect import GroundEffect
from simulator.propulsion import FixedPitchPropeller
from simulator.rigid_body import MassProperties, Matrix3, inertia_tensor

_SECTIONS: dict[str, tuple[str, ...]] = {
    "mass": ("mass_kg", "ixx_kgm2", "iyy_kgm2", "izz_kgm2", "ixy_kgm2", "ixz_kgm2", "iyz_kgm2"),
    "geometry": ("wing_area_m2", "span_m", "chord_m"),
    "aero": (
        "cl0_nd", "cl_alpha_per_rad", "cl_qhat_nd", "cl_de_per_rad",
        "cd_p_nd", "cd_k_nd", "cd_beta_abs_per_rad", "cd_de_abs_per_rad",
        "cm0_nd", "cm_alpha_per_rad", "cm_qhat_nd", "cm_alphadothat_nd", "cm_de_per_rad",
        "cy_beta_per_rad", "cy_phat_nd", "cy_rhat_nd", "cy_da_per_rad", "cy_dr_per_rad",
        "croll_beta_per_rad", "croll_phat_nd", "croll_rhat_nd", "croll_da_per_rad", "croll_dr_per_rad",
        "cn_beta_per_rad", "cn_phat_nd", "cn_rhat_nd", "cn_da_per_rad", "cn_dr_per_rad",
        "moment_reference_x_m", "moment_reference_y_m", "moment_reference_z_m",
    ),
    "propulsion": ("max_power_w", "prop_efficiency_nd", "static_speed_mps", "max_thrust_n"),
    "limits": ("elevator_max_rad", "aileron_max_rad", "rudder_max_rad", "alpha_stall_rad"),
    "trim": ("trim_altitude_m", "trim_tas_mps"),
}  # fmt: skip
_OPTIONAL: dict[str, float] = {
    "ixy_kgm2": 0.0,
    "ixz_kgm2": 0.0,
    "iyz_kgm2": 0.0,
    "trim_altitude_m": 1000.0,
    "trim_tas_mps": 53.6,
    "max_thrust_n": math.nan,
    "moment_reference_x_m": 0.0,
    "moment_reference_y_m": 0.0,
    "moment_reference_z_m": 0.0,
    "cy_phat_nd": 0.0,
    "cy_rhat_nd": 0.0,
    "cd_beta_abs_per_rad": 0.0,
    "cd_de_abs_per_rad": 0.0,
}
_POWER_LAW_KEYS = ("max_power_w", "prop_efficiency_nd", "static_speed_mps")
"""The constant-power thrust law's keys; ``max_thrust_n`` (the constant-thrust law) replaces them."""
_POSITIVE = frozenset(
    {
        "mass_kg", "ixx_kgm2", "iyy_kgm2", "izz_kgm2", "wing_area_m2", "span_m", "chord_m",
        "max_power_w", "prop_efficiency_nd", "static_speed_mps", "elevator_max_rad",
        "aileron_max_rad", "rudder_max_rad", "alpha_stall_rad", "trim_tas_mps", "max_thrust_n",
    }
)  # fmt: skip


class UnknownAircraftError(ValueError):
    """No aircraft file of that name; the message lists the available ones."""


@dataclass(frozen=True)
class FixedWingModel:
    """A fixed-wing aircraft as a derivative model about a reference condition (SI, body FRD).

    Body axes are the stability axes of the reference condition. Mass and inertia about the CG
    (products of inertia as ``∫ x z dm``); reference geometry; nondimensional aerodynamic derivatives
    (per rad for angles, per unit nondimensional rate); control limits (symmetric, rad); propeller
    (see :mod:`simulator.airframe` for the equations); default trim condition.
    """

    key: str
    name: str
    mass_kg: float
    ixx_kgm2: float
    iyy_kgm2: float
    izz_kgm2: float
    ixy_kgm2: float
    ixz_kgm2: float
    iyz_kgm2: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    cl0_nd: float
    cl_alpha_per_rad: float
    cl_qhat_nd: float
    cl_de_per_rad: float
    cd_p_nd: float
    cd_k_nd: float
    cm0_nd: float
    cm_alpha_per_rad: float
    cm_qhat_nd: float
    cm_alphadothat_nd: float
    cm_de_per_rad: float
    cy_beta_per_rad: float
    cy_da_per_rad: float
    cy_dr_per_rad: float
    croll_beta_per_rad: float
    croll_phat_nd: float
    croll_rhat_nd: float
    croll_da_per_rad: float
    croll_dr_per_rad: float
    cn_beta_per_rad: float
    cn_phat_nd: float
    cn_rhat_nd: float
    cn_da_per_rad: float
    cn_dr_per_rad: float
    max_power_w: float
    prop_efficiency_nd: float
    static_speed_mps: float
    elevator_max_rad: float
    aileron_max_rad: float
    rudder_max_rad: float
    alpha_stall_rad: float
    trim_altitude_m: float = 1000.0
    trim_tas_mps: float = 53.6
    max_thrust_n: float = math.nan
    """Sea-level full-throttle thrust of the constant-thrust law, N; NaN: the constant-power law."""
    moment_reference_x_m: float = 0.0
    """The point the aerodynamic moment coefficients are about (x, y, z: body axes from the CG, m; the
    aerodynamic force acts there, and the airframe adds its moment about the CG in body axes, as
    JSBSim does about its aerodynamic reference point). 0: the CG."""
    moment_reference_y_m: float = 0.0
    moment_reference_z_m: float = 0.0
    cy_phat_nd: float = 0.0
    """Side force per unit p̂ = p b/(2V) (CYp); 0 where the data gives none (the Navion's)."""
    cy_rhat_nd: float = 0.0
    """Side force per unit r̂ = r b/(2V) (CYr); 0 where the data gives none."""
    cd_beta_abs_per_rad: float = 0.0
    """Drag per rad of sideslip's size |β| (JSBSim's CDbeta); 0 where the data gives none."""
    cd_de_abs_per_rad: float = 0.0
    """Drag per rad of the elevator's deflection |δe| (JSBSim's CDDe); 0 where the data gives none."""
    alpha_tables: AlphaTables | None = None
    """Rate derivatives as tables in α (:mod:`simulator.alpha_tables`), added to the constants of the
    same names (0 in a file that gives the table); None: the constants alone."""
    propeller: FixedPitchPropeller | None = None
    """A piston engine and fixed-pitch propeller; when given it replaces the simple thrust law (whose
    ``prop_efficiency_nd`` and ``static_speed_mps`` are then NaN, unused)."""
    gear: LandingGear | None = None
    ground_effect: GroundEffect | None = None
    """Lift and induced drag factors near the ground (:mod:`simulator.ground_effect`); None: none."""
    flaps: Flaps | None = None
    """Trailing-edge flaps' increments (:mod:`simulator.flaps`); None: no flaps."""
    flap_rad: float = 0.0
    """The flaps' deflection the model flies at, rad (the run's configuration: :func:`simulator.flaps.
    configured`; the aircraft file's model has them up)."""
    mass_properties: MassProperties = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass_properties", MassProperties(self.mass_kg, self.inertia_kgm2))

    @property
    def inertia_kgm2(self) -> Matrix3:
        """Inertia tensor about the CG, body axes, kg·m² (off-diagonal terms are −Ixy, −Ixz, −Iyz)."""
        return inertia_tensor(
            self.ixx_kgm2, self.iyy_kgm2, self.izz_kgm2, self.ixy_kgm2, self.ixz_kgm2, self.iyz_kgm2
        )


AircraftModel = FixedWingModel | DaveMLAircraft
"""Any aircraft the airframe can fly."""


def _aircraft_dir() -> Any:
    return resources.files("simulator").joinpath("data").joinpath("aircraft")


def available_aircraft() -> list[str]:
    """Names of the aircraft files shipped as package data, sorted (e.g. ``["navion"]``)."""
    return sorted(
        entry.name[: -len(".toml")]
        for entry in _aircraft_dir().iterdir()
        if entry.name.endswith(".toml") and entry.is_file()
    )


def load_aircraft(name: str) -> AircraftModel:
    """Load a shipped aircraft by name (file stem, case-insensitive).

    Raises UnknownAircraftError (a ValueError) listing the available names, or ValueError naming the
    file and the key when the file is malformed.
    """
    names = available_aircraft()
    key = name.strip().lower()
    if key not in names:
        raise UnknownAircraftError(
            f"unknown aircraft {name!r}; available: {', '.join(names) if names else '(none)'}"
        )
    resource = _aircraft_dir().joinpath(f"{key}.toml")
    return parse_aircraft(resource.read_text(encoding="utf-8"), source=f"{key}.toml", key=key)


def load_aircraft_file(path: str | Path) -> AircraftModel:
    """Load an aircraft from a TOML file anywhere on disk (same format and errors as the shipped ones)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ValueError(f"cannot read aircraft file {str(path)!r}: {error}") from error
    return parse_aircraft(text, source=str(path), key=path.stem)


def parse_aircraft(text: str, source: str = "<string>", key: str = "custom") -> AircraftModel:
    """Build an aircraft model from the text of an aircraft file; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"aircraft file {source!r} is not valid TOML: {error}") from error
    if "daveml" in data:
        return parse_daveml_aircraft(data, source, key)
    propeller = None
    if "propeller" in data:
        if "propulsion" in data:
            raise ValueError(
                f"aircraft file {source!r}: give either [propulsion] (simple thrust law) or "
                "[propeller], not both"
            )
        propeller = _parse_propeller(data.pop("propeller"), source)
        data["propulsion"] = {"max_power_w": propeller.rated_power_w}
    propulsion = data.get("propulsion")
    constant_thrust = isinstance(propulsion, dict) and "max_thrust_n" in propulsion
    if constant_thrust and any(k in propulsion for k in _POWER_LAW_KEYS):
        raise ValueError(
            f"aircraft file {source!r}: [propulsion] gives either max_thrust_n (constant thrust) or "
            f"{', '.join(_POWER_LAW_KEYS)} (constant power), not both"
        )
    gear = _parse_gear(data.pop("gear", None), data.pop("structure", {}), data.pop("ground", {}), source)
    ground_effect = _parse_ground_effect(data.pop("ground_effect", None), source)
    flaps = _parse_flaps(data.pop("flaps", None), source)
    alpha_tables = _parse_alpha_tables(data.pop("aero_by_alpha", None), data.get("aero"), source)
    values: dict[str, float] = {}
    for section, keys in _SECTIONS.items():
        table = data.get(section, {})
        if not isinstance(table, dict):
            raise ValueError(f"aircraft file {source!r}: [{section}] must be a table")
        unknown = sorted(set(table) - set(keys))
        if unknown:
            raise ValueError(
                f"aircraft file {source!r}: unknown key(s) {', '.join(f'{section}.{k}' for k in unknown)}"
            )
        for k in keys:
            if k not in table:
                propeller_replaces = propeller is not None and k in ("prop_efficiency_nd", "static_speed_mps")
                if propeller_replaces or (constant_thrust and k in _POWER_LAW_KEYS):
                    values[k] = math.nan
                    continue
                if k in _OPTIONAL or (alpha_tables is not None and k in alpha_tables.names):
                    values[k] = _OPTIONAL.get(k, 0.0)
                    continue
                raise ValueError(f"aircraft file {source!r}: missing key {section}.{k}")
            raw = table[k]
            if isinstance(raw, bool) or not isinstance(raw, int | float):
                raise ValueError(f"aircraft file {source!r}: key {section}.{k} must be a number, got {raw!r}")
            value = float(raw)
            if not math.isfinite(value) or (k in _POSITIVE and value <= 0.0):
                raise ValueError(
                    f"aircraft file {source!r}: key {section}.{k} = {raw!r} is out of range "
                    f"({'must be positive' if k in _POSITIVE else 'must be finite'})"
                )
            values[k] = value
    unknown_top = sorted(set(data) - set(_SECTIONS) - {"name"})
    if unknown_top:
        raise ValueError(f"aircraft file {source!r}: unknown key(s) {', '.join(unknown_top)}")
    display = data.get("name", key)
    if not isinstance(display, str):
        raise ValueError(f"aircraft file {source!r}: key name must be a string, got {display!r}")
    known = {f.name for f in fields(FixedWingModel) if f.init}
    objects = {
        "propeller": propeller, "gear": gear, "ground_effect": ground_effect, "flaps": flaps,
        "alpha_tables": alpha_tables,
    }  # fmt: skip
    assert known == set(values) | {"key", "name", "flap_rad", *objects}, "aircraft schema and model disagree"
    try:
        return FixedWingModel(key=key, name=display, **values, **objects)
    except ValueError as error:
        raise ValueError(f"aircraft file {source!r}: [mass] {error}") from error


_PROPELLER_NUMBERS = ("diameter_m", "rated_power_w", "rated_speed_rpm", "thrust_offset_z_m")
_PROPELLER_OPTIONAL_NUMBERS = ("thrust_offset_y_m", "p_factor_m_per_rad", "polar_inertia_kgm2")
"""Optional numbers of [propeller] (0 if absent, :class:`simulator.propulsion.FixedPitchPropeller`)."""
_PROPELLER_ROTATIONS = {"clockwise": 1.0, "anticlockwise": -1.0}
"""[propeller] rotation, seen from behind, as the propeller's sense."""
_PROPELLER_TABLES = ("advance_ratio_nd", "thrust_coefficient_nd", "power_coefficient_nd")
_GEAR_KEYS = (
    "x_m", "y_m", "z_m", "stiffness_npm", "damping_nspm", "rolling_friction_nd", "braking_friction_nd",
    "side_friction_nd", "steer_max_rad",
)  # fmt: skip
_TYRE_KEYS = ("tyre_stiffness_npm", "tyre_damping_nspm", "static_friction_factor_nd")
"""Optional keys of a [gear.<leg>] table (the defaults of :class:`simulator.gear.GearLeg` if absent)."""


def _number(table: dict, where: str, k: str, source: str) -> float:
    if k not in table:
        raise ValueError(f"aircraft file {source!r}: missing key {where}.{k}")
    raw = table[k]
    if isinstance(raw, bool) or not isinstance(raw, int | float) or not math.isfinite(raw):
        raise ValueError(f"aircraft file {source!r}: key {where}.{k} must be a finite number, got {raw!r}")
    return float(raw)


def _table_of(data: Any, where: str, keys: tuple[str, ...], source: str) -> dict:
    if not isinstance(data, dict):
        raise ValueError(f"aircraft file {source!r}: [{where}] must be a table")
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise ValueError(
            f"aircraft file {source!r}: unknown key(s) {', '.join(f'{where}.{k}' for k in unknown)}"
        )
    return data


def _numbers(table: dict, where: str, k: str, source: str) -> tuple[float, ...]:
    raw = table.get(k)
    if not isinstance(raw, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in raw
    ):
        raise ValueError(f"aircraft file {source!r}: key {where}.{k} must be an array of numbers")
    return tuple(float(v) for v in raw)


_GROUND_EFFECT_TABLES = ("height_over_span_nd", "lift_factor_nd", "drag_factor_nd")


def _parse_ground_effect(data: Any, source: str) -> GroundEffect | None:
    """[ground_effect] (optional): the arrays of :data:`_GROUND_EFFECT_TABLES` and the aerodynamic
    reference point x_m, y_m, z_m (body axes about the CG)."""
    if data is None:
        return None
    table = _table_of(data, "ground_effect", (*_GROUND_EFFECT_TABLES, "x_m", "y_m", "z_m"), source)
    arrays = {k: _numbers(table, "ground_effect", k, source) for k in _GROUND_EFFECT_TABLES}
    point = tuple(_number(table, "ground_effect", k, source) for k in ("x_m", "y_m", "z_m"))
    try:
        return GroundEffect(**arrays, reference_point_body_m=point)
    except ValueError as error:
        raise ValueError(f"aircraft file {source!r}: [ground_effect] {error}") from error


_FLAP_TABLES = ("deflection_deg", "lift_nd", "drag_nd", "pitch_moment_nd", "transit_s")


def _parse_alpha_tables(data: Any, aero: Any, source: str) -> AlphaTables | None:
    """[aero_by_alpha] (optional): alpha_rad (the breakpoints) and arrays for any of
    :data:`simulator.alpha_tables.TABLED`, each of which [aero] must then leave out."""
    if data is None:
        return None
    table = _table_of(data, "aero_by_alpha", ("alpha_rad", *TABLED), source)
    both = sorted(k for k in table if isinstance(aero, dict) and k in aero)
    if both:
        raise ValueError(
            f"aircraft file {source!r}: {', '.join(both)} given in both [aero] and [aero_by_alpha]; "
            "give each in one of them"
        )
    alpha = _numbers(table, "aero_by_alpha", "alpha_rad", source)
    names = tuple(k for k in TABLED if k in table)
    try:
        return AlphaTables(alpha, names, tuple(_numbers(table, "aero_by_alpha", k, source) for k in names))
    except ValueError as error:
        raise ValueError(f"aircraft file {source!r}: [aero_by_alpha] {error}") from error


def _parse_flaps(data: Any, source: str) -> Flaps | None:
    """[flaps] (optional): the arrays of :data:`_FLAP_TABLES` (the moment about the model's moment
    reference point), and optionally those of :data:`simulator.flaps.LATERAL_TABLES`."""
    if data is None:
        return None
    table = _table_of(data, "flaps", (*_FLAP_TABLES, *LATERAL_TABLES), source)
    deflection, lift, drag, moment, transit = (_numbers(table, "flaps", k, source) for k in _FLAP_TABLES)
    lateral = {k: _numbers(table, "flaps", k, source) for k in LATERAL_TABLES if k in table}
    try:
        return Flaps(tuple(math.radians(d) for d in deflection), lift, drag, moment, transit, **lateral)
    except ValueError as error:
        raise ValueError(f"aircraft file {source!r}: [flaps] {error}") from error


def _parse_propeller(data: Any, source: str) -> FixedPitchPropeller:
    """[propeller]: diameter_m, rated_power_w (sea level), rated_speed_rpm (at rated power),
    thrust_offset_z_m (thrust line below the CG) and the tables advance_ratio_nd, thrust_coefficient_nd,
    power_coefficient_nd (arrays of the same length); optional tail_in_slipstream (true, false),
    thrust_offset_y_m (thrust line right of the CG), p_factor_m_per_rad (JSBSim's p_factor in m),
    polar_inertia_kgm2 (about the shaft) and rotation seen from behind ("clockwise", the default as in
    JSBSim, or "anticlockwise")."""
    keys = (
        *_PROPELLER_NUMBERS,
        *_PROPELLER_OPTIONAL_NUMBERS,
        *_PROPELLER_TABLES,
        "tail_in_slipstream",
        "rotation",
    )
    table = _table_of(data, "propeller", keys, source)
    n = {k: _number(table, "propeller", k, source) for k in _PROPELLER_NUMBERS}
    optional = {k: _number(table, "propeller", k, source) for k in _PROPELLER_OPTIONAL_NUMBERS if k in table}
    rotation = table.get("rotation", "clockwise")
    if rotation not in _PROPELLER_ROTATIONS:
        raise ValueError(
            f"aircraft file {source!r}: key propeller.rotation must be 'clockwise' or 'anticlockwise' "
            f"(seen from behind), got {rotation!r}"
        )
    arrays = {k: _numbers(table, "propeller", k, source) for k in _PROPELLER_TABLES}
    slipstream = table.get("tail_in_slipstream", False)
    if not isinstance(slipstream, bool):
        raise ValueError(f"aircraft file {source!r}: key propeller.tail_in_slipstream must be true or false")
    try:
        return FixedPitchPropeller(
            diameter_m=n["diameter_m"],
            rated_power_w=n["rated_power_w"],
            rated_rps=n["rated_speed_rpm"] / 60.0,
            thrust_offset_z_m=n["thrust_offset_z_m"],
            tail_in_slipstream=slipstream,
            sense=_PROPELLER_ROTATIONS[rotation],
            **optional,
            **arrays,
        )
    except ValueError as error:
        raise ValueError(f"aircraft file {source!r}: [propeller] {error}") from error


def _parse_gear(legs: Any, structure: Any, ground: Any, source: str) -> LandingGear | None:
    """[gear.<leg>] tables (keys :data:`_GEAR_KEYS`: contact point in body axes about the CG, m;
    strut stiffness N/m and damping N·s/m; friction coefficients; steering authority rad),
    [structure.<point>] tables (x_m, y_m, z_m: points that must not touch the ground) and
    [ground] max_sink_rate_mps (optional)."""
    if legs is None:
        if structure or ground:
            raise ValueError(f"aircraft file {source!r}: [structure] and [ground] need [gear]")
        return None
    legs = _table_of(legs, "gear", tuple(legs) if isinstance(legs, dict) else (), source)
    built = []
    for name, leg in legs.items():
        where = f"gear.{name}"
        leg = _table_of(leg, where, _GEAR_KEYS + _TYRE_KEYS, source)
        v = {k: _number(leg, where, k, source) for k in (*_GEAR_KEYS, *(k for k in _TYRE_KEYS if k in leg))}
        try:
            built.append(
                GearLeg(
                    name=name,
                    position_body_m=(v["x_m"], v["y_m"], v["z_m"]),
                    **{k: v[k] for k in tuple(v)[3:]},
                )
            )
        except ValueError as error:
            raise ValueError(f"aircraft file {source!r}: [{where}] {error}") from error
    if not built:
        raise ValueError(f"aircraft file {source!r}: [gear] has no legs")
    structure = _table_of(
        structure, "structure", tuple(structure) if isinstance(structure, dict) else (), source
    )
    points = []
    for name, point in structure.items():
        point = _table_of(point, f"structure.{name}", ("x_m", "y_m", "z_m"), source)
        points.append(
            (name, tuple(_number(point, f"structure.{name}", k, source) for k in ("x_m", "y_m", "z_m")))
        )
    ground = _table_of(ground, "ground", ("max_sink_rate_mps",), source)
    sink = _number(ground, "ground", "max_sink_rate_mps", source) if ground else 3.0
    if sink <= 0.0:
        raise ValueError(f"aircraft file {source!r}: key ground.max_sink_rate_mps must be positive")
    return LandingGear(legs=tuple(built), structure_body_m=tuple(points), max_sink_rate_mps=sink)


_DAVEML_SECTIONS: dict[str, tuple[str, ...]] = {
    "daveml": ("aero", "propulsion", "inertia", "cg_percent_mac"),
    "actuators": tuple(
        f"{surface}_{item}"
        for surface in ("elevator", "aileron", "rudder")
        for item in ("max_rad", "rate_max_radps", "time_constant_s")
    ),
    "limits": ("alpha_stall_rad",),
    "trim": ("trim_altitude_m", "trim_tas_mps"),
}


def _section_numbers(data: dict, section: str, keys: tuple[str, ...], source: str) -> dict[str, Any]:
    table = data.get(section)
    if not isinstance(table, dict):
        raise ValueError(f"aircraft file {source!r}: missing table [{section}]")
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise ValueError(
            f"aircraft file {source!r}: unknown key(s) {', '.join(f'{section}.{k}' for k in unknown)}"
        )
    values: dict[str, Any] = {}
    for k in keys:
        if k not in table:
            raise ValueError(f"aircraft file {source!r}: missing key {section}.{k}")
        raw = table[k]
        if section == "daveml" and k != "cg_percent_mac":
            if not isinstance(raw, str):
                raise ValueError(
                    f"aircraft file {source!r}: key {section}.{k} must be a file name, got {raw!r}"
                )
            values[k] = raw
            continue
        if isinstance(raw, bool) or not isinstance(raw, int | float) or not math.isfinite(raw) or raw <= 0:
            raise ValueError(
                f"aircraft file {source!r}: key {section}.{k} must be a positive number, got {raw!r}"
            )
        values[k] = float(raw)
    return values


def parse_daveml_aircraft(data: dict, source: str, key: str) -> DaveMLAircraft:
    """A :class:`DaveMLAircraft` from a parsed aircraft file with these sections (SI keys)::

    name = "..."
    [daveml]     aero, propulsion, inertia = DAVE-ML file names (shipped in data/daveml/, or paths);
                 cg_percent_mac = CG position, % of the mean aerodynamic chord
    [actuators]  <surface>_max_rad, <surface>_rate_max_radps, <surface>_time_constant_s for
                 elevator, aileron, rudder (first-order actuators)
    [limits]     alpha_stall_rad (trim refuses more)
    [trim]       trim_altitude_m, trim_tas_mps
    [gear.<leg>], [structure.<point>], [ground]   optional, as in a derivative model's file
    """
    gear = _parse_gear(data.pop("gear", None), data.pop("structure", {}), data.pop("ground", {}), source)
    unknown_top = sorted(set(data) - set(_DAVEML_SECTIONS) - {"name"})
    if unknown_top:
        raise ValueError(f"aircraft file {source!r}: unknown key(s) {', '.join(unknown_top)}")
    v: dict[str, Any] = {}
    for section, keys in _DAVEML_SECTIONS.items():
        v.update(_section_numbers(data, section, keys, source))
    display = data.get("name", key)
    if not isinstance(display, str):
        raise ValueError(f"aircraft file {source!r}: key name must be a string, got {display!r}")
    try:
        files = {role: load_daveml(v[role]) for role in ("aero", "propulsion", "inertia")}
    except DaveMLError as error:
        raise ValueError(f"aircraft file {source!r}: {error}") from error

    def actuator(surface: str) -> Actuator:
        return Actuator(
            max_rad=v[f"{surface}_max_rad"],
            rate_max_radps=v[f"{surface}_rate_max_radps"],
            order=1,
            time_constant_s=v[f"{surface}_time_constant_s"],
        )

    try:
        return DaveMLAircraft(
            key=key,
            name=display,
            **files,
            cg_percent_mac=v["cg_percent_mac"],
            elevator=actuator("elevator"),
            aileron=actuator("aileron"),
            rudder=actuator("rudder"),
            alpha_stall_rad=v["alpha_stall_rad"],
            trim_altitude_m=v["trim_altitude_m"],
            trim_tas_mps=v["trim_tas_mps"],
            gear=gear,
        )
    except KeyError as error:
        raise ValueError(f"aircraft file {source!r}: a DAVE-ML file lacks the variable {error}") from error
