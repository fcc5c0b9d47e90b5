"""The world around the aircraft: a sky dome and a ground disc that meet at a far horizon.

A pilot judges attitude against the horizon, so the view needs one all round, as far away as the
camera sees. The backdrop is built about a point on the ground (NED, z = 0) and the viewer moves it
horizontally with the aircraft, so the horizon stays at the same distance wherever the aircraft is.
Seen from height h, the disc's edge at radius R is atan(h / R) below the true horizon: 1.4° at
1000 m for the default 40 km.

The dome is a stack of bands from the horizon to the zenith, each one colour (haze at the horizon,
deeper blue above), unlit (emissive), drawn from both sides. Frames: NED, m; "up" is −z.
"""

from __future__ import annotations

import numpy as np
import trimesh

from web.aeroplane_mesh import Part

RADIUS_M = 40_000.0
"""Distance to the horizon drawn, m (inside the viewer camera's far plane)."""

HORIZON_RGB = (214, 226, 238)
ZENITH_RGB = (62, 118, 196)
GROUND_RGB = (176, 190, 158)


def _band(name: str, low_rad: float, high_rad: float, radius_m: float, color: tuple[int, int, int]) -> Part:
    """A ring of the dome between two elevations (rad above the horizon), faces toward the centre."""
    n = 64
    azimuth = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rings = []
    for elevation in (low_rad, high_rad):
        horizontal = radius_m * np.cos(elevation)
        rings.append(
            np.column_stack(
                [
                    horizontal * np.cos(azimuth),
                    horizontal * np.sin(azimuth),
                    np.full(n, -radius_m * np.sin(elevation)),
                ]
            )
        )
    vertices = np.vstack(rings).astype(np.float32)
    i = np.arange(n)
    j = (i + 1) % n
    faces = np.vstack([np.column_stack([i, n + i, j]), np.column_stack([j, n + i, n + j])]).astype(np.uint32)
    return Part(name=name, vertices=vertices, faces=faces, color=color)


def sky(radius_m: float = RADIUS_M, bands: int = 20) -> list[Part]:
    """The dome as ``bands`` bands from the horizon to the zenith, colours blended horizon → zenith.

    The bands are narrow near the horizon (where the colour changes fastest) and wide above.
    """
    edges = np.radians(90.0) * np.linspace(0.0, 1.0, bands + 1) ** 1.6
    horizon, zenith = np.asarray(HORIZON_RGB, float), np.asarray(ZENITH_RGB, float)
    parts = []
    for k in range(bands):
        f = (k + 0.5) / bands
        color = tuple(int(c) for c in np.rint(horizon + (zenith - horizon) * f**0.7))
        parts.append(_band(f"sky_{k}", float(edges[k]), float(edges[k + 1]), radius_m, color))  # type: ignore[arg-type]
    return parts


def ground(radius_m: float = RADIUS_M) -> Part:
    """A flat disc on the ground (z = 0), m, facing up (−z)."""
    n = 96
    azimuth = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rim = np.column_stack([radius_m * np.cos(azimuth), radius_m * np.sin(azimuth), np.zeros(n)])
    vertices = np.vstack([[0.0, 0.0, 0.0], rim]).astype(np.float32)
    i = np.arange(n)
    faces = np.column_stack([np.zeros(n, dtype=int), 1 + i, 1 + (i + 1) % n]).astype(np.uint32)
    return Part(name="ground_disc", vertices=vertices, faces=faces, color=GROUND_RGB)


def _linear(srgb_8bit: int) -> float:
    """An sRGB colour component (0..255) as linear light (glTF colour factors are linear)."""
    c = srgb_8bit / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def unlit_mesh(part: Part) -> trimesh.Trimesh:
    """``part`` as a mesh that glows in its own colour whatever the lights (black base, emissive colour,
    both sides), so the sky does not darken where the scene's lights do not reach it."""
    material = trimesh.visual.material.PBRMaterial(
        baseColorFactor=[0, 0, 0, 255],
        emissiveFactor=[_linear(c) for c in part.color],
        metallicFactor=0.0,
        roughnessFactor=1.0,
        doubleSided=True,
    )
    mesh = trimesh.Trimesh(vertices=part.vertices, faces=part.faces, process=False)
    mesh.visual = trimesh.visual.TextureVisuals(material=material)
    return mesh
