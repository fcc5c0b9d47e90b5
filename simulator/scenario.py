"""Scenario files (TOML): where and how a run starts, for ``flightloop run SCENARIO`` and ``fly --scenario``.

A scenario names the aircraft, the Earth model, the initial position (geodetic or local NED), either a
trim request (any :class:`~simulator.trim.FlightCondition`, or at rest on the ground) or an explicit
state, the wind and turbulence, the duration, rate, seed and pacing, a pilot script, autopilot requests
and law, the runway and the motion cueing (the algorithm, platform, rate and, in
``[cueing.parameters]``, fields of the algorithm's parameters replaced, checked here by
:func:`cueing.washout.washout_parameters`). The format is in ``simulator/data/scenarios/README.md``,
where the shipped scenarios are; they can be named without their path or suffix.

:func:`load_scenario` reads and checks the whole file and solves the start (the trim runs here, so a
trim that cannot be reached fails at load with the trim's own reason). The result's ``config`` is a
:class:`~simulator.sim_node.SimConfig` whose ``start`` is the airframe state and controls of tick 0.
Every error is a :class:`ScenarioError` naming the file, the line (when it can be found), the element
(``[initial.trim] tas_mps``, ``[wind[1]] type``) and the bad value.

Units: the file's angles are degrees (``*_deg``, rates ``*_deg_s``), everything else SI; they are
converted once, here. The NED origin is on the ground (h = 0 m) at the ``[origin]``'s latitude and
longitude; a geodetic position is turned into local NED with the flat-Earth mapping of
:func:`simulator.earth.flat_earth_ned_m`. With ``earth = "wgs84"`` the start is the local state
(:mod:`simulator.round_earth`) of a round-Earth trim (:func:`simulator.trim.trim_round_earth`) or of
the explicit state, whose body rates are then relative to inertial space.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import msgspec

from simulator import airframe, earth, round_earth
from simulator.aircraft import AircraftModel, UnknownAircraftError, load_aircraft
from simulator.atmosphere import (
    isa,
    true_airspeed_from_calibrated_mps,
    true_airspeed_from_equivalent_mps,
)
from simulator.control_delay import MAX_CONTROL_DELAY_S
from simulator.flaps import configured
from simulator.integrators import INTEGRATORS
from simulator.loop import tick_period_ns
from simulator.messages import AutopilotRequest, Controls
from simulator.pilot_script import PilotScriptError, _Locator, load_pilot_script
from simulator.rigid_body import euler_to_quat, quat_multiply, rotate_ned_to_body
from simulator.runway import Runway
from simulator.sim_node import SimConfig
from simulator.toml_table import TomlTable
from simulator.trim import (
    FlightCondition,
    TrimError,
    TrimResult,
    _extra_states,
    default_trim_condition,
    gamma_from_vertical_speed,
    trim,
    trim_on_ground,
    trim_round_earth,
)
from simulator.variable_stability import MAX_SP_DAMPING_SCALE
from simulator.wind import (
    MAX_STEADY_WIND_MPS,
    LinearShear,
    LogarithmicShear,
    OneMinusCosineGust,
    PowerLawShear,
    SteadyWind,
    WindComponent,
)

SCENARIOS_DIR = Path(__file__).parent / "data" / "scenarios"

TOP_KEYS = {
    "name", "description", "aircraft", "earth", "duration_s", "rate_hz", "seed", "mode", "pilot",
    "autopilot_law", "origin", "initial", "wind", "turbulence", "autopilot", "runway", "cueing", "integrator",
    "control_delay_s", "sp_damping_scale", "flap_deg",
}  # fmt: skip
TRIM_KEYS = {
    "tas_mps", "cas_mps", "eas_mps", "mach", "gamma_deg", "vertical_speed_mps", "turn_rate_deg_s", "bank_deg",
    "sideslip_deg", "pitch_rate_deg_s", "heading_deg", "on_ground",
}  # fmt: skip
STATE_KEYS = {"v_body_mps", "v_ned_mps", "euler_deg", "omega_body_deg_s", "controls"}
WIND_KEYS = {
    "steady": {"v_ned_mps"},
    "log_shear": {"w20_ned_mps", "roughness_m"},
    "power_shear": {"v_ref_ned_mps", "h_ref_m", "exponent"},
    "linear_shear": {"v0_ned_mps", "gradient_ned_per_s", "h0_m"},
    "gust": {"amplitude_ned_mps", "start_s", "rise_s", "length_m", "hold"},
}
"""Wind component types and their keys (besides ``type``); see :mod:`simulator.wind`."""
SEVERITIES = ("none", "light", "moderate", "severe")
TURBULENCE_MODELS = ("dryden", "von_karman")


class ScenarioError(ValueError):
    """A scenario that cannot be read, is wrong, or cannot start; the message names file and element."""


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario: its file, name, and the run it asks for (``config.start`` solved)."""

    path: Path
    name: str
    description: str
    config: SimConfig


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``simulator/data/scenarios/``."""
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml"))


def resolve_scenario(name_or_path: str) -> Path:
    """The file of a scenario given by path, or by the name of a shipped scenario."""
    path = Path(name_or_path)
    if path.is_file():
        return path.resolve()
    shipped = SCENARIOS_DIR / f"{path.name.removesuffix('.toml')}.toml"
    if path.parent == Path(".") and shipped.is_file():
        return shipped
    raise ScenarioError(
        f"scenario {name_or_path}: no such file and no shipped scenario of that name "
        f"(shipped: {', '.join(shipped_scenarios())})"
    )


class _TopLocator(_Locator):
    """The pilot scripts' line finder, plus top-level keys and dotted table names."""

    def line(self, table: str | None, index: int | None, key: str | None) -> int | None:
        if table is not None:
            return super().line(re.escape(table), index, key)
        for number, text in enumerate(self.lines, start=1):
            if re.match(r"^\s*\[", text):
                return None
            if key is not None and re.match(rf"^\s*{re.escape(key)}\s*=", text):
                return number
        return None


class _Table(TomlTable):
    """One table of the file: checked values, and errors that say where they are."""

    def __init__(
        self, path: Path, locator: _TopLocator, table: str | None, data: Any, index: int | None = None
    ):
        self.path, self.locator, self.table, self.index = path, locator, table, index
        if not isinstance(data, dict):
            raise self.fail(None, f"must be a table, not {data!r}")
        self.data: dict[str, Any] = data

    def fail(self, key: str | None, problem: str) -> ScenarioError:
        """The error for ``key`` of this table (None: the table itself)."""
        line = self.locator.line(self.table, self.index, key)
        at = f", line {line}" if line else ""
        if self.table is None:
            where = key or "top level"
        else:
            name = self.table if self.index is None else f"{self.table}[{self.index}]"
            where = f"[{name}]{f' {key}' if key else ''}"
        return ScenarioError(f"scenario {self.path}{at}: {where}: {problem}")

    def sub(self, key: str) -> _Table | None:
        """The sub-table ``key`` (None when absent)."""
        if key not in self.data:
            return None
        name = key if self.table is None else f"{self.table}.{key}"
        return _Table(self.path, self.locator, name, self.data[key])

    def tables(self, key: str) -> list[_Table]:
        """The array of tables ``[[key]]`` (empty when absent)."""
        value = self.data.get(key, [])
        if not isinstance(value, list):
            raise self.fail(key, f"must be an array of tables ([[{key}]]), not {value!r}")
        return [_Table(self.path, self.locator, key, item, i) for i, item in enumerate(value)]

    def only_one(self, *keys: str) -> str | None:
        """The one of ``keys`` given (None: none); an error when more than one is."""
        given = [k for k in keys if k in self.data]
        if len(given) > 1:
            raise self.fail(given[1], f"give one of {', '.join(keys)}, not {' and '.join(given)}")
        return given[0] if given else None

    def integer(self, key: str, default: int) -> int:
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise self.fail(key, f"must be a non-negative integer, not {value!r}")
        return value

    def text(self, key: str, default: str | None = None) -> str | None:
        value = self.data.get(key, default)
        if value is not None and not isinstance(value, str):
            raise self.fail(key, f"must be a string, not {value!r}")
        return value

    def choice(self, key: str, options: tuple[str, ...], default: str) -> str:
        value = self.data.get(key, default)
        if value not in options:
            raise self.fail(key, f"{value!r} is not one of {', '.join(options)}")
        return value


def _aircraft(top: _Table) -> AircraftModel:
    name = top.text("aircraft")
    if name is None:
        raise top.fail(None, "missing key 'aircraft' (navion, c172, f16, ...)")
    try:
        return load_aircraft(name)
    except UnknownAircraftError as error:
        raise top.fail("aircraft", str(error)) from None


@dataclass(frozen=True)
class _Position:
    """The initial position in local NED (m); ``down_given``: the file gave the height."""

    ned_m: tuple[float, float, float]
    down_given: bool


def _origin(top: _Table, initial: _Table | None) -> tuple[float, float]:
    origin = top.sub("origin")
    if origin is not None:
        origin.check_keys({"lat_deg", "lon_deg"})
        return origin.number("lat_deg", 0.0, -90.0, 90.0), origin.number("lon_deg", 0.0, -180.0, 180.0)
    if initial is not None and "lat_deg" in initial.data:  # the start's own lat/lon, when geodetic
        return initial.number("lat_deg", 0.0, -90.0, 90.0), initial.number("lon_deg", 0.0, -180.0, 180.0)
    return 0.0, 0.0


def _position(initial: _Table | None, origin: tuple[float, float], default_alt_m: float) -> _Position:
    if initial is None:
        return _Position((0.0, 0.0, -default_alt_m), False)
    if "position_ned_m" in initial.data:
        for key in ("lat_deg", "lon_deg", "alt_m"):
            if key in initial.data:
                raise initial.fail(key, "give position_ned_m or lat_deg/lon_deg/alt_m, not both")
        return _Position(initial.vector("position_ned_m"), True)
    lat = initial.number("lat_deg", origin[0], -90.0, 90.0)
    lon = initial.number("lon_deg", origin[1], -180.0, 180.0)
    alt = initial.number("alt_m")
    north, east = earth.flat_earth_ned_m(lat, lon, origin)
    return _Position((north, east, -(default_alt_m if alt is None else alt)), alt is not None)


def _tas(trim_table: _Table, altitude_m: float, default_tas_mps: float) -> float:
    key = trim_table.only_one("tas_mps", "cas_mps", "eas_mps", "mach")
    if key is None:
        return default_tas_mps
    speed = trim_table.number(key, positive=True)
    try:
        atm = isa(altitude_m)
        if key == "mach":
            return speed * atm.speed_of_sound_mps
        if key == "cas_mps":
            return true_airspeed_from_calibrated_mps(speed, atm)
        if key == "eas_mps":
            return true_airspeed_from_equivalent_mps(speed, atm.density_kgm3)
    except ValueError as error:
        raise trim_table.fail(key, str(error)) from None
    return speed


def _yawed(result: TrimResult, heading_rad: float, position: tuple[float, float, float]) -> TrimResult:
    """A trim (heading north at the origin) moved to ``position`` (NED, m) and turned to ``heading_rad``."""
    x = result.state
    q = quat_multiply((math.cos(0.5 * heading_rad), 0.0, 0.0, math.sin(0.5 * heading_rad)), x[6:10])
    return replace(result, state=(*position, *x[3:6], *q, *x[10:]))


def _trim_start(
    model: AircraftModel, table: _Table, position: _Position, round_earth_origin: tuple[float, float] | None
) -> TrimResult:
    """The trim the table asks for; ``round_earth_origin``: on the round Earth, over that origin."""
    table.check_keys(TRIM_KEYS)
    heading = math.radians(table.number("heading_deg", 0.0, -360.0, 360.0))
    if table.flag("on_ground", False):
        for key in TRIM_KEYS - {"on_ground", "heading_deg"}:
            if key in table.data:
                raise table.fail(key, "on the ground the aircraft is at rest: no airspeed or flight path")
        if position.down_given and position.ned_m[2] != 0.0:
            raise table.fail(
                "on_ground", f"the runway is at h = 0 m on flat Earth, but the position's height is "
                f"{-position.ned_m[2]:g} m (leave it out or give 0)",
            )  # fmt: skip
        try:
            result = trim_on_ground(model)
        except TrimError as error:
            raise table.fail("on_ground", str(error)) from None
        return _yawed(result, heading, (position.ned_m[0], position.ned_m[1], result.state[2]))
    altitude = -position.ned_m[2]
    tas = _tas(table, altitude, default_trim_condition(model).tas_mps)
    path_key = table.only_one("gamma_deg", "vertical_speed_mps")
    gamma = 0.0
    if path_key == "gamma_deg":
        gamma = math.radians(table.number(path_key, low=-89.0, high=89.0))
    elif path_key == "vertical_speed_mps":
        try:
            gamma = gamma_from_vertical_speed(tas, table.number(path_key))
        except TrimError as error:
            raise table.fail(path_key, str(error)) from None
    turn_key = table.only_one("turn_rate_deg_s", "bank_deg")
    turn_rate = bank = None
    if turn_key == "turn_rate_deg_s":
        turn_rate = math.radians(table.number(turn_key))
    elif turn_key == "bank_deg":
        bank = math.radians(table.number(turn_key, low=-89.0, high=89.0))
    sideslip = math.radians(table.number("sideslip_deg", 0.0, -89.0, 89.0))
    pitch_rate = math.radians(table.number("pitch_rate_deg_s", 0.0))
    if round_earth_origin is not None:
        for key in ("bank_deg", "sideslip_deg", "pitch_rate_deg_s"):
            if key in table.data:
                raise table.fail(key, "on the round Earth (wgs84) a trim is straight or at a turn_rate_deg_s")
        return _round_earth_trim(model, table, position, round_earth_origin, (tas, heading, gamma, turn_rate))
    try:
        condition = FlightCondition(altitude, tas, gamma, turn_rate, bank, sideslip, pitch_rate)
        result = trim(model, condition)
    except ValueError as error:  # TrimError, or the atmosphere's range
        raise table.fail(None, str(error)) from None
    return _yawed(result, heading, position.ned_m)


def _round_earth_trim(
    model: AircraftModel, table: _Table, position: _Position, origin: tuple[float, float],
    flight: tuple[float, float, float, float | None],
) -> TrimResult:  # fmt: skip
    """:func:`simulator.trim.trim_round_earth` at the position, as the local state the sim starts from."""
    tas, heading, gamma, turn_rate = flight
    lat, lon = earth.flat_earth_geodetic_deg(position.ned_m[0], position.ned_m[1], origin)
    try:
        found = trim_round_earth(
            model,
            math.radians(lat),
            math.radians(lon),
            -position.ned_m[2],
            tas,
            heading,
            gamma,
            turn_rate or 0.0,
        )
    except ValueError as error:  # TrimError, or the atmosphere's range
        raise table.fail(None, str(error)) from None
    return TrimResult(
        state=round_earth.local_state(found.state_ecef, origin), controls=found.controls,
        residual_max=found.residual_max, alpha_rad=found.alpha_rad, theta_rad=found.theta_rad,
        iterations=found.iterations, phi_rad=found.phi_rad, turn_rate_radps=turn_rate or 0.0,
        load_factor=found.load_factor,
    )  # fmt: skip


def _controls(table: _Table, model: AircraftModel) -> Controls:
    table.check_keys({"elevator_deg", "aileron_deg", "rudder_deg", "throttle"})
    limits = {"elevator_deg": model.elevator_max_rad, "aileron_deg": model.aileron_max_rad,
              "rudder_deg": model.rudder_max_rad}  # fmt: skip
    values = {}
    for key, limit in limits.items():
        bound = math.degrees(limit)
        values[key] = math.radians(table.number(key, 0.0, -bound, bound))
    return Controls(
        elevator_rad=values["elevator_deg"],
        aileron_rad=values["aileron_deg"],
        rudder_rad=values["rudder_deg"],
        throttle=table.number("throttle", 0.0, 0.0, 1.0),
    )


def _explicit_start(
    model: AircraftModel, table: _Table, position: _Position, round_earth_origin: tuple[float, float] | None
) -> TrimResult:
    """The state the table gives; ``round_earth_origin``: on the round Earth, over that origin (the
    body rates given are relative to inertial space; the local state's are relative to the Earth)."""
    table.check_keys(STATE_KEYS)
    if not position.down_given:
        raise table.fail(
            None, "an explicit state needs the height: give alt_m or position_ned_m in [initial]"
        )
    phi, theta, psi = (math.radians(a) for a in table.vector("euler_deg", (0.0, 0.0, 0.0)))
    if not abs(theta) < 0.5 * math.pi:
        raise table.fail("euler_deg", f"pitch {math.degrees(theta):g} deg must be within ±90")
    q = euler_to_quat(phi, theta, psi)
    velocity_key = table.only_one("v_body_mps", "v_ned_mps")
    if velocity_key is None:
        raise table.fail(None, "missing key 'v_body_mps' or 'v_ned_mps' (Earth-relative velocity, m/s)")
    v = table.vector(velocity_key)
    v_body = v if velocity_key == "v_body_mps" else rotate_ned_to_body(q, v)
    omega = tuple(math.radians(r) for r in table.vector("omega_body_deg_s", (0.0, 0.0, 0.0)))
    if round_earth_origin is not None:
        lat, _ = earth.flat_earth_geodetic_deg(position.ned_m[0], position.ned_m[1], round_earth_origin)
        w_ie = rotate_ned_to_body(q, earth.earth_rate_ned_radps(math.radians(lat)))
        omega = tuple(a - b for a, b in zip(omega, w_ie, strict=True))
    controls_table = table.sub("controls")
    if controls_table is None:
        raise table.fail(None, "missing table [initial.state.controls] (elevator_deg, ..., throttle)")
    controls = _controls(controls_table, model)
    c = airframe.clamp_controls(model, controls)
    x = (*position.ned_m, *v_body, *q, *omega, *_extra_states(model, *c))
    try:
        rates = airframe.derivatives(model, x, controls)
    except ValueError as error:  # the atmosphere's range
        raise table.fail(None, str(error)) from None
    out = airframe.outputs(model, x, controls)
    return TrimResult(
        state=x, controls=controls, residual_max=max(abs(rates[i]) for i in (3, 4, 5, 10, 11, 12)),
        alpha_rad=out.alpha_rad, theta_rad=theta, iterations=0, beta_rad=out.beta_rad, phi_rad=phi,
    )  # fmt: skip


def _wind(tables: list[_Table], tas_mps: float) -> tuple[WindComponent, ...]:
    components: list[WindComponent] = []
    for table in tables:
        if "type" not in table.data:
            raise table.fail(None, f"missing key 'type' (one of {', '.join(WIND_KEYS)})")
        kind = table.choice("type", tuple(WIND_KEYS), "")
        table.check_keys(WIND_KEYS[kind] | {"type"})
        if kind == "steady":
            wind = table.vector("v_ned_mps")
            if math.hypot(*wind) > MAX_STEADY_WIND_MPS:
                raise table.fail(
                    "v_ned_mps", f"{math.hypot(*wind):g} m/s; at most {MAX_STEADY_WIND_MPS:g} m/s"
                )
            components.append(SteadyWind(wind))
        elif kind == "log_shear":
            roughness = table.number("roughness_m", 0.15 * 0.3048, positive=True)
            components.append(LogarithmicShear(table.vector("w20_ned_mps"), roughness))
        elif kind == "power_shear":
            components.append(
                PowerLawShear(
                    table.vector("v_ref_ned_mps"),
                    table.number("h_ref_m", 10.0, positive=True),
                    table.number("exponent", 1.0 / 7.0, positive=True),
                )
            )
        elif kind == "linear_shear":
            components.append(
                LinearShear(
                    table.vector("v0_ned_mps"), table.vector("gradient_ned_per_s"), table.number("h0_m", 0.0)
                )
            )
        else:
            amplitude = table.vector("amplitude_ned_mps")
            start = table.number("start_s", 0.0, low=0.0, high=math.inf)
            hold = table.flag("hold", True)
            length_key = table.only_one("rise_s", "length_m")
            if length_key is None:
                raise table.fail(None, "missing key 'rise_s' or 'length_m' (the gust's rise time or length)")
            value = table.number(length_key, positive=True)
            if length_key == "rise_s":
                components.append(OneMinusCosineGust(amplitude, start, value, hold))
            else:
                components.append(OneMinusCosineGust.from_length(amplitude, value, tas_mps, start, hold))
    return tuple(components)


def autopilot_request(data: dict[str, Any], fail: Callable[[str | None, str], Exception]) -> AutopilotRequest:
    """The :class:`AutopilotRequest` of a file's table (``engage``, ``disengage``, ``targets``; other keys
    are the caller's): targets named ``*_deg`` are converted to the autopilot's ``*_rad``, the rest are
    SI as the autopilot takes them. ``fail(key, problem)`` makes the error raised for a bad value (shared
    by scenarios and pilot scripts, so both name their file and line)."""
    targets = data.get("targets", {})
    if not isinstance(targets, dict):
        raise fail("targets", f"must be a table of target = value, not {targets!r}")
    converted: dict[str, Any] = {}
    for name, value in targets.items():
        if isinstance(name, str) and name.endswith("_deg"):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise fail("targets", f"{name}: must be a number, not {value!r}")
            name, value = f"{name.removesuffix('_deg')}_rad", math.radians(value)
        converted[name] = value
    fields = {k: data[k] for k in ("engage", "disengage") if k in data}
    try:
        request = msgspec.convert({**fields, "targets": converted}, AutopilotRequest)
    except msgspec.ValidationError as error:
        raise fail(None, str(error)) from None
    if any(not math.isfinite(v) for v in request.targets.values()):
        raise fail("targets", f"targets must be finite, not {dict(request.targets)!r}")
    return request


def _autopilot(tables: list[_Table]) -> tuple[tuple[float, AutopilotRequest], ...]:
    requests = []
    for table in tables:
        table.check_keys({"engage", "disengage", "targets", "at_s"})
        at_s = table.number("at_s", 0.0, low=0.0, high=math.inf)
        requests.append((at_s, autopilot_request(table.data, table.fail)))
    return tuple(requests)


def _law(top: _Table) -> str:
    """The autopilot law's name, one registered in :data:`simulator.autopilot.stage.LAWS`."""
    from simulator.autopilot.stage import LAWS

    law = top.text("autopilot_law", "flightloop")
    if law not in LAWS:
        raise top.fail(
            "autopilot_law", f"unknown autopilot law {law!r}; the laws are {', '.join(sorted(LAWS))}"
        )
    return law


def _runway(table: _Table | None) -> Runway:
    default = Runway()
    if table is None:
        return default
    table.check_keys(
        {
            "threshold_ned_m",
            "heading_deg",
            "length_m",
            "width_m",
            "glide_slope_deg",
            "glide_slope_aim_m",
            "name",
        }
    )
    return Runway(
        threshold_ned_m=table.vector("threshold_ned_m", default.threshold_ned_m),
        heading_rad=math.radians(table.number("heading_deg", 0.0, -360.0, 360.0)),
        length_m=table.number("length_m", default.length_m, positive=True),
        width_m=table.number("width_m", default.width_m, positive=True),
        glide_slope_rad=math.radians(
            table.number("glide_slope_deg", math.degrees(default.glide_slope_rad), 0.5, 15.0)
        ),
        glide_slope_aim_m=table.number(
            "glide_slope_aim_m", default.glide_slope_aim_m, low=0.0, high=math.inf
        ),
        name=table.text("name", default.name),
    )


def _pilot(top: _Table, path: Path) -> str | None:
    name = top.text("pilot")
    if name is None:
        return None
    beside = path.parent / name
    resolved = str(beside.resolve()) if beside.is_file() else name
    try:
        load_pilot_script(resolved)
    except PilotScriptError as error:
        raise top.fail("pilot", str(error)) from None
    return resolved


def _cueing(table: _Table | None) -> dict[str, Any]:
    if table is None:
        return {}
    from cueing.washout import ALGORITHMS, PARAMETERS
    from simulator.cueing_stage import platform_geometry

    table.check_keys({"algorithm", "platform", "rate_hz", "parameters"})
    algorithm = table.choice("algorithm", ("none", *ALGORITHMS), "none")
    platform = table.text("platform", "moog")
    try:
        platform_geometry(platform)
    except ValueError as error:
        raise table.fail("platform", str(error)) from None
    rate = table.number("rate_hz", 60.0, positive=True)
    parameters = table.sub("parameters")
    if parameters is not None and algorithm not in PARAMETERS:
        raise parameters.fail(None, f"algorithm {algorithm!r} takes no parameters")
    given = {} if parameters is None else _washout_parameters(parameters, algorithm)
    return {"cueing": algorithm, "platform": platform, "cueing_rate_hz": rate, "cueing_parameters": given}


def _washout_parameters(table: _Table, algorithm: str) -> dict[str, Any]:
    """The ``[cueing.parameters]`` fields, each checked by the algorithm's parameter dataclass."""
    from cueing.washout import washout_parameters

    for key, value in table.data.items():
        try:
            washout_parameters(algorithm, {key: value})
        except ValueError as error:
            raise table.fail(key, str(error)) from None
    return dict(table.data)


def parse_scenario(text: str, path: Path) -> Scenario:
    """Check and solve the scenario ``text`` read from ``path`` (used in messages and for relative
    pilot-script paths); raises :class:`ScenarioError`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"scenario {path}: not valid TOML: {error}") from None
    top = _Table(path, _TopLocator(text), None, data)
    top.check_keys(TOP_KEYS)
    model = _aircraft(top)
    flap_deg = top.number("flap_deg", 0.0)
    try:
        model = configured(model, flap_deg)
    except ValueError as error:
        raise top.fail("flap_deg", str(error)) from None
    earth_model = top.choice("earth", ("flat", "wgs84"), "flat")
    integrator = top.choice("integrator", INTEGRATORS, "rk4")
    if integrator != "rk4" and earth_model == "wgs84":
        raise top.fail("integrator", f"{integrator!r} flies the flat Earth only; earth 'wgs84' is RK4")
    mode = top.choice("mode", ("realtime", "fast"), "realtime")
    rate = top.number("rate_hz", 500.0)
    try:
        tick_period_ns(rate)
    except ValueError as error:
        raise top.fail("rate_hz", str(error)) from None
    duration = top.number("duration_s", positive=True)
    seed = top.integer("seed", 0)

    initial = top.sub("initial")
    if initial is not None:
        initial.check_keys({"position_ned_m", "lat_deg", "lon_deg", "alt_m", "trim", "state"})
    origin = _origin(top, initial)
    position = _position(initial, origin, default_trim_condition(model).altitude_m)
    trim_table = initial.sub("trim") if initial is not None else None
    state_table = initial.sub("state") if initial is not None else None
    if trim_table is not None and state_table is not None:
        raise initial.fail("state", "give [initial.trim] or [initial.state], not both")
    round_earth_origin = origin if earth_model == "wgs84" else None
    if state_table is not None:
        start = _explicit_start(model, state_table, position, round_earth_origin)
    else:
        empty = _Table(path, top.locator, "initial.trim", {})
        start = _trim_start(model, trim_table or empty, position, round_earth_origin)

    wind = _wind(top.tables("wind"), math.hypot(*start.state[3:6]))  # a trim's TAS (still air so far)
    turbulence = top.sub("turbulence")
    severity, turbulence_model = "none", "dryden"
    if turbulence is not None:
        turbulence.check_keys({"severity", "model"})
        severity = turbulence.choice("severity", SEVERITIES, "moderate")
        turbulence_model = turbulence.choice("model", TURBULENCE_MODELS, "dryden")
    air_relative = state_table is None and not (trim_table is not None and trim_table.data.get("on_ground"))

    requests = _autopilot(top.tables("autopilot"))
    config = SimConfig(
        aircraft=model.key, rate_hz=rate, mode=mode, duration_s=duration, seed=seed,
        pilot=_pilot(top, path), wind=wind, turbulence=severity, turbulence_model=turbulence_model,
        autopilot=tuple(r for at, r in requests if at == 0.0),
        autopilot_schedule=tuple((at, r) for at, r in requests if at > 0.0),
        autopilot_law=_law(top), runway=_runway(top.sub("runway")),
        start=start, start_air_relative=air_relative, origin_lat_lon_deg=origin, earth=earth_model,
        integrator=integrator,
        control_delay_s=top.number("control_delay_s", 0.0, low=0.0, high=MAX_CONTROL_DELAY_S),
        sp_damping_scale=top.number("sp_damping_scale", 1.0, low=0.0, high=MAX_SP_DAMPING_SCALE),
        flap_deg=flap_deg, scenario=str(path),
        **_cueing(top.sub("cueing")),
    )  # fmt: skip
    return Scenario(
        path=path,
        name=top.text("name", path.stem),
        description=top.text("description", ""),
        config=config,
    )


def load_scenario(name_or_path: str) -> Scenario:
    """Read, check and solve a scenario given by path or shipped name; raises :class:`ScenarioError`."""
    path = resolve_scenario(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ScenarioError(f"scenario {path}: cannot read it: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise ScenarioError(f"scenario {path}: not UTF-8 text: {error}") from None
    return parse_scenario(text, path)


__all__ = [
    "SCENARIOS_DIR",
    "Scenario",
    "ScenarioError",
    "autopilot_request",
    "load_scenario",
    "parse_scenario",
    "resolve_scenario",
    "shipped_scenarios",
]
