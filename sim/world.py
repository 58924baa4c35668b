"""Compiled world geometry: one segment array + one circle array, a bucket index, ray casting,
clearance and collision, plus the (dynamic) humans.

Everything static is compiled once by `World.from_scenario`: polygons -> their edges, walls and
trap prefabs -> rectangle edges, the floor bounds -> four boundary walls, the raster -> the
boundary edges between occupied and free cells merged into maximal straight runs. So a sensor
ray meets a ROS-map wall exactly as it meets a drawn one. Humans stay circles that move with time.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from sim.scenario import (
    CircleObstacle,
    Human,
    PolygonObstacle,
    RasterLayer,
    Scenario,
    WallObstacle,
)
from sim.traps import trap_walls

BUCKET_M = 1.0  # spatial-index bucket side: about one sensor range step
INDEX_MIN_SEGMENTS = 64  # below this many segments gathering from buckets costs more than it saves


def wall_corners(wall: WallObstacle) -> np.ndarray:
    """(4, 2) corners of the thick wall's rectangle, counter-clockwise."""
    p0 = np.array([wall.x0_m, wall.y0_m], float)
    p1 = np.array([wall.x1_m, wall.y1_m], float)
    d = p1 - p0
    n = np.array([-d[1], d[0]]) / np.hypot(d[0], d[1]) * (wall.thickness_m / 2.0)
    return np.array([p0 - n, p1 - n, p1 + n, p0 + n])


def polygon_edges(points: np.ndarray) -> np.ndarray:
    """(P, 2) closed polygon vertices -> (P, 4) edges [x0, y0, x1, y1]."""
    pts = np.asarray(points, float)
    return np.hstack([pts, np.roll(pts, -1, axis=0)])


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of True along axis 1 of a 2-D bool array: (line, start, stop) index arrays."""
    lines, n = mask.shape
    padded = np.zeros((lines, n + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    step = np.diff(padded, axis=1)  # +1 at a run start, -1 one past its end
    line_s, start = np.nonzero(step == 1)
    _line_e, stop = np.nonzero(step == -1)  # same order: row-major, one stop per start
    return line_s, start, stop


def raster_edges(occupied: np.ndarray, resolution_m: float,
                 origin_xy: tuple[float, float]) -> np.ndarray:
    """Boundary edges between occupied and free cells (outside = free), merged into maximal
    straight runs. occupied: (rows, cols) bool, row 0 = lowest y. Returns (E, 4)."""
    occ = np.asarray(occupied, dtype=bool)
    rows, cols = occ.shape
    ox, oy = origin_xy
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = occ
    # Horizontal edge on grid line y = oy + r * res (r = 0..rows) above/below differ.
    horiz = pad[1:, 1:-1] != pad[:-1, 1:-1]  # (rows + 1, cols)
    r, c0, c1 = _runs(horiz)
    h = np.column_stack([ox + c0 * resolution_m, oy + r * resolution_m,
                         ox + c1 * resolution_m, oy + r * resolution_m])
    # Vertical edge on grid line x = ox + c * res (c = 0..cols) where left/right differ.
    vert = (pad[1:-1, 1:] != pad[1:-1, :-1]).T  # (cols + 1, rows)
    c, r0, r1 = _runs(vert)
    v = np.column_stack([ox + c * resolution_m, oy + r0 * resolution_m,
                         ox + c * resolution_m, oy + r1 * resolution_m])
    return np.vstack([h, v]).astype(float)


class _BucketIndex:
    """Uniform grid of square buckets; each item registered in every bucket its box touches.

    Stored CSR-style (starts (nx*ny + 1,), items (K,)), bucket id = j * nx + i, so one row of
    buckets is one contiguous slice and a box query is at most a few slices.
    """

    def __init__(self, boxes: np.ndarray, extent: tuple[float, float, float, float],
                 bucket_m: float):
        self.bucket_m = bucket_m
        self.x0, self.y0 = extent[0], extent[1]
        self.nx = max(1, math.ceil((extent[2] - extent[0]) / bucket_m))
        self.ny = max(1, math.ceil((extent[3] - extent[1]) / bucket_m))
        n = len(boxes)
        if n == 0:
            self.starts = np.zeros(self.nx * self.ny + 1, dtype=np.int64)
            self.items = np.zeros(0, dtype=np.int64)
            return
        i0, j0 = self._cell(boxes[:, 0], boxes[:, 1])
        i1, j1 = self._cell(boxes[:, 2], boxes[:, 3])
        wi, wj = i1 - i0 + 1, j1 - j0 + 1
        counts = wi * wj
        item = np.repeat(np.arange(n), counts)
        # k-th bucket of item m: offset k -> (i0 + k % wi, j0 + k // wi)
        k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        bi = np.repeat(i0, counts) + k % np.repeat(wi, counts)
        bj = np.repeat(j0, counts) + k // np.repeat(wi, counts)
        bucket = bj * self.nx + bi
        order = np.argsort(bucket, kind="stable")
        self.items = item[order]
        self.starts = np.concatenate([[0], np.cumsum(np.bincount(bucket,
                                                                 minlength=self.nx * self.ny))])

    def _cell(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i = np.clip(np.floor((x - self.x0) / self.bucket_m), 0, self.nx - 1).astype(np.int64)
        j = np.clip(np.floor((y - self.y0) / self.bucket_m), 0, self.ny - 1).astype(np.int64)
        return i, j

    def query(self, xlo: float, ylo: float, xhi: float, yhi: float) -> np.ndarray:
        """Ids of the items registered in the buckets the box touches (an item spanning several
        buckets repeats: de-duplicating costs more than the repeated tests, which are exact)."""
        b = self.bucket_m
        i0 = max(0, int((xlo - self.x0) // b))
        i1 = min(self.nx - 1, int((xhi - self.x0) // b))
        j0 = max(0, int((ylo - self.y0) // b))
        j1 = min(self.ny - 1, int((yhi - self.y0) // b))
        if i0 > i1 or j0 > j1:
            return self.items[:0]
        starts, items, nx = self.starts, self.items, self.nx
        parts = [items[starts[j * nx + i0]:starts[j * nx + i1 + 1]] for j in range(j0, j1 + 1)]
        return np.concatenate(parts) if len(parts) > 1 else parts[0]

    def covers_all(self, xlo: float, ylo: float, xhi: float, yhi: float) -> bool:
        return (xlo <= self.x0 and ylo <= self.y0 and xhi >= self.x0 + self.nx * self.bucket_m
                and yhi >= self.y0 + self.ny * self.bucket_m)


@dataclass(frozen=True)
class _Solid:
    """A closed vector solid (polygon or wall rectangle): its slice of the segment array."""

    start: int
    stop: int


class _Window:
    """The deduplicated candidates of one bucket window and their per-segment terms, built once:
    a robot stays inside one window for many control steps, so a step only looks it up.

    Ray casting is one matrix product: with ray rows R_i = [1, ox, oy, dx, dy, dy, -dx, q_i]
    (origin o and direction d relative to the window's reference point, q = -(ox dy - oy dx))
    and segment columns of `ray_mat` (8, 3K), R @ ray_mat = [cross(p0 - o, e) | cross(d, e) |
    cross(p0 - o, d)] (N, 3K): the numerators and denominator of the ray parameter t and the
    segment parameter s. Coordinates are taken relative to the window centre so the constant
    cross(p0, e) stays small (no cancellation from large world coordinates).
    """

    __slots__ = ("seg_ids", "ref_x", "ref_y", "ray_mat", "seg_len", "circles",
                 "x0", "y0", "ex", "ey", "len2")

    def __init__(self, world: World, seg_ids: np.ndarray, circ_ids: np.ndarray | None,
                 ref_xy: tuple[float, float]):
        ids = np.unique(seg_ids)
        k = len(ids)
        self.seg_ids = ids
        self.ref_x, self.ref_y = ref_xy
        self.x0, self.y0 = world._x0[ids], world._y0[ids]
        self.ex, self.ey = world._ex[ids], world._ey[ids]
        self.len2 = world._len2[ids]
        self.seg_len = world._len[ids]
        rx, ry = self.x0 - self.ref_x, self.y0 - self.ref_y
        m = np.zeros((8, 3 * k))
        m[0, :k] = rx * self.ey - ry * self.ex
        m[1, :k] = -self.ey
        m[2, :k] = self.ex
        m[3, k:2 * k] = self.ey
        m[4, k:2 * k] = -self.ex
        m[5, 2 * k:] = rx
        m[6, 2 * k:] = ry
        m[7, 2 * k:] = 1.0
        self.ray_mat = m
        circ = world._circ if circ_ids is None else world._circ[np.unique(circ_ids)]
        self.circles = np.ascontiguousarray(circ)


class World:
    """Static geometry (segments (M, 4), circles (C, 3)) + humans, with a bucket index."""

    def __init__(self, segments: np.ndarray, circles: np.ndarray, humans: list[Human],
                 bounds_m: tuple[float, float, float, float], raster: RasterLayer | None = None,
                 solids: list[_Solid] | None = None, bucket_m: float = BUCKET_M,
                 index_min_segments: int = INDEX_MIN_SEGMENTS):
        seg = np.ascontiguousarray(np.asarray(segments, float).reshape(-1, 4))
        circ = np.ascontiguousarray(np.asarray(circles, float).reshape(-1, 3))
        if not (np.all(np.isfinite(seg)) and np.all(np.isfinite(circ))):
            raise ValueError("segments/circles: must be finite")
        self._seg = seg
        self._circ = circ
        self.bounds_m = tuple(float(v) for v in bounds_m)
        self.raster = raster
        self._humans = copy.deepcopy(list(humans))  # a snapshot: the editor may mutate its own
        self._human_r = np.array([h.radius_m for h in self._humans], float)
        self._hcache: tuple[float, np.ndarray] | None = None
        # Per-segment arrays, computed once.
        self._x0, self._y0 = seg[:, 0].copy(), seg[:, 1].copy()
        self._ex, self._ey = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
        self._len = np.hypot(self._ex, self._ey)
        self._len2 = np.maximum(self._len ** 2, 1e-300)
        solids = solids or []
        self._solids = solids
        self._solid_box = np.array(
            [[seg[s.start:s.stop, 0::2].min(), seg[s.start:s.stop, 1::2].min(),
              seg[s.start:s.stop, 0::2].max(), seg[s.start:s.stop, 1::2].max()]
             for s in solids], float).reshape(-1, 4)
        seg_box = np.column_stack([np.minimum(seg[:, 0], seg[:, 2]),
                                   np.minimum(seg[:, 1], seg[:, 3]),
                                   np.maximum(seg[:, 0], seg[:, 2]),
                                   np.maximum(seg[:, 1], seg[:, 3])])
        circ_box = np.column_stack([circ[:, 0] - circ[:, 2], circ[:, 1] - circ[:, 2],
                                    circ[:, 0] + circ[:, 2], circ[:, 1] + circ[:, 2]])
        boxes = np.vstack([seg_box, circ_box, [self.bounds_m]])
        extent = (boxes[:, 0].min(), boxes[:, 1].min(), boxes[:, 2].max(), boxes[:, 3].max())
        self._use_index = len(seg) >= index_min_segments
        self._seg_index = _BucketIndex(seg_box, extent, bucket_m)
        self._circ_index = _BucketIndex(circ_box, extent, bucket_m)
        self._all_seg = np.arange(len(seg))
        self._all_circ = np.arange(len(circ))
        # bucket window (i0, i1, j0, j1), or None for "everything" -> its _Window; bounded
        self._windows: dict[tuple[int, int, int, int] | None, _Window] = {}
        self._bucket_solids: dict[int, np.ndarray] = {}  # bucket id -> solids whose box meets it

    # ------------------------------------------------------------------------------------------
    @classmethod
    def from_scenario(cls, scenario: Scenario, bucket_m: float = BUCKET_M,
                      index_min_segments: int = INDEX_MIN_SEGMENTS) -> World:
        """Compile a (validated) scenario's static geometry; humans stay dynamic."""
        xmin, ymin, xmax, ymax = scenario.bounds_m
        parts = [np.array([[xmin, ymin, xmax, ymin], [xmax, ymin, xmax, ymax],
                           [xmax, ymax, xmin, ymax], [xmin, ymax, xmin, ymin]], float)]
        solids: list[_Solid] = []
        count = 4
        circles = []
        walls = [o for o in scenario.obstacles if isinstance(o, WallObstacle)]
        for trap in scenario.traps:
            walls.extend(trap_walls(trap))
        shapes = [np.asarray(o.points, float) for o in scenario.obstacles
                  if isinstance(o, PolygonObstacle)]
        shapes += [wall_corners(w) for w in walls]
        for pts in shapes:
            edges = polygon_edges(pts)
            parts.append(edges)
            solids.append(_Solid(count, count + len(edges)))
            count += len(edges)
        for o in scenario.obstacles:
            if isinstance(o, CircleObstacle):
                circles.append((o.x_m, o.y_m, o.radius_m))
        raster = scenario.raster
        if raster is not None:
            parts.append(raster_edges(raster.occupied, raster.resolution_m, raster.origin_xy))
        return cls(np.vstack(parts), np.array(circles, float).reshape(-1, 3), scenario.humans,
                   scenario.bounds_m, raster, solids, bucket_m, index_min_segments)

    # ------------------------------------------------------------------------------------------
    @property
    def segments(self) -> np.ndarray:
        """(M, 4) static segments [x0, y0, x1, y1] (a read-only view)."""
        v = self._seg.view()
        v.flags.writeable = False
        return v

    @property
    def circles(self) -> np.ndarray:
        """(C, 3) static circles [x, y, r] (a read-only view)."""
        v = self._circ.view()
        v.flags.writeable = False
        return v

    @property
    def humans(self) -> list[Human]:
        return self._humans

    @property
    def human_radii(self) -> np.ndarray:
        """(H,) human radii [m]."""
        return self._human_r.copy()

    def human_positions(self, time_s: float) -> np.ndarray:
        """(H, 2) human centres at time_s (cached for the last time asked)."""
        cached = self._hcache
        if cached is not None and cached[0] == time_s:
            return cached[1].copy()
        pos = np.array([h.position_at(time_s) for h in self._humans], float).reshape(-1, 2)
        self._hcache = (time_s, pos)
        return pos.copy()

    def _dynamic_circles(self, time_s: float) -> np.ndarray:
        if not self._humans:
            return np.zeros((0, 3))
        cached = self._hcache
        pos = cached[1] if cached is not None and cached[0] == time_s \
            else self.human_positions(time_s)
        return np.column_stack([pos, self._human_r])

    def _segment_candidates(self, box: tuple[float, float, float, float]) -> np.ndarray:
        if not self._use_index or self._seg_index.covers_all(*box):
            return self._all_seg
        return self._seg_index.query(*box)

    # ------------------------------------------------------------------------------------------
    def cast_rays(self, origins: np.ndarray, angles_rad: np.ndarray, max_range_m: float,
                  time_s: float = 0.0, include_humans: bool = True,
                  return_incidence: bool = False):
        """Distance along each ray to the first surface.

        origins: (N, 2) [m] (or (2,) for one shared origin); angles_rad: (N,) world angles.
        Returns distances (N,) [m], math.inf where nothing lies within max_range_m; with
        return_incidence=True also incidence (N,) [rad]: angle between the ray and the surface
        normal at the hit (0 = head-on, pi/2 = grazing; nan where no hit).
        """
        ang = np.asarray(angles_rad, float).reshape(-1)
        org = np.asarray(origins, float)
        if org.shape == (2,):
            org = org.reshape(1, 2)
        if org.ndim != 2 or org.shape[1] != 2 or org.shape[0] not in (1, len(ang)):
            raise ValueError(f"origins: must have shape (N, 2) matching angles (N={len(ang)}),"
                             f" got {org.shape}")
        if not (math.isfinite(max_range_m) and max_range_m > 0):
            raise ValueError(f"max_range_m: must be finite and > 0, got {max_range_m!r}")
        n = len(ang)
        if n == 0:
            return (np.zeros(0), np.zeros(0)) if return_incidence else np.zeros(0)
        if org.shape[0] > 1 and (org == org[0]).all():
            org = org[:1]  # one shared origin: per-segment terms become (1, K), not (N, K)
        ox, oy = org[:, 0:1], org[:, 1:2]
        if org.shape[0] == 1:
            x, y = float(org[0, 0]), float(org[0, 1])
            box = (x - max_range_m, y - max_range_m, x + max_range_m, y + max_range_m)
        else:
            box = (float(ox.min()) - max_range_m, float(oy.min()) - max_range_m,
                   float(ox.max()) + max_range_m, float(oy.max()) + max_range_m)
        best = np.full(n, np.inf)
        cos_inc = np.full(n, np.nan) if return_incidence else None
        rows = np.arange(n)
        with np.errstate(divide="ignore", invalid="ignore"):
            cand = self._segment_candidates(box)
            if len(cand) and org.shape[0] == 1:
                best, cos_inc = self._cast_shared_origin(
                    float(org[0, 0]), float(org[0, 1]), ang, cand, return_incidence)
            elif len(cand):
                dx, dy = np.cos(ang)[:, None], np.sin(ang)[:, None]
                ex, ey = self._ex[cand], self._ey[cand]
                wx, wy = self._x0[cand] - ox, self._y0[cand] - oy  # (1 or N, K)
                denom = dx * ey - dy * ex  # (N, K): cross(d, e)
                inv = 1.0 / denom
                t = (wx * ey - wy * ex) * inv
                s = (wx * dy - wy * dx) * inv
                t = np.where((s >= 0.0) & (s <= 1.0) & (t >= 0.0), t, np.inf)
                k = t.argmin(axis=1)
                best = t[rows, k]
                if return_incidence:
                    cos_inc = np.abs(denom[rows, k]) / self._len[cand[k]]
            circ = self._circ
            if len(circ) and self._use_index:
                circ = circ[self._circ_index.query(*box)]
            if include_humans and self._humans:
                circ = np.vstack([circ, self._dynamic_circles(time_s)])
            if len(circ):
                dx, dy = np.cos(ang)[:, None], np.sin(ang)[:, None]
                fx, fy = ox - circ[:, 0], oy - circ[:, 1]  # (1 or N, C)
                b = fx * dx + fy * dy  # (N, C)
                cc = fx * fx + fy * fy - circ[:, 2] ** 2
                root = np.sqrt(np.maximum(b * b - cc, 0.0))
                tc = -b - root
                hit = (b * b - cc >= 0.0) & (tc >= 0.0)
                tc = np.where(cc <= 0.0, 0.0, np.where(hit, tc, np.inf))  # inside -> 0
                kc = tc.argmin(axis=1)
                bc = tc[rows, kc]
                closer = bc < best
                if np.any(closer):
                    best = np.where(closer, bc, best)
                    if return_incidence:
                        r = circ[kc, 2]
                        cos_c = np.where(cc[rows % cc.shape[0], kc] <= 0.0, 1.0,
                                         root[rows, kc] / r)
                        cos_inc = np.where(closer, cos_c, cos_inc)
        best[best > max_range_m] = np.inf
        if not return_incidence:
            return best
        inc = np.arccos(np.clip(cos_inc, 0.0, 1.0))
        inc[~np.isfinite(best)] = np.nan
        return best, inc

    def _cast_shared_origin(self, ox: float, oy: float, ang: np.ndarray, cand: np.ndarray,
                            want_incidence: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """All rays from one point: pair each segment only with the rays inside the arc it
        subtends (exact culling), so the work is ~ (pairs) instead of (rays x segments).
        ang: (N,), cand: (K,) segment ids (repeats allowed). Returns best (N,) and
        cos(incidence) (N,) or None."""
        n = len(ang)
        two_pi = 2.0 * math.pi
        wx, wy = self._x0[cand] - ox, self._y0[cand] - oy  # origin -> p0, (K,)
        ex, ey = self._ex[cand], self._ey[cand]
        cross_we = wx * ey - wy * ex  # t numerator, and the sign of the swept arc
        sweep = np.arctan2(cross_we, wx * (wx + ex) + wy * (wy + ey))  # angle p0 -> p1
        lo = (np.arctan2(wy, wx) + np.minimum(sweep, 0.0)) % two_pi - 1e-9
        order = np.argsort(ang % two_pi)
        sorted_a = ang[order] % two_pi
        ext = np.concatenate([sorted_a, sorted_a + two_pi, [np.inf]])
        i0 = np.searchsorted(ext, lo, side="left")
        i1 = np.minimum(np.searchsorted(ext, lo + np.abs(sweep) + 2e-9, side="right"), i0 + n)
        counts = i1 - i0
        total = int(counts.sum())
        best = np.full(n, np.inf)
        cos_inc = np.full(n, np.nan) if want_incidence else None
        if total == 0:
            return best, cos_inc
        seg_k = np.repeat(np.arange(len(cand)), counts)
        ray = order[(np.arange(total) + np.repeat(i0 - (np.cumsum(counts) - counts), counts)) % n]
        dx, dy = np.cos(ang[ray]), np.sin(ang[ray])
        pex, pey = ex[seg_k], ey[seg_k]
        denom = dx * pey - dy * pex
        t = cross_we[seg_k] / denom
        s = (wx[seg_k] * dy - wy[seg_k] * dx) / denom
        t[(s < 0.0) | (s > 1.0) | (t < 0.0)] = np.inf
        np.minimum.at(best, ray, t)
        if want_incidence:
            won = np.isfinite(t) & (t == best[ray])
            cos_inc[ray[won]] = np.abs(denom[won]) / self._len[cand[seg_k[won]]]
        return best, cos_inc

    # ------------------------------------------------------------------------------------------
    def _segment_distance(self, px: float, py: float, cand: np.ndarray) -> float:
        if len(cand) == 0:
            return math.inf
        wx, wy = px - self._x0[cand], py - self._y0[cand]
        ex, ey = self._ex[cand], self._ey[cand]
        u = np.clip((wx * ex + wy * ey) / self._len2[cand], 0.0, 1.0)
        return float(np.hypot(wx - u * ex, wy - u * ey).min())

    def _nearest_segment_m(self, px: float, py: float) -> float:
        """Exact distance to the nearest segment, growing the searched square until it holds."""
        if not self._use_index or len(self._seg) == 0:
            return self._segment_distance(px, py, self._all_seg)
        half = self._seg_index.bucket_m
        while True:
            box = (px - half, py - half, px + half, py + half)
            if self._seg_index.covers_all(*box):
                return self._segment_distance(px, py, self._all_seg)
            d = self._segment_distance(px, py, self._seg_index.query(*box))
            if d <= half:  # anything nearer than `half` touches a bucket of this square
                return d
            half *= 2.0

    def inside_static(self, px: float, py: float) -> bool:
        """Is the point inside a solid (polygon, wall, occupied raster cell) or off the floor?"""
        xmin, ymin, xmax, ymax = self.bounds_m
        if not (xmin <= px <= xmax and ymin <= py <= ymax):
            return True
        if self.raster is not None and bool(self.raster.occupied_at(px, py)):
            return True
        if len(self._solids) == 0:
            return False
        sb = self._solid_box
        near = np.nonzero((sb[:, 0] <= px) & (px <= sb[:, 2])
                          & (sb[:, 1] <= py) & (py <= sb[:, 3]))[0]
        for i in near:  # even-odd rule with a ray toward +x
            s = self._solids[i]
            seg = self._seg[s.start:s.stop]
            y0, y1 = seg[:, 1], seg[:, 3]
            straddle = (y0 > py) != (y1 > py)
            with np.errstate(divide="ignore", invalid="ignore"):
                xc = seg[:, 0] + (py - y0) * (seg[:, 2] - seg[:, 0]) / (y1 - y0)
            if np.count_nonzero(straddle & (xc > px)) % 2 == 1:
                return True
        return False

    def clearance(self, xy, time_s: float = 0.0) -> tuple[float, float]:
        """(static_m, human_m): distance from the point (2,) to the nearest static surface and to
        the nearest human's surface; inf if none; <= 0 inside (negative depth of penetration)."""
        px, py = (float(v) for v in np.asarray(xy, float).reshape(2))
        if not (math.isfinite(px) and math.isfinite(py)):
            raise ValueError(f"xy: must be finite, got {xy!r}")
        d_seg = self._nearest_segment_m(px, py)
        static = -d_seg if self.inside_static(px, py) else d_seg
        if len(self._circ):
            c = self._circ
            static = min(static, float((np.hypot(c[:, 0] - px, c[:, 1] - py) - c[:, 2]).min()))
        human = math.inf
        if self._humans:
            h = self._dynamic_circles(time_s)
            human = float((np.hypot(h[:, 0] - px, h[:, 1] - py) - h[:, 2]).min())
        return static, human

    def circle_collides(self, xy, radius_m: float, time_s: float = 0.0) -> bool:
        """Does a disc of radius_m at xy overlap a static surface or a human?"""
        static, human = self.clearance(xy, time_s)
        return static < radius_m or human < radius_m
