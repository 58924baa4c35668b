"""Trap prefabs (U, box canyon, V) -> thick wall segments.

Geometry, in the trap's local frame (u along heading_deg = INTO the trap, v to its left), with
the footprint centred on (x_m, y_m): u in [-depth/2, +depth/2], v in [-width/2, +width/2].
The mouth is the side u = -depth/2, the closed back is u = +depth/2. Wall centre lines lie on the
footprint's edges; every wall is extended by thickness/2 at both ends so corners close.

- "U":   back wall (u = +d/2) and two side walls (v = +-w/2): a dead end as wide as the mouth.
- "box": a U whose mouth is narrowed by two lips of width/4 each (v from +-w/2 toward the
         axis at u = -d/2): a box canyon, harder to leave than to enter.
- "V":   two walls from the mouth corners (u = -d/2, v = +-w/2) to the apex (u = +d/2, v = 0).
"""

from __future__ import annotations

import math

from sim.scenario import TrapPrefab, WallObstacle


def _local_walls(kind: str, width_m: float, depth_m: float) -> list[tuple[float, float, float,
                                                                         float]]:
    """Wall centre lines (u0, v0, u1, v1) in the trap frame before end extension."""
    hd, hw = depth_m / 2.0, width_m / 2.0
    if kind == "V":
        return [(-hd, -hw, hd, 0.0), (-hd, hw, hd, 0.0)]
    walls = [(hd, -hw, hd, hw), (-hd, -hw, hd, -hw), (-hd, hw, hd, hw)]
    if kind == "box":
        lip = width_m / 4.0
        walls += [(-hd, -hw, -hd, -hw + lip), (-hd, hw, -hd, hw - lip)]
    return walls


def trap_walls(trap: TrapPrefab) -> list[WallObstacle]:
    """The thick walls that make up `trap`, in world coordinates."""
    if trap.kind not in ("U", "box", "V"):
        raise ValueError(f"kind: must be U, box or V, got {trap.kind!r}")
    h = math.radians(trap.heading_deg)
    c, s = math.cos(h), math.sin(h)
    ext = trap.thickness_m / 2.0
    out = []
    for u0, v0, u1, v1 in _local_walls(trap.kind, trap.width_m, trap.depth_m):
        length = math.hypot(u1 - u0, v1 - v0)
        du, dv = (u1 - u0) / length * ext, (v1 - v0) / length * ext
        u0, v0, u1, v1 = u0 - du, v0 - dv, u1 + du, v1 + dv  # close the corners
        x0 = trap.x_m + c * u0 - s * v0
        y0 = trap.y_m + s * u0 + c * v0
        x1 = trap.x_m + c * u1 - s * v1
        y1 = trap.y_m + s * u1 + c * v1
        out.append(WallObstacle(x0, y0, x1, y1, trap.thickness_m))
    return out


def trap_mouth_xy(trap: TrapPrefab) -> tuple[float, float]:
    """World position of the centre of the trap's mouth (where a robot enters)."""
    h = math.radians(trap.heading_deg)
    return (trap.x_m - math.cos(h) * trap.depth_m / 2.0,
            trap.y_m - math.sin(h) * trap.depth_m / 2.0)
