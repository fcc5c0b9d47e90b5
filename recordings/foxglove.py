"""Derived Foxglove channels: the aircraft's pose in Foxglove's well-known JSON schemas.

For every ``State`` it records, the recorder also writes

* ``foxglove/tf`` (schema ``foxglove.FrameTransform``): frame ``aircraft`` in frame ``world``;
* ``foxglove/pose`` (schema ``foxglove.PoseInFrame``): the same pose, ``frame_id = "world"``.

Foxglove's 3D panel draws ``z`` up, so ``world`` is **ENU** (x east, y north, z up) with its origin at
the NED origin: ``world = (e, n, -d)``. The child frame ``aircraft`` is the body frame **FRD** (x
forward, y right, z down), as in the sim, so its rotation is ``q_world<-body = q_ENU<-NED * q_body->NED``
where ``q_ENU<-NED`` is the 180 degree turn about (1, 1, 0)/sqrt(2). Translation in m; ``timestamp``
is the sim time (the message's ``t_ns``), as the MCAP ``log_time`` is. Foxglove reads quaternions as
``x, y, z, w`` (scalar last); ours are scalar first.

The JSON Schemas are generated from the structs below, which follow Foxglove's published message
definitions (``FrameTransform``: timestamp, parent_frame_id, child_frame_id, translation, rotation;
``PoseInFrame``: timestamp, frame_id, pose{position, orientation}). These channels are not on the
bus: a replay does not publish them.
"""

from __future__ import annotations

import math
from typing import Any, Final

import msgspec

from simulator.rigid_body import quat_multiply

WORLD_FRAME: Final = "world"
AIRCRAFT_FRAME: Final = "aircraft"
TF_TOPIC: Final = "foxglove/tf"
POSE_TOPIC: Final = "foxglove/pose"

_H: Final = math.sqrt(0.5)
Q_ENU_FROM_NED: Final = (0.0, _H, _H, 0.0)
"""(w, x, y, z) of the rotation taking NED components to ENU components."""


class Time(msgspec.Struct):
    sec: int
    nsec: int


class Vector3(msgspec.Struct):
    x: float
    y: float
    z: float


class Quaternion(msgspec.Struct):
    x: float
    y: float
    z: float
    w: float


class FrameTransform(msgspec.Struct):
    timestamp: Time
    parent_frame_id: str
    child_frame_id: str
    translation: Vector3
    rotation: Quaternion


class Pose(msgspec.Struct):
    position: Vector3
    orientation: Quaternion


class PoseInFrame(msgspec.Struct):
    timestamp: Time
    frame_id: str
    pose: Pose


class _StatePose(msgspec.Struct):
    """The fields of a State that the pose needs (other fields are ignored)."""

    t_ns: int
    position_ned_m: tuple[float, float, float]
    q_body_to_ned: tuple[float, float, float, float]


SCHEMAS: Final[dict[str, tuple[str, type[msgspec.Struct]]]] = {
    TF_TOPIC: ("foxglove.FrameTransform", FrameTransform),
    POSE_TOPIC: ("foxglove.PoseInFrame", PoseInFrame),
}
"""Derived topic -> (Foxglove schema name, struct)."""


def json_schema(struct: type[msgspec.Struct]) -> dict[str, Any]:
    """Self-contained JSON Schema of one of the structs above."""
    schema = msgspec.json.schema(struct)
    definitions = schema.pop("$defs", {})
    top = dict(definitions.pop(struct.__name__))
    if definitions:
        top["$defs"] = definitions
    return top


_encoder = msgspec.json.Encoder()
_decoder = msgspec.json.Decoder(_StatePose)


def pose_messages(state_payload: bytes) -> dict[str, bytes]:
    """Derived topic -> encoded Foxglove message for one encoded State; raises msgspec errors."""
    state = _decoder.decode(state_payload)
    n, e, d = state.position_ned_m
    w, x, y, z = quat_multiply(Q_ENU_FROM_NED, state.q_body_to_ned)
    stamp = Time(sec=state.t_ns // 1_000_000_000, nsec=state.t_ns % 1_000_000_000)
    position = Vector3(x=e, y=n, z=-d)
    rotation = Quaternion(x=x, y=y, z=z, w=w)
    return {
        TF_TOPIC: _encoder.encode(FrameTransform(stamp, WORLD_FRAME, AIRCRAFT_FRAME, position, rotation)),
        POSE_TOPIC: _encoder.encode(PoseInFrame(stamp, WORLD_FRAME, Pose(position, rotation))),
    }
