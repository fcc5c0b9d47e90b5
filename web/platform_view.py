"""The motion platform as the 3D view draws it: base, top plate and six legs coloured by stroke used.

Frames. The platform's own frame (:mod:`cueing.platform`) is NED-like and fixed to the base: x forward,
y right, z down, origin at the upper platform's motion reference point in its neutral pose; a pose is
``[x, y, z m, roll, pitch, yaw rad]`` relative to neutral (ZYX Euler, moving → base). The viewer puts
that frame beside the aircraft, turned to the aircraft's heading (so the platform's forward is the
aircraft's), drawn :data:`DISPLAY_SCALE` times its true size so a 2.4 m wide platform reads next to a
10 m span (the meshes and segments here are in drawn metres: true metres × DISPLAY_SCALE). The
legs are drawn from the geometry's joints (``cueing.kinematics.leg_vectors``) at the pose the message
reports (the safety stage's or the servos' achieved pose), and coloured by the stroke each leg uses
(its message length against its stroke limits): green at neutral, yellow at half stroke, red at a limit.

Pure numpy (and ``cueing``), so it is unit-tested without a browser.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh

from cueing.kinematics import leg_vectors
from cueing.platform import PlatformGeometry
from simulator.cueing_stage import platform_geometry
from web.aeroplane_mesh import Part
from web.scene import heading_rad

DISPLAY_SCALE = 3.0
"""Drawn size over true size (the aircraft is drawn at true size)."""
PLATE_THICKNESS_M = 0.06
"""Thickness of the base and top plates, m (true size)."""
LEG_THICKNESS_M = 0.07 * DISPLAY_SCALE
"""Drawn thickness of a leg, m in the world (a line's thickness is not scaled with its parent)."""
SIDE_GAP_M = 5.0
"""Distance from the aircraft's wing tip to the platform's centre, m, at the aircraft's height."""

GREEN = np.array([40.0, 200.0, 80.0])
YELLOW = np.array([240.0, 200.0, 40.0])
RED = np.array([230.0, 40.0, 30.0])

Array = npt.NDArray[np.float64]


@functools.lru_cache(maxsize=8)
def geometry(name: str) -> PlatformGeometry:
    """The platform preset a message names (``PlatformCommand.platform``); ValueError naming the known."""
    return platform_geometry(name)


def stroke_used(geometry: PlatformGeometry, leg_lengths_m: npt.ArrayLike) -> Array:
    """Fraction of its stroke each leg uses (6,), 0 at the neutral length, 1 at either limit (clipped).

    The extending and the retracting side are measured separately: (L − L0)/(Lmax − L0) above neutral,
    (L0 − L)/(L0 − Lmin) below.
    """
    lengths = np.asarray(leg_lengths_m, dtype=np.float64)
    if lengths.shape != (6,) or not np.all(np.isfinite(lengths)):
        raise ValueError(f"leg lengths must be 6 finite numbers (m), got {leg_lengths_m!r}")
    neutral = geometry.neutral_leg_length_m
    up = (lengths - neutral) / (geometry.leg_length_max_m - neutral)
    down = (neutral - lengths) / (neutral - geometry.leg_length_min_m)
    return np.clip(np.where(lengths >= neutral, up, down), 0.0, 1.0)


def stroke_colours(used: npt.ArrayLike) -> npt.NDArray[np.uint8]:
    """RGB (6, 3) per leg for its stroke used: green (0) → yellow (0.5) → red (1), linear in between."""
    f = np.clip(np.asarray(used, dtype=np.float64), 0.0, 1.0)[:, None]
    low = GREEN + (YELLOW - GREEN) * np.minimum(f, 0.5) * 2.0
    colours = np.where(f <= 0.5, low, YELLOW + (RED - YELLOW) * (f - 0.5) * 2.0)
    return np.rint(colours).astype(np.uint8)


def leg_segments(geometry: PlatformGeometry, pose: npt.ArrayLike) -> npt.NDArray[np.float32]:
    """The legs (6, 2, 3) as base joint → platform joint, platform frame, drawn m."""
    start = geometry.base_joints_m
    segments = np.stack([start, start + leg_vectors(geometry, pose)], axis=1)
    return (DISPLAY_SCALE * segments).astype(np.float32)


def top_position(pose: npt.ArrayLike) -> Array:
    """Where the top plate's frame sits for a pose, platform frame, drawn m."""
    return DISPLAY_SCALE * np.asarray(pose, dtype=np.float64)[:3]


def _plate(name: str, joints_m: npt.ArrayLike, z_m: float, color: tuple[int, int, int]) -> Part:
    """A plate through six joints (true m), as the hull of their hexagon about ``z_m``, drawn m."""
    joints = np.asarray(joints_m, dtype=np.float64)
    outline = joints[:, :2] * 1.08  # a little beyond the joints, so the legs end on the plate
    points = np.vstack(
        [np.column_stack([outline, np.full(6, z_m + dz)]) for dz in (-PLATE_THICKNESS_M, PLATE_THICKNESS_M)]
    )
    mesh = trimesh.convex.convex_hull(DISPLAY_SCALE * points)
    return Part(name, mesh.vertices.astype(np.float32), mesh.faces.astype(np.uint32), color)


def base_plate(geometry: PlatformGeometry) -> Part:
    """The fixed base (platform frame, m): a hexagon through the base joints, below them."""
    z = float(geometry.base_joints_m[0, 2]) + PLATE_THICKNESS_M
    return _plate("base", geometry.base_joints_m, z, (95, 100, 110))


def top_plate(geometry: PlatformGeometry) -> Part:
    """The moving plate (its own frame, m, origin at the motion reference point): through its joints."""
    z = float(geometry.platform_joints_m[0, 2]) - PLATE_THICKNESS_M
    return _plate("top", geometry.platform_joints_m, z, (60, 110, 200))


@dataclass(frozen=True)
class Placement:
    """Where the platform's frame sits in the viser world (NED): position (m) and orientation (w, x, y, z)."""

    position_m: Array
    wxyz: Array


def placement(
    aircraft_position_ned_m: npt.ArrayLike, q_body_to_ned: npt.ArrayLike, span_m: float
) -> Placement:
    """The platform beside the aircraft: to its right (``span_m / 2 + SIDE_GAP_M`` along the heading's
    right), at its height, turned to its heading (not its bank or pitch: the base is level)."""
    psi = heading_rad(q_body_to_ned)
    right = np.array([-math.sin(psi), math.cos(psi), 0.0])
    position = np.asarray(aircraft_position_ned_m, dtype=np.float64) + (span_m / 2 + SIDE_GAP_M) * right
    return Placement(position, np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)]))
