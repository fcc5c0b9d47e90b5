"""Load a pilot script (TOML): scripted inputs and an optional synthetic pilot, for ``fly --pilot``.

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

from pilot_models.scripted import AXES, SHAPES, ControlInput, Script, Trigger

SCRIPTS_DIR = Path(__file__).parent / "data" / "scripts"

TRIGGER_KEYS = {
    "at_s": "time",
    "after": "after",
    "altitude_change_above_m": "altitude_change_above",
    "altitude_change_below_m": "altitude_change_below",
    "airspeed_above_mps": "airspeed_above",
    "airspeed_below_mps": "airspeed_below",
}
"""File keys of the triggers (one per input; ``at_s = 0`` when none is given) and their kinds."""

INPUT_NUMBERS = ("amplitude", "width_s", "duration_s", "omega_start_rad_s", "omega_end_rad_s", "delay_s")
INPUT_LISTS = ("omegas_rad_s", "amplitudes", "phases_rad")
INPUT_KEYS = {"name", "axis", "shape", *INPUT_NUMBERS, *INPUT_LISTS, *TRIGGER_KEYS}

PILOT_MODELS = ("crossover", "precision", "structural")
"""Pilot models that fly in the loop. Not the OCM: it builds its Kalman filter and LQR on the element's
state model, and the airframe's linearisation has unobservable and uncontrollable states (position,
heading) that need a minimal realisation first."""
PILOT_TASKS = ("pitch-hold", "bank-hold", "altitude-hold")
PILOT_KEYS = {"model", "task", "target_deg", "target_m", "at_s", "remnant", "wings_level"}


class PilotScriptError(ValueError):
    """A pilot script that cannot be read or is wrong; the message names the file, line and key."""


@dataclass(frozen=True)
class PilotTask:
    """A synthetic pilot's task from a ``[pilot]`` table.

    ``target`` is the change from trim the pilot is asked to hold from ``at_s`` on (rad for pitch and
    bank attitude, m for altitude); before ``at_s`` it holds the trim. ``remnant`` is the standard
    deviation of the pilot's remnant in displayed-error units (rad, or rad of the inner pitch loop).
    ``wings_level``: the pilot also holds the trim bank angle with a second loop of the same model on
    φ → stick_roll (for the pitch and altitude tasks, so that turbulence does not roll the aircraft away).
    """

    model: str
    task: str
    target: float
    at_s: float = 0.0
    remnant: float = 0.0
    wings_level: bool = False


@dataclass(frozen=True)
class PilotPlan:
    """What a script file asks for: scripted inputs (possibly none) and an optional synthetic pilot."""

    script: Script
    task: PilotTask | None
    path: Path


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


class _Reader:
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

    def check_keys(self, allowed: set[str]) -> None:
        for key in self.data:
            if key not in allowed:
                raise self.fail(key, f"unknown key {key!r} (known: {', '.join(sorted(allowed))})")

    def number(self, key: str, default: float | None = None, positive: bool = False) -> float | None:
        if key not in self.data:
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, not {value!r}")
        if positive and value <= 0:
            raise self.fail(key, f"must be > 0, not {value!r}")
        return float(value)

    def choice(self, key: str, options: tuple[str, ...]) -> str:
        value = self.data.get(key)
        if value is None:
            raise self.fail(None, f"missing key {key!r} (one of {', '.join(options)})")
        if value not in options:
            raise self.fail(key, f"{value!r} is not one of {', '.join(options)}")
        return value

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
        if key == "after":
            value = self.data[key]
            if value not in names:
                raise self.fail(key, f"{value!r} names no input of this script (names: {sorted(names)})")
            return Trigger("after", value, delay)
        return Trigger(TRIGGER_KEYS[key], self.number(key), delay)


def _control_input(reader: _Reader, names: set[str]) -> ControlInput:
    reader.check_keys(INPUT_KEYS)
    name = reader.data.get("name", "")
    if not isinstance(name, str):
        raise reader.fail("name", f"must be a string, not {name!r}")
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
    try:
        return ControlInput(axis, shape, amplitude, reader.trigger(names), name=name, **fields)
    except ValueError as error:
        raise reader.fail(None, str(error)) from None


def _pilot_task(reader: _Reader) -> PilotTask:
    reader.check_keys(PILOT_KEYS)
    model = reader.choice("model", PILOT_MODELS)
    task = reader.choice("task", PILOT_TASKS)
    unit_key = "target_m" if task == "altitude-hold" else "target_deg"
    wrong_key = "target_deg" if task == "altitude-hold" else "target_m"
    if wrong_key in reader.data:
        raise reader.fail(wrong_key, f"task {task!r} takes {unit_key}, not {wrong_key}")
    target = reader.number(unit_key, 0.0)
    if unit_key == "target_deg":
        target = math.radians(target)
    at_s = reader.number("at_s", 0.0)
    remnant = reader.number("remnant", 0.0)
    if at_s < 0 or remnant < 0:
        key = "at_s" if at_s < 0 else "remnant"
        raise reader.fail(key, f"must be ≥ 0, not {reader.data[key]!r}")
    wings_level = reader.data.get("wings_level", False)
    if not isinstance(wings_level, bool):
        raise reader.fail("wings_level", f"must be true or false, not {wings_level!r}")
    if wings_level and task == "bank-hold":
        raise reader.fail("wings_level", "the bank-hold task already flies the roll axis")
    return PilotTask(model, task, target, at_s, remnant, wings_level)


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
    for key in data:
        if key not in ("name", "description", "input", "pilot"):
            raise PilotScriptError(
                f"pilot script {path}: unknown top-level key {key!r} (known: name, description, input, pilot)"
            )
    tables = data.get("input", [])
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise PilotScriptError(f"pilot script {path}: 'input' must be an array of tables ([[input]])")
    names = {t["name"] for t in tables if isinstance(t.get("name"), str) and t["name"]}
    inputs = tuple(
        _control_input(_Reader(path, locator, "input", i, table), names) for i, table in enumerate(tables)
    )
    task = None
    if "pilot" in data:
        if not isinstance(data["pilot"], dict):
            raise PilotScriptError(f"pilot script {path}: 'pilot' must be a table ([pilot])")
        task = _pilot_task(_Reader(path, locator, "pilot", None, data["pilot"]))
    if not inputs and task is None:
        raise PilotScriptError(f"pilot script {path}: no [[input]] and no [pilot] table: nothing to fly")
    return PilotPlan(Script(inputs, str(data.get("name", path.stem))), task, path)
