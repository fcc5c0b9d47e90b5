"""Files a recording carries as MCAP attachments: the aircraft file and the scenario file of a run.

Both are looked up from the run's RunInfo (decoded as a plain dict, so fields added to RunInfo later,
such as ``scenario``, reach here without a change). The aircraft file is the library's
``simulator/data/aircraft/<key>.toml`` (package data); the scenario hook takes a ``scenario`` field
that is either a path to an existing file or a key of ``simulator/data/scenarios/<key>.toml``. A file
that cannot be found is skipped and the reason returned, for the recording's metadata.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Attachment:
    """A file to attach: its name in the recording, media type and bytes."""

    name: str
    media_type: str
    data: bytes


def _package_file(folder: str, key: str) -> bytes | None:
    try:
        resource = resources.files("simulator") / "data" / folder / f"{key}.toml"
        return resource.read_bytes() if resource.is_file() else None
    except (OSError, ModuleNotFoundError, ValueError):
        return None


def run_attachments(run_info: dict[str, Any]) -> tuple[list[Attachment], dict[str, str]]:
    """The attachments for a run and notes on what was skipped (``{"aircraft_file": "why"}``)."""
    found: list[Attachment] = []
    notes: dict[str, str] = {}
    aircraft = run_info.get("aircraft")
    if isinstance(aircraft, str) and aircraft:
        data = _package_file("aircraft", aircraft)
        if data is None:
            notes["aircraft_file"] = f"not found: simulator/data/aircraft/{aircraft}.toml"
        else:
            found.append(Attachment(f"aircraft/{aircraft}.toml", "application/toml", data))
    scenario = run_info.get("scenario")
    if isinstance(scenario, str) and scenario:
        path = Path(scenario)
        if path.is_file():
            name, data = path.name, path.read_bytes()
        else:
            name, data = f"{scenario}.toml", _package_file("scenarios", scenario)
        if data is None:
            notes["scenario_file"] = f"not found: {scenario}"
        else:
            found.append(Attachment(f"scenario/{name}", "text/plain", data))
    return found, notes
