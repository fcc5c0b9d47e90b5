"""A procedural light aeroplane for the 3D view, built in body axes.

Frame and units: body FRD (x forward through the nose, y out of the right wing, z down), metres,
origin at the centre of gravity. So the fin points along body −z and, with the aircraft upright and
level, up in NED. Overall size: span 10.0 m, length about 8.2 m, height about 2.3 m.

Every part is the convex hull of a few stations (trimesh / qhull), so each is closed, with outward
normals and consistent winding, and has its own colour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh

SPAN_M = 10.0
"""Wing span, m."""

NOSE_X_M = 3.2
"""Body x of the nose tip, m (ahead of the CG)."""


@dataclass(frozen=True)
class Part:
    """One coloured, closed mesh of the aeroplane, in body FRD metres."""

    name: str
    vertices: npt.NDArray[np.float32]
    """(V, 3) vertex positions, body FRD, m."""
    faces: npt.NDArray[np.uint32]
    """(F, 3) vertex indices per triangle, counter-clockwise seen from outside."""
    color: tuple[int, int, int]
    """RGB, 0..255."""


def _hull(name: str, points: npt.ArrayLike, color: tuple[int, int, int]) -> Part:
    mesh = trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))
    return Part(
        name=name,
        vertices=np.asarray(mesh.vertices, dtype=np.float32),
        faces=np.asarray(mesh.faces, dtype=np.uint32),
        color=color,
    )


def _ring(x: float, radius_y: float, radius_z: float, z_centre: float = 0.0, n: int = 16) -> np.ndarray:
    """An elliptic cross-section of the fuselage at body station ``x`` (m)."""
    angle = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([np.full(n, x), radius_y * np.cos(angle), z_centre + radius_z * np.sin(angle)])


def _slab(outline_xy: list[tuple[float, float]], z: float, thickness: float) -> np.ndarray:
    """A flat surface (wing, tailplane) from its planform in the body x-y plane, at height ``z``."""
    outline = np.asarray(outline_xy, dtype=np.float64)
    top = np.column_stack([outline, np.full(len(outline), z - thickness / 2)])
    bottom = np.column_stack([outline, np.full(len(outline), z + thickness / 2)])
    return np.vstack([top, bottom])


def _fin(outline_xz: list[tuple[float, float]], thickness: float) -> np.ndarray:
    """A vertical surface from its profile in the body x-z plane (z negative is up)."""
    outline = np.asarray(outline_xz, dtype=np.float64)
    n = len(outline)
    left = np.column_stack([outline[:, 0], np.full(n, -thickness / 2), outline[:, 1]])
    right = np.column_stack([outline[:, 0], np.full(n, thickness / 2), outline[:, 1]])
    return np.vstack([left, right])


def aeroplane_parts() -> list[Part]:
    """The aeroplane as coloured parts: fuselage, canopy, wing, tailplane, fin, propeller hub.

    Low wing with a little dihedral, tapered; conventional tail. The nose tip is at
    ``(NOSE_X_M, 0, 0)``, the wing tips at ``y = ±SPAN_M / 2``, the fin tip at about ``z = −2.2``.
    """
    white = (235, 235, 240)
    blue = (30, 80, 190)
    red = (200, 35, 35)
    dark = (35, 40, 60)

    fuselage_stations = [
        _ring(NOSE_X_M - 0.35, 0.35, 0.35),
        _ring(2.5, 0.55, 0.6),
        _ring(1.5, 0.6, 0.7),
        _ring(-0.5, 0.55, 0.65),
        _ring(-3.0, 0.3, 0.35, z_centre=-0.1),
        _ring(-4.8, 0.12, 0.15, z_centre=-0.2),
    ]
    fuselage = _hull("fuselage", np.vstack(fuselage_stations), white)
    spinner = _hull("spinner", np.vstack([_ring(NOSE_X_M - 0.4, 0.3, 0.3), [[NOSE_X_M, 0.0, 0.0]]]), red)
    canopy = _hull(
        "canopy",
        np.vstack([_ring(x, 0.45, 0.35, z_centre=-0.55) for x in (1.6, 0.8, -0.2)]),
        dark,
    )

    half = SPAN_M / 2
    dihedral = np.tan(np.radians(4.0))
    root_z = 0.35  # low wing: below the fuselage centre line (z down)

    def wing_half(sign: float) -> Part:
        root = [(1.2, 0.0), (-0.5, 0.0)]
        tip = [(0.8, sign * half), (-0.3, sign * half)]
        points = np.vstack(
            [
                _slab(root, root_z, 0.22),
                _slab(tip, root_z - dihedral * half, 0.1),
            ]
        )
        return _hull("wing_right" if sign > 0 else "wing_left", points, blue)

    tailplane = _hull(
        "tailplane",
        _slab([(-3.9, -1.8), (-3.9, 1.8), (-4.9, 1.8), (-4.9, -1.8), (-3.4, 0.0)], -0.2, 0.08),
        blue,
    )
    fin = _hull(
        "fin",
        _fin([(-3.2, -0.3), (-4.9, -0.3), (-4.95, -2.2), (-4.35, -2.2)], 0.1),
        red,
    )
    return [fuselage, spinner, canopy, wing_half(+1.0), wing_half(-1.0), tailplane, fin]


def aeroplane_mesh() -> trimesh.Trimesh:
    """All parts as one uncoloured trimesh (body FRD, m), e.g. for tests or export."""
    meshes = [trimesh.Trimesh(vertices=p.vertices, faces=p.faces, process=False) for p in aeroplane_parts()]
    return trimesh.util.concatenate(meshes)
