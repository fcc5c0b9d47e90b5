"""A runway: where it is and how it is approached (for the ground, the view and the ILS autopilot).

Flat Earth: positions are local NED of the run's origin, m. The threshold is the landing end's
centre line point; the runway runs from it along ``heading_rad`` (true, from north, clockwise) for
``length_m``. The glide slope's reference point is ``glide_slope_aim_m`` beyond the threshold on the
centre line, at ground level, and the localiser antenna sits at the far end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Runway:
    """A runway on flat Earth (local NED, m; angles in rad)."""

    threshold_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    heading_rad: float = 0.0
    length_m: float = 2000.0
    width_m: float = 45.0
    glide_slope_rad: float = math.radians(3.0)
    glide_slope_aim_m: float = 300.0
    name: str = "36"

    def along_across_m(self, position_ned_m: tuple[float, float, float]) -> tuple[float, float]:
        """Distance of a point along the runway from the threshold (+ towards the far end) and across
        it (+ right of the centre line looking along the heading), m."""
        dn = position_ned_m[0] - self.threshold_ned_m[0]
        de = position_ned_m[1] - self.threshold_ned_m[1]
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return dn * c + de * s, -dn * s + de * c

    def glide_slope_height_m(self, position_ned_m: tuple[float, float, float]) -> float:
        """Height above the threshold the glide slope asks for at this point, m (0 at the aim point)."""
        along, _ = self.along_across_m(position_ned_m)
        return max(0.0, (self.glide_slope_aim_m - along) * math.tan(self.glide_slope_rad))

    def height_above_glide_slope_m(self, position_ned_m: tuple[float, float, float]) -> float:
        """Height of a point above the glide slope, m (+ above it; the point's height over the threshold
        less :meth:`glide_slope_height_m`)."""
        height = -(position_ned_m[2] - self.threshold_ned_m[2])
        return height - self.glide_slope_height_m(position_ned_m)

    def glide_slope_descent_mps(self, v_ned_mps: tuple[float, float, float]) -> float:
        """The descent rate (m/s, down) that follows the glide slope at this velocity's ground speed along
        the runway's heading."""
        along = v_ned_mps[0] * math.cos(self.heading_rad) + v_ned_mps[1] * math.sin(self.heading_rad)
        return along * math.tan(self.glide_slope_rad)
