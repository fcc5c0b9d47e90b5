"""The one conversion from the simulator's frames into the browser's 3D world.

The viser world *is* local-level NED (x north, y east, z down, metres, origin at the runway): the
viewer calls ``server.scene.set_up_direction(UP_DIRECTION)`` so that −z is drawn up, and then
positions (``position_ned_m``) and attitudes (``q_body_to_ned``, body FRD → NED, scalar first) are
given to viser unchanged. The aeroplane mesh is built in body FRD (``web.aeroplane_mesh``), so the
node that carries it takes the State's quaternion as its ``wxyz`` directly.

Everything here is pure numpy, so it is unit-tested without a browser.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

UP_DIRECTION: Final = "-z"
"""Up in the viser world: NED's −z (``set_up_direction`` argument)."""

UP_VECTOR: Final = (0.0, 0.0, -1.0)
"""Up in the viser world as a vector (for per-client camera ``up_direction``)."""

Array = npt.NDArray[np.float64]


def normalised_quaternion(q_wxyz: npt.ArrayLike) -> Array:
    """``q`` (w, x, y, z) scaled to unit norm; ValueError if it is not finite or near zero."""
    q = np.asarray(q_wxyz, dtype=np.float64)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f"quaternion must be 4 finite numbers, got {q_wxyz!r}")
    norm = float(np.linalg.norm(q))
    if not 0.5 < norm < 1.5:
        raise ValueError(f"quaternion norm {norm:.3g} is far from 1")
    return q / norm


def rotation_matrix(q_wxyz: npt.ArrayLike) -> Array:
    """3×3 matrix of the unit quaternion (w, x, y, z): ``v_ned = R @ v_body`` for q_body_to_ned."""
    w, x, y, z = normalised_quaternion(q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Array:
    """q_body_to_ned (w, x, y, z) of z-y-x Euler angles (yaw psi, then pitch theta, then roll phi)."""
    cr, sr = np.cos(roll_rad / 2), np.sin(roll_rad / 2)
    cp, sp = np.cos(pitch_rad / 2), np.sin(pitch_rad / 2)
    cy, sy = np.cos(yaw_rad / 2), np.sin(yaw_rad / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def body_points_to_scene(
    points_body_m: npt.ArrayLike, position_ned_m: npt.ArrayLike, q_body_to_ned: npt.ArrayLike
) -> Array:
    """Where body-FRD points (N, 3, m) of the aircraft land in the viser world (NED, m).

    This is what viser does with a node at ``position=position_ned_m, wxyz=q_body_to_ned``; it is
    here so tests can check the drawn aeroplane's orientation without a browser.
    """
    points = np.asarray(points_body_m, dtype=np.float64).reshape(-1, 3)
    return points @ rotation_matrix(q_body_to_ned).T + np.asarray(position_ned_m, dtype=np.float64)


def scene_position(position_ned_m: npt.ArrayLike) -> Array:
    """A NED position (m) as a viser world position (the same numbers; checked finite)."""
    p = np.asarray(position_ned_m, dtype=np.float64)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"position must be 3 finite numbers, got {position_ned_m!r}")
    return p


def heading_rad(q_body_to_ned: npt.ArrayLike) -> float:
    """Heading of the body x axis projected on the horizontal, rad from north, east positive.

    Falls back to 0 (north) when the nose points straight up or down.
    """
    nose = rotation_matrix(q_body_to_ned)[:, 0]
    if np.hypot(nose[0], nose[1]) < 1e-6:
        return 0.0
    return float(np.arctan2(nose[1], nose[0]))


def chase_camera(
    position_ned_m: npt.ArrayLike,
    q_body_to_ned: npt.ArrayLike,
    distance_m: float = 28.0,
    height_m: float = 7.0,
    look_ahead_m: float = 6.0,
    scale: float = 1.0,
) -> tuple[Array, Array]:
    """Eye and look-at points (viser world = NED, m) of a camera behind and above the aircraft.

    The camera follows the heading only (not roll or pitch), so the horizon stays level: it sits
    ``scale * distance_m`` behind the CG along the horizontal heading, ``scale * height_m`` above it,
    and looks at a point ``scale * look_ahead_m`` ahead of the CG (the same view of a larger aircraft).
    """
    p = scene_position(position_ned_m)
    psi = heading_rad(q_body_to_ned)
    forward = np.array([np.cos(psi), np.sin(psi), 0.0])
    up = np.asarray(UP_VECTOR)
    eye = p - scale * distance_m * forward + scale * height_m * up
    target = p + scale * look_ahead_m * forward
    return eye, target


def cockpit_camera(
    position_ned_m: npt.ArrayLike,
    q_body_to_ned: npt.ArrayLike,
    eye_body_m: npt.ArrayLike,
    look_m: float = 1000.0,
) -> tuple[Array, Array, Array]:
    """Eye, look-at point and up direction (viser world = NED) of the pilot's view.

    The eye is ``eye_body_m`` (body FRD, m) from the CG (the mesh's ``AircraftMesh.pilot_eye_m``); the
    camera looks along the body x axis, to a point ``look_m`` ahead, and its up is the body's up (−z):
    the view pitches, banks and turns with the aircraft, so the horizon tilts by the bank angle. The up
    is a unit vector square to the view, which is what the browser camera's ``up_direction`` needs
    to roll exactly (see the viewer).
    """
    rotation = rotation_matrix(q_body_to_ned)
    eye = scene_position(position_ned_m) + rotation @ np.asarray(eye_body_m, dtype=np.float64)
    return eye, eye + look_m * rotation[:, 0], -rotation[:, 2]


def orbit_camera(
    position_ned_m: npt.ArrayLike, eye_m: npt.ArrayLike, target_m: npt.ArrayLike
) -> tuple[Array, Array]:
    """Eye and look-at point of an orbit camera carried along with the aircraft.

    The user drags the camera around its look-at point in the browser; this keeps the eye's offset
    from that point (``eye_m - target_m``, as the browser last reported them) and moves the look-at
    point to the aircraft, so the view orbits the aircraft wherever it flies.
    """
    p = scene_position(position_ned_m)
    offset = np.asarray(eye_m, dtype=np.float64) - np.asarray(target_m, dtype=np.float64)
    return p + offset, p
