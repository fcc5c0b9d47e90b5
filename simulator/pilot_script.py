"""Load a pilot script (TOML) for ``fly --pilot``: scripted inputs, actions and an optional synthetic pilot.

Besides control inputs (``[[input]]``) a script holds actions on the same timeline, with the same
triggers: autopilot requests (``[[autopilot]]``), turbulence changes (``[[turbulence]]``) and 1 − cos
gusts (``[[gust]]``). Each action is a :class:`pilot_models.scripted.Marker` of the script, in the order
of :attr:`PilotPlan.actions`; the sim applies it at the tick its marker happens
(:mod:`simulator.pilot_source`).

The format is described in ``simulator/data/scripts/README.md``, where the shipped scripts are; they
can be named without their path or suffix (``--pilot 3-2-1-1``). Every error is a
:class:`PilotScriptError` naming the file, the line (tomllib's for syntax errors, found in the text for
the others), the table and key, and the bad value.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pilot_models.scripted import AXES, SHAPES, ControlInput, Marker, Script, Trigger
from simulator.messages import AutopilotRequest, TurbulenceRequest
from simulator.toml_table import TomlTable
from simulator.wind import OneMinusCosineGust

SCRIPTS_DIR = Path(__file__).parent / "data" / "scripts"

TRIGGER_KEYS = {
    "at_s": "time",
    "after": "after",
    "on_event": "event",
    "altitude_change_above_m": "altitude_change_above",
    "altitude_change_below_m": "altitude_change_below",
    "height_above_m": "height_above",
    "height_below_m": "height_below",
    "airspeed_above_mps": "airspeed_above",
    "airspeed_below_mps": "airspeed_below",
}
"""File keys of the triggers (one per input; ``at_s = 0`` when none is given) and their kinds."""

INPUT_NUMBERS = ("amplitude", "width_s", "duration_s", "omega_start_rad_s", "omega_end_rad_s", "delay_s")
INPUT_LISTS = ("omegas_rad_s", "amplitudes", "phases_rad")
INPUT_KEYS = {"name", "axis", "shape", "disturbance", *INPUT_NUMBERS, *INPUT_LISTS, *TRIGGER_KEYS}

ACTION_KEYS = {
    "autopilot": {"engage", "disengage", "targets"},
    "turbulence": {"severity", "model"},
    "gust": {"amplitude_ned_mps", "rise_s", "length_m", "hold"},
}
"""Action tables (``[[autopilot]]``, ...) and their own keys; each also takes ``name``, a trigger and
``delay_s``."""
TABLES = ("input", *ACTION_KEYS)

PILOT_MODELS = ("crossover", "precision", "structural", "ocm", "multimodal")
"""Pilot models that fly in the loop (``ocm``: the optimal-control model, pilot_models.ocm;
``multimodal``: pilot_models.multimodal, which also feels the run's motion platform)."""
PILOT_TASKS = ("pitch-hold", "bank-hold", "altitude-hold", "heading-hold", "glide-slope")
PILOT_GAIN_RANGE = (0.05, 20.0)
"""Range of a ``[pilot]``'s ``gain`` (times its rule's)."""
FLARE_HEIGHT_RANGE_M = (0.5, 30.0)
"""Range of a glide-slope task's ``flare_height_m`` (wheel height above the runway, m)."""
PILOT_KEYS = {
    "model", "task", "target_deg", "target_m", "at_s", "remnant", "wings_level", "hold_altitude", "noise",
    "gain", "flare_height_m", "adapt_to_speed",
}  # fmt: skip


class PilotScriptError(ValueError):
    """A pilot script that cannot be read or is wrong; the message names the file, line and key."""


@dataclass(frozen=True)
class PilotTask:
    """A synthetic pilot's task from a ``[pilot]`` table.

    ``target`` is the change from trim the pilot is asked to hold from ``at_s`` on (rad for pitch and
    bank attitude and for heading, m for altitude; none for ``glide-slope``, which follows the run's
    runway's glide slope and localiser); before ``at_s`` it holds the trim. ``remnant`` is
    the standard deviation of the pilot's remnant in displayed-error units (rad, or rad of the inner
    attitude loop).
    ``wings_level``: the pilot also holds the trim bank angle with a second loop of the same model on
    φ → stick_roll (for the pitch and altitude tasks, so that turbulence does not roll the aircraft away).
    ``hold_altitude``: the pilot also holds the trim altitude with a second loop of the same model, the
    altitude over the pitch attitude (for the bank task: a pilot holding a bank holds its height, as the
    heading task's level turn does; without it the phugoid is left free, and the Navion in a 20° bank
    lost 45 m in 60 s). At a fixed throttle the altitude held in vertical gusts is traded for airspeed:
    in moderate turbulence (the multimodal pilot on the task washout, seed 4, ``bench/bench_multimodal.
    py``) the Navion's speed wandered over 44-76 m/s against its trim's 54; at the trim's gain
    (``adapt_to_speed = false``) its loops broke into a roll and pitch oscillation there (p up to 83°/s),
    adapted to the speed p reached 19.9°/s at most. With the autothrottle holding the trim's airspeed (an
    ``[[autopilot]]`` engaging ``cas_hold``) the speed stays within 45-65 m/s (TAS, the gusts in it).
    ``adapt_to_speed`` (default true): the pilot keeps its loops' crossover and margin as the speed moves
    off the trim's, its stick through a lead or lag for the phase the attitude element has lost and scaled
    by the element's gain at the trim over its gain at the dynamic pressure now
    (:mod:`simulator.speed_schedule`), and its outer loops' gains follow the airspeed; false: the trim's
    gains at every speed.
    ``noise``: the OCM's remnant, its own observation and motor noise, on (seeded); the OCM takes no
    ``remnant``, the other models no ``noise``.
    ``gain``: the pilot's gain over the one its model's rule sets (its stick scaled), on the task's own
    attitude loop (the glide-slope task's two); the second loops (``wings_level``, ``hold_altitude``, the
    heading task's altitude) fly at the rule's. Above 1, a high-gain pilot, as a handling-qualities
    evaluation uses one to expose a PIO tendency.
    ``flare_height_m`` (glide-slope only; None: no flare): the height of the lowest wheel above the runway
    (m) at which the pilot leaves the glide slope for the flare, lands and holds the aircraft on the
    runway (:mod:`simulator.synthetic_pilot`).
    """

    model: str
    task: str
    target: float
    at_s: float = 0.0
    remnant: float = 0.0
    wings_level: bool = False
    hold_altitude: bool = False
    noise: bool = False
    gain: float = 1.0
    flare_height_m: float | None = None
    adapt_to_speed: bool = True


@dataclass(frozen=True)
class ScriptGust:
    """A ``[[gust]]``: a 1 − cos gust of ``amplitude_ned_mps`` (NED, m/s) rising over ``rise_s`` (s) or
    over its length ``length_m`` (m) flown through at the airspeed when it starts; then held at the
    amplitude (``hold``) or falling back to zero over as long again (:class:`OneMinusCosineGust`)."""

    amplitude_ned_mps: tuple[float, float, float]
    rise_s: float | None = None
    length_m: float | None = None
    hold: bool = True

    def at(self, start_s: float, airspeed_mps: float) -> OneMinusCosineGust:
        """The gust starting at sim time ``start_s`` (s), its length flown at ``airspeed_mps`` (m/s)."""
        if self.rise_s is not None:
            return OneMinusCosineGust(self.amplitude_ned_mps, start_s, self.rise_s, self.hold)
        assert self.length_m is not None
        return OneMinusCosineGust.from_length(
            self.amplitude_ned_mps, self.length_m, airspeed_mps, start_s, self.hold
        )


Action = AutopilotRequest | TurbulenceRequest | ScriptGust
"""What a script's marker does: an autopilot request, a turbulence change or a gust."""


@dataclass(frozen=True)
class PilotPlan:
    """What a script file asks for: scripted inputs and actions (possibly none) and an optional
    synthetic pilot. ``actions[i]`` is what ``script.markers[i]`` does."""

    script: Script
    task: PilotTask | None
    path: Path
    actions: tuple[Action, ...] = ()


def shipped_scripts() -> list[str]:
    """Names of the scripts shipped in ``simulator/data/scripts/``."""
    return sorted(p.stem for p in SCRIPTS_DIR.glob("*.toml"))


def resolve_script(name_or_path: str) -> Path:
    """The file of a script given by path, or by the name of a shipped script."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = SCRIPTS_DIR / f"{path.name.removesuffix('.toml')}.toml"
    if path.parent == Path(".") and shipped.is_file():
        return shipped
    raise PilotScriptError(
        f"pilot script {name_or_path}: no such file and no shipped script of that name "
        f"(shipped: {', '.join(shipped_scripts())})"
    )


class _Locator:
    """Finds the line of a key in the text of a TOML file, by table header and array index."""

    def __init__(self, text: str) -> None:
        self.lines = text.splitlines()

    def line(self, table: str, index: int | None, key: str | None) -> int | None:
        header = re.compile(rf"^\s*\[\[\s*{table}\s*\]\]" if index is not None else rf"^\s*\[\s*{table}\s*\]")
        seen = -1
        for number, text in enumerate(self.lines):
            if not header.match(text):
                continue
            seen += 1
            if index is not None and seen != index:
                continue
            if key is None:
                return number + 1
            for offset, body in enumerate(self.lines[number + 1 :], start=number + 2):
                if re.match(r"^\s*\[", body):
                    break
                if re.match(rf"^\s*\"?{re.escape(key)}\"?\s*=", body):
                    return offset
            return number + 1
        return None


class _Reader(TomlTable):
    """Checks the values of one table, raising errors that say where they are."""

    def __init__(self, path: Path, locator: _Locator, table: str, index: int | None, data: dict) -> None:
        self.path, self.locator, self.table, self.index, self.data = path, locator, table, index, data

    def fail(self, key: str | None, problem: str) -> PilotScriptError:
        where = self.table if self.index is None else f"{self.table}[{self.index}]"
        line = self.locator.line(self.table, self.index, key)
        at = f", line {line}" if line else ""
        return PilotScriptError(
            f"pilot script {self.path}{at}: [{where}]{f' {key}' if key else ''}: {problem}"
        )

    def choice(self, key: str, options: tuple[str, ...]) -> str:
        value = self.data.get(key)
        if value is None:
            raise self.fail(None, f"missing key {key!r} (one of {', '.join(options)})")
        if value not in options:
            raise self.fail(key, f"{value!r} is not one of {', '.join(options)}")
        return value

    def name(self) -> str:
        name = self.data.get("name", "")
        if not isinstance(name, str):
            raise self.fail("name", f"must be a string, not {name!r}")
        return name

    def numbers(self, key: str) -> tuple[float, ...]:
        value = self.data.get(key, [])
        if not isinstance(value, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value
        ):
            raise self.fail(key, f"must be a list of finite numbers, not {value!r}")
        return tuple(float(v) for v in value)

    def trigger(self, names: set[str]) -> Trigger:
        given = [key for key in TRIGGER_KEYS if key in self.data]
        if len(given) > 1:
            raise self.fail(given[1], f"give one trigger, not {' and '.join(given)}")
        delay = self.number("delay_s", 0.0)
        if delay < 0:
            raise self.fail("delay_s", f"must be ≥ 0, not {delay!r}")
        if not given:
            return Trigger("time", 0.0, delay)
        key = given[0]
        if key == "on_event":
            kind = self.data[key]
            if not (isinstance(kind, str) and kind):
                raise self.fail(key, f'must name the kind of a sim Event (e.g. "turbulence"), not {kind!r}')
            return Trigger("event", kind, delay)
        if key == "after":
            value = self.data[key]
            if value not in names:
                known = f"names: {sorted(names)}"
                raise self.fail(key, f"{value!r} names no input or action of this script ({known})")
            return Trigger("after", value, delay)
        return Trigger(TRIGGER_KEYS[key], self.number(key), delay)


def _control_input(reader: _Reader, names: set[str]) -> ControlInput:
    reader.check_keys(INPUT_KEYS)
    name = reader.name()
    axis = reader.choice("axis", AXES)
    shape = reader.choice("shape", SHAPES)
    amplitude = reader.number("amplitude")
    if amplitude is None:
        raise reader.fail(None, "missing key 'amplitude' (normalised deflection)")
    fields: dict[str, Any] = {
        key: value
        for key in ("width_s", "duration_s")
        if (value := reader.number(key, positive=True)) is not None
    }
    for key in ("omega_start_rad_s", "omega_end_rad_s"):
        fields[key] = reader.number(key, 0.0)
    for key in INPUT_LISTS:
        fields[key] = reader.numbers(key)
    fields["disturbance"] = reader.flag("disturbance", False)
    try:
        return ControlInput(axis, shape, amplitude, reader.trigger(names), name=name, **fields)
    except ValueError as error:
        raise reader.fail(None, str(error)) from None


def _action(reader: _Reader, names: set[str]) -> tuple[Marker, Action]:
    """The marker and action of an ``[[autopilot]]``, ``[[turbulence]]`` or ``[[gust]]`` table."""
    table = reader.table
    reader.check_keys(ACTION_KEYS[table] | {"name", "delay_s", *TRIGGER_KEYS})
    marker = Marker(reader.trigger(names), reader.name())
    if table == "autopilot":
        from simulator.scenario import autopilot_request  # the scenario's conversion; it imports this module

        if not any(key in reader.data for key in ACTION_KEYS["autopilot"]):
            raise reader.fail(None, "asks for nothing: give engage, disengage or targets")
        return marker, autopilot_request(reader.data, reader.fail)
    if table == "turbulence":
        from simulator.scenario import SEVERITIES, TURBULENCE_MODELS

        severity = reader.choice("severity", SEVERITIES)
        model = reader.choice("model", TURBULENCE_MODELS) if "model" in reader.data else None
        return marker, TurbulenceRequest(severity, model)  # type: ignore[arg-type]
    amplitude = reader.vector("amplitude_ned_mps")
    given = [key for key in ("rise_s", "length_m") if key in reader.data]
    if len(given) != 1:
        problem = "give one of rise_s, length_m, not both" if given else "missing key 'rise_s' or 'length_m'"
        raise reader.fail(given[-1] if given else None, f"{problem} (the gust's rise time or length)")
    value = reader.number(given[0], positive=True)
    lengths = {"rise_s": value} if given[0] == "rise_s" else {"length_m": value}
    return marker, ScriptGust(amplitude, hold=reader.flag("hold", True), **lengths)


def _pilot_task(reader: _Reader) -> PilotTask:
    reader.check_keys(PILOT_KEYS)
    model = reader.choice("model", PILOT_MODELS)
    task = reader.choice("task", PILOT_TASKS)
    unit_key = "target_m" if task == "altitude-hold" else "target_deg"
    wrong_key = "target_deg" if task == "altitude-hold" else "target_m"
    if task == "glide-slope":
        for key in ("target_deg", "target_m"):
            if key in reader.data:
                raise reader.fail(key, "task 'glide-slope' takes no target: it flies the runway's ILS")
    elif wrong_key in reader.data:
        raise reader.fail(wrong_key, f"task {task!r} takes {unit_key}, not {wrong_key}")
    target = reader.number(unit_key, 0.0)
    if unit_key == "target_deg":
        target = math.radians(target)
    at_s = reader.number("at_s", 0.0)
    remnant = reader.number("remnant", 0.0)
    if at_s < 0 or remnant < 0:
        key = "at_s" if at_s < 0 else "remnant"
        raise reader.fail(key, f"must be ≥ 0, not {reader.data[key]!r}")
    wings_level = reader.flag("wings_level", False)
    if wings_level and task in ("bank-hold", "heading-hold", "glide-slope"):
        raise reader.fail("wings_level", f"the {task} task already flies the roll axis")
    hold_altitude = reader.flag("hold_altitude", False)
    if hold_altitude and task != "bank-hold":
        flown = "holds the altitude already" if task == "heading-hold" else "already flies the pitch axis"
        raise reader.fail("hold_altitude", f"the {task} task {flown} (hold_altitude is for bank-hold)")
    noise = reader.flag("noise", False)
    if model == "ocm" and "remnant" in reader.data:
        raise reader.fail("remnant", "the OCM's remnant is its own noise: give noise = true instead")
    if model != "ocm" and "noise" in reader.data:
        raise reader.fail("noise", f"only the OCM takes noise; the {model} model takes remnant")
    gain = reader.number("gain", 1.0, low=PILOT_GAIN_RANGE[0], high=PILOT_GAIN_RANGE[1])
    if "flare_height_m" in reader.data and task != "glide-slope":
        raise reader.fail("flare_height_m", f"only the glide-slope task flares, not {task!r}")
    flare = reader.number("flare_height_m", None, low=FLARE_HEIGHT_RANGE_M[0], high=FLARE_HEIGHT_RANGE_M[1])
    adapt = reader.flag("adapt_to_speed", True)
    return PilotTask(
        model, task, target, at_s, remnant, wings_level, hold_altitude, noise, gain, flare, adapt
    )


def load_pilot_script(name_or_path: str) -> PilotPlan:
    """Read and check a pilot script given by path or shipped name; raises :class:`PilotScriptError`."""
    path = resolve_script(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except OSError as error:
        raise PilotScriptError(f"pilot script {path}: cannot read it: {error.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise PilotScriptError(f"pilot script {path}: not valid TOML: {error}") from None
    locator = _Locator(text)
    known = ("name", "description", *TABLES, "pilot")
    for key in data:
        if key not in known:
            raise PilotScriptError(
                f"pilot script {path}: unknown top-level key {key!r} (known: {', '.join(known)})"
            )
    arrays = {table: data.get(table, []) for table in TABLES}
    for table, entries in arrays.items():
        if not isinstance(entries, list) or not all(isinstance(t, dict) for t in entries):
            raise PilotScriptError(f"pilot script {path}: {table!r} must be an array of tables ([[{table}]])")
    names = {
        t["name"]
        for entries in arrays.values()
        for t in entries
        if isinstance(t.get("name"), str) and t["name"]
    }
    inputs = tuple(
        _control_input(_Reader(path, locator, "input", i, table), names)
        for i, table in enumerate(arrays["input"])
    )
    actions = [
        _action(_Reader(path, locator, kind, i, table), names)
        for kind in ACTION_KEYS
        for i, table in enumerate(arrays[kind])
    ]
    task = None
    if "pilot" in data:
        if not isinstance(data["pilot"], dict):
            raise PilotScriptError(f"pilot script {path}: 'pilot' must be a table ([pilot])")
        task = _pilot_task(_Reader(path, locator, "pilot", None, data["pilot"]))
    if not inputs and not actions and task is None:
        raise PilotScriptError(
            f"pilot script {path}: no [[input]], [[autopilot]], [[turbulence]], [[gust]] or [pilot]: "
            "nothing to fly"
        )
    markers = tuple(marker for marker, _ in actions)
    script = Script(inputs, str(data.get("name", path.stem)), markers)
    return PilotPlan(script, task, path, tuple(action for _, action in actions))
