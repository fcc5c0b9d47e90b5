"""Every message in a flight's log validates against its schema: ours (stored in the file, generated
from simulator/messages.py) and, for the derived Foxglove channels, Foxglove's official schemas
(tests/data/foxglove/, from npm @foxglove/schemas 2.1.0), so Foxglove's 3D panel can read the logs."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import jsonschema
from mcap.reader import make_reader

from tests.helpers import FLIGHTLOOP, REPO

FOXGLOVE = REPO / "tests" / "data" / "foxglove"


def test_every_logged_message_validates_against_its_schema(tmp_path: Path, endpoint: str) -> None:
    log = tmp_path / "flight.mcap"
    result = subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--duration", "2", "--pilot", "3-2-1-1",
         "--record", str(log), "--bus", endpoint],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    official = {
        name: jsonschema.Draft7Validator(json.loads((FOXGLOVE / f"{name}.json").read_text()))
        for name in ("FrameTransform", "PoseInFrame")
    }
    validators: dict[int, jsonschema.protocols.Validator] = {}
    checked: dict[str, int] = {}
    with log.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            if schema is None:
                continue
            if schema.id not in validators:
                stored = json.loads(schema.data)
                validator_class = jsonschema.validators.validator_for(stored)
                validator_class.check_schema(stored)
                validators[schema.id] = validator_class(stored)
            payload = json.loads(message.data)
            validators[schema.id].validate(payload)
            if schema.name.startswith("foxglove."):
                official[schema.name.removeprefix("foxglove.")].validate(payload)
            checked[channel.topic] = checked.get(channel.topic, 0) + 1
    assert checked["flightloop/live/state"] == 1000
    assert checked["foxglove/tf"] == checked["foxglove/pose"] == 1000
    assert {"flightloop/live/run", "flightloop/live/events", "flightloop/live/loop"} <= set(checked)
