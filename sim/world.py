"""Compiled world geometry: one segment array + one circle array, a bucket index, ray casting,
clearance and collision, plus the (dynamic) humans.

Everything static is compiled once by `World.from_scenario`: polygons -> their edges, walls and
trap prefabs -> rectangle edges, the floor bounds -> four boundary walls, the raster -> the
boundary edges between occupied and free cells merged into maximal straight runs. So a sensor
ray meets a ROS-map wall exactly as it meets a drawn one. Humans stay circles that move with time.

One index for every static kind: segments (polygon, wall, trap, floor and raster edges) and
circles are registered in buckets of the same grid (solids too, for the inside test), and a
world is indexed once it holds INDEX_MIN_SEGMENTS static items of any kind, so a floor of
circles costs what a floor of walls does. The humans are the one dynamic part, tested after
the static candidates: a fan cast (`cast_fan` and the range fan's `fan_readings_m`) rules out
per sensor, exactly, the discs none of its rays reaches within range (most of a crowd);
`cast_rays` and the clearance test each of them.

Speed (the simulator's hot path): a query's box selects a window of buckets; each window's
deduplicated candidates and their per-segment terms are built once and cached (`_Window`), so a
control step casts all its rays (`cast_rays`, or `cast_fan` for the robot's body-fixed sensors
placed by one 6 x 6 matrix) with one compiled kernel (`_cast_kernel`, in sim/world_kernels.py
with the other compiled loops), and a clearance query reuses the same cache. A result depends
only on the query, never on the cache.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.crowd import WalkTable
from sim.scenario import (
    CircleObstacle,
    Human,
    HumanWalk,
    PolygonObstacle,
    RasterLayer,
    Scenario,
    WallObstacle,
)
from sim.sensor_kernels import scan_sweep
from sim.traps import trap_walls
from sim.world_kernels import (
    _cast_fan_kernel,
    _cast_kernel,
    _clearance_packed_kernel,
    _fan_nearest_kernel,
    _fan_readings_into,
    _fan_readings_pir_kernel,
    _fan_readings_pir_shared_kernel,
    _inside_solids_kernel,
    _pir_flags_kernel,
    _pir_mask_kernel,
    _sensor_boxes,
)

BUCKET_M = 1.0  # spatial-index bucket side: about one sensor range step
INDEX_MIN_SEGMENTS = 64  # below this many static items (segments + circles) gathering from
# buckets costs more than it saves
MAX_CACHED_WINDOWS = 4096  # candidate windows kept per world, then the cache starts over ...
MAX_CACHED_FLOATS = 2_000_000  # ... or once their arrays hold this many floats (16 MB)
# World.pir_flags reads the detectors as the bits of one int (`_pir_mask_kernel`) for up to
# this many detectors (a table of 2**D flag tuples), as an array beyond
PIR_MASK_MAX_DETECTORS = 8
# The kernels' 'no humans'. Empty, so there is nothing to write; left writeable like the human
# discs, so the kernels see one array type and compile once (a read-only array is another type).
_NO_DISCS = np.zeros((0, 3))


def pir_flag_tuples(n_detectors: int) -> list[tuple[bool, ...]]:
    """The flags (D,) of each mask 0 .. 2**D - 1 of `_pir_mask_kernel` (flag d = bit d)."""
    return [tuple(bool((mask >> d) & 1) for d in range(n_detectors))
            for mask in range(1 << n_detectors)]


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


def wall_corners_many(walls: Sequence[WallObstacle]) -> np.ndarray:
    """(W, 4, 2) corners of every wall, as wall_corners computes them one by one (the same
    arithmetic elementwise, so the same bits), in one pass for worlds of many walls."""
    ends = np.array([(w.x0_m, w.y0_m, w.x1_m, w.y1_m, w.thickness_m) for w in walls], float)
    p0, p1, half = ends[:, 0:2], ends[:, 2:4], ends[:, 4] / 2.0
    d = p1 - p0
    n = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None] * half[:, None]
    return np.stack([p0 - n, p1 - n, p1 + n, p0 + n], axis=1)


def polygons_edges(shapes: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """polygon_edges of every (P_i, 2) shape, stacked: ((sum P_i, 4) edges, (S+1,) offsets:
    shape i's edges are rows offsets[i]:offsets[i+1])."""
    counts = np.array([len(p) for p in shapes], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    if not len(shapes):
        return np.zeros((0, 4)), offsets
    pts = np.concatenate([np.asarray(p, float).reshape(-1, 2) for p in shapes])
    following = np.arange(1, len(pts) + 1)
    following[offsets[1:] - 1] = offsets[:-1]  # each shape's last vertex closes on its first
    return np.hstack([pts, pts[following]]), offsets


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

    def window(self, xlo: float, ylo: float, xhi: float, yhi: float
               ) -> tuple[int, int, int, int]:
        """(i0, i1, j0, j1): the bucket columns and rows the box touches (i0 > i1 or j0 > j1
        when it misses the grid)."""
        b, x0, y0 = self.bucket_m, self.x0, self.y0
        i0, i1 = int((xlo - x0) // b), int((xhi - x0) // b)
        j0, j1 = int((ylo - y0) // b), int((yhi - y0) // b)
        i_max, j_max = self.nx - 1, self.ny - 1
        # clamped to the grid (conditionals: the values of max(0, i0), min(i_max, i1), ...)
        return (i0 if i0 > 0 else 0, i1 if i1 < i_max else i_max,
                j0 if j0 > 0 else 0, j1 if j1 < j_max else j_max)

    def window_items(self, key: tuple[int, int, int, int]) -> np.ndarray:
        """Ids registered in the buckets of a `window` key (repeats possible)."""
        i0, i1, j0, j1 = key
        if i0 > i1 or j0 > j1:
            return self.items[:0]
        starts, items, nx = self.starts, self.items, self.nx
        parts = [items[starts[j * nx + i0]:starts[j * nx + i1 + 1]] for j in range(j0, j1 + 1)]
        return np.concatenate(parts) if len(parts) > 1 else parts[0]

    def window_centre(self, key: tuple[int, int, int, int]) -> tuple[float, float]:
        i0, i1, j0, j1 = key
        b = self.bucket_m
        return self.x0 + 0.5 * (i0 + i1 + 1) * b, self.y0 + 0.5 * (j0 + j1 + 1) * b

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

    def point_items(self, px: float, py: float) -> np.ndarray:
        """`query(px, py, px, py)`: the ids registered in the one bucket holding the point
        (none off the grid), as a slice without the general query's list of parts."""
        b = self.bucket_m
        i, j = int((px - self.x0) // b), int((py - self.y0) // b)
        if not (0 <= i < self.nx and 0 <= j < self.ny):
            return self.items[:0]
        k = j * self.nx + i
        return self.items[self.starts[k]:self.starts[k + 1]]

    def covers_all(self, xlo: float, ylo: float, xhi: float, yhi: float) -> bool:
        return (xlo <= self.x0 and ylo <= self.y0 and xhi >= self.x0 + self.nx * self.bucket_m
                and yhi >= self.y0 + self.ny * self.bucket_m)


@dataclass(frozen=True)
class _Solid:
    """A closed vector solid (polygon or wall rectangle): its slice of the segment array."""

    start: int
    stop: int


def _solid_boxes(seg: np.ndarray, solids: list[_Solid]) -> np.ndarray:
    """(S, 4) bounding boxes [xmin, ymin, xmax, ymax] of each solid's segments; solids that
    follow each other in the segment array (as from_scenario lays them) in one reduceat."""
    if not solids:
        return np.zeros((0, 4))
    starts = np.array([sl.start for sl in solids], dtype=np.int64)
    stops = np.array([sl.stop for sl in solids], dtype=np.int64)
    if np.all(stops > starts) and np.all(starts[1:] == stops[:-1]):
        part = seg[starts[0]:stops[-1]]
        at = starts - starts[0]
        xs, ys = part[:, 0::2], part[:, 1::2]
        return np.column_stack([np.minimum.reduceat(xs.min(axis=1), at),
                                np.minimum.reduceat(ys.min(axis=1), at),
                                np.maximum.reduceat(xs.max(axis=1), at),
                                np.maximum.reduceat(ys.max(axis=1), at)])
    return np.array([[seg[s.start:s.stop, 0::2].min(), seg[s.start:s.stop, 1::2].min(),
                      seg[s.start:s.stop, 0::2].max(), seg[s.start:s.stop, 1::2].max()]
                     for s in solids], float).reshape(-1, 4)


class _Window:
    """The deduplicated candidates of one bucket window and their per-segment terms, built once:
    a robot stays inside one window for many control steps, so a step only looks it up.

    Ray casting (`_cast_kernel`) is one (4K, 6) matrix-vector product per ray. With origin o and
    unit direction d taken relative to the window's reference point (so no term grows with the
    world coordinates), w = p0 - o and q = cross(d, o), `ray_mat` (4K, 6) times a ray column
    R = [1, ox, oy, dx, dy, q] (6,) gives the blocks [cross(w, e); cross(w, d);
    cross(d, e) - cross(w, d); cross(d, e)] (4, K), so ONE division by the last block yields the
    ray parameter t, the segment parameter s and 1 - s of every (segment, ray) pair: a hit is
    min(t, s, 1 - s) >= 0.
    """

    __slots__ = ("seg_ids", "ref_x", "ref_y", "ray_mat", "seg_len", "circles", "seg_rel",
                 "all_segments", "all_count")

    def __init__(self, world: World, seg_ids: np.ndarray, circ_ids: np.ndarray | None,
                 ref_xy: tuple[float, float]):
        ids = np.unique(seg_ids)
        k = len(ids)
        self.seg_ids = ids
        self.ref_x, self.ref_y = ref_xy
        x0, y0, ex, ey, self.seg_len, _len2 = world._seg_rows[:, ids]
        rx, ry = x0 - self.ref_x, y0 - self.ref_y
        m = np.zeros((4, k, 6))  # block, segment, ray feature [1, ox, oy, dx, dy, cross(d, o)]
        m[0, :, 0] = rx * ey - ry * ex  # cross(w, e) = cross(p0, e) - ox ey + oy ex
        m[0, :, 1] = -ey
        m[0, :, 2] = ex
        m[1, :, 3] = -ry  # cross(w, d) = cross(p0, d) + cross(d, o)
        m[1, :, 4] = rx
        m[1, :, 5] = 1.0
        m[3, :, 3] = ey  # cross(d, e)
        m[3, :, 4] = -ex
        m[2, :, 3:] = m[3, :, 3:] - m[1, :, 3:]  # cross(d, e) - cross(w, d)
        self.ray_mat = m.reshape(4 * k, 6)
        self.seg_rel = np.ascontiguousarray(np.column_stack([rx, ry, ex, ey]))  # (K, 4)
        # the kernel's candidates "every segment" (one group: `_cast_kernel`)
        self.all_segments, self.all_count = np.arange(k).reshape(1, k), np.array([k])
        circ = world._circ
        if circ_ids is not None and len(circ):
            circ = circ[np.unique(circ_ids)]
        self.circles = circ - (self.ref_x, self.ref_y, 0.0)  # (C, 3), centres relative to ref


class RayFan:
    """Rays fixed to a moving body, prepared once for `World.cast_fan`.

    mount_xy_m: (N, 2) ray origins in the body frame [m]; angles_rad: (N,) ray directions in the
    body frame. Stored as the body columns [1, mx, my, ux, uy, cross(u, m)] (6, N) that one
    (6, 6) placement matrix per pose turns into world rays (cross(u, m) is rotation invariant).
    sensor_of_ray: (N,) optional sensor index 0..S-1 of each ray, for `World.fan_nearest_m`
    (the nearest echo per sensor); default one sensor per ray.
    """

    def __init__(self, mount_xy_m: np.ndarray, angles_rad: np.ndarray,
                 sensor_of_ray: np.ndarray | None = None):
        mount = np.asarray(mount_xy_m, float)
        ang = np.asarray(angles_rad, float).reshape(-1)
        if mount.shape != (len(ang), 2):
            raise ValueError(f"mount_xy_m: must have shape (N, 2) matching angles "
                             f"(N={len(ang)}), got {mount.shape}")
        if not (np.all(np.isfinite(mount)) and np.all(np.isfinite(ang))):
            raise ValueError("mount_xy_m/angles_rad: must be finite")
        sensor = (np.arange(len(ang)) if sensor_of_ray is None
                  else np.asarray(sensor_of_ray).reshape(-1))
        if sensor.shape != ang.shape or (len(sensor) and (
                not np.issubdtype(sensor.dtype, np.integer) or sensor.min() < 0)):
            raise ValueError(f"sensor_of_ray: must be (N={len(ang)},) integers >= 0")
        self.sensor_of_ray = sensor.astype(np.int64)
        self.n_sensors = int(sensor.max()) + 1 if len(sensor) else 0
        # each sensor's mean ray direction (cos, sin) (S, 2), body frame: the frame of the box
        # that bounds its rays (`_fan_segments`); any direction would be exact, this is tight
        sx = np.bincount(sensor, weights=np.cos(ang), minlength=self.n_sensors)
        sy = np.bincount(sensor, weights=np.sin(ang), minlength=self.n_sensors)
        axis = np.arctan2(sy, sx)
        self.sensor_axis = np.ascontiguousarray(np.column_stack([np.cos(axis), np.sin(axis)]))
        self._boxes: dict[float, np.ndarray] = {}  # max_range_m -> `_sensor_boxes`
        ux, uy = np.cos(ang), np.sin(ang)
        mx, my = mount[:, 0], mount[:, 1]
        self.body = np.array([np.ones(len(ang)), mx, my, ux, uy, ux * my - uy * mx])
        self.reach_m = float(np.hypot(mx, my).max()) if len(ang) else 0.0

    def __len__(self) -> int:
        return self.body.shape[1]

    def sensor_box(self, max_range_m: float) -> np.ndarray:
        """(S, 4) per-sensor bounding boxes of the rays out to max_range_m (`_sensor_boxes`),
        computed once per range."""
        box = self._boxes.get(max_range_m)
        if box is None:
            box = _sensor_boxes(self.body, self.sensor_of_ray, self.sensor_axis,
                                float(max_range_m))
            self._boxes[max_range_m] = box
        return box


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
        self._walks = [HumanWalk(h) for h in self._humans]
        self._walk_table = WalkTable(self._walks)  # all walks at once, compiled
        self._walk_speed = np.array([0.0 if w.still else float(w.speed) for w in self._walks],
                                    float)
        # the blind walks' bodies [x, y, r] (H, 3) at the last time asked (a crowd keeps its
        # own: Crowd.discs_at)
        self._ccache: tuple[float, np.ndarray] | None = None  # (time, discs (H, 3))
        self._radius_column = np.zeros((len(self._humans), 3))  # [0, 0, r]: copied per time
        self._radius_column[:, 2] = self._human_r
        self._crowd = None  # a sim.crowd.Crowd: where the humans are (None: their walks)
        # Per-segment arrays, computed once.
        self._x0, self._y0 = seg[:, 0].copy(), seg[:, 1].copy()
        self._ex, self._ey = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
        self._len = np.hypot(self._ex, self._ey)
        self._len2 = np.maximum(self._len ** 2, 1e-300)
        self._seg_rows = np.array([self._x0, self._y0, self._ex, self._ey, self._len,
                                   self._len2]).reshape(6, -1)  # one gather per window
        solids = solids or []
        self._solids = solids
        self._solid_box = _solid_boxes(seg, solids)
        seg_box = np.column_stack([np.minimum(seg[:, 0], seg[:, 2]),
                                   np.minimum(seg[:, 1], seg[:, 3]),
                                   np.maximum(seg[:, 0], seg[:, 2]),
                                   np.maximum(seg[:, 1], seg[:, 3])])
        circ_box = np.column_stack([circ[:, 0] - circ[:, 2], circ[:, 1] - circ[:, 2],
                                    circ[:, 0] + circ[:, 2], circ[:, 1] + circ[:, 2]])
        boxes = np.vstack([seg_box, circ_box, [self.bounds_m]])
        extent = (boxes[:, 0].min(), boxes[:, 1].min(), boxes[:, 2].max(), boxes[:, 3].max())
        # one index for every static kind: segments (polygon, wall, trap, raster and floor
        # edges) and circles share the grid, so a world of circles is indexed like one of walls
        self._use_index = len(seg) + len(circ) >= index_min_segments
        self._seg_index = _BucketIndex(seg_box, extent, bucket_m)
        self._solid_index = _BucketIndex(self._solid_box, extent, bucket_m)
        self._solid_start = np.array([sl.start for sl in solids], dtype=np.int64)
        self._solid_stop = np.array([sl.stop for sl in solids], dtype=np.int64)
        self._circ_index = _BucketIndex(circ_box, extent, bucket_m)
        # World.clearance's index arrays in one (`_clearance_packed_kernel`: index_ints, their
        # offsets index_at) and the grid [x0, y0, bucket_m, nx, ny]
        parts = [self._seg_index.starts, self._seg_index.items, self._solid_start,
                 self._solid_stop, self._solid_index.starts, self._solid_index.items,
                 self._circ_index.starts, self._circ_index.items]
        self._index_ints = np.ascontiguousarray(np.concatenate(parts).astype(np.int64))
        self._index_at = np.concatenate([[0], np.cumsum([len(p) for p in parts])]).astype(
            np.int64)
        self._index_grid = np.array([self._seg_index.x0, self._seg_index.y0,
                                     self._seg_index.bucket_m, self._seg_index.nx,
                                     self._seg_index.ny], float)
        self._all_seg = np.arange(len(seg))
        self._all_circ = np.arange(len(circ))
        # bucket window (i0, i1, j0, j1), or None for "everything" -> its _Window; bounded
        self._windows: dict[tuple[int, int, int, int] | None, _Window] = {}
        self._cached_floats = 0  # floats held by the cached windows (24 + 11 per segment)
        self._bucket_solids: dict[int, np.ndarray] = {}  # bucket id -> solids whose box meets it
        self._pir_tuples: dict[int, list[tuple[bool, ...]]] = {}  # D -> pir_flag_tuples(D)

    # ------------------------------------------------------------------------------------------
    @classmethod
    def from_scenario(cls, scenario: Scenario, bucket_m: float = BUCKET_M,
                      index_min_segments: int = INDEX_MIN_SEGMENTS) -> World:
        """Compile a (validated) scenario's static geometry; humans stay dynamic."""
        xmin, ymin, xmax, ymax = scenario.bounds_m
        parts = [np.array([[xmin, ymin, xmax, ymin], [xmax, ymin, xmax, ymax],
                           [xmax, ymax, xmin, ymax], [xmin, ymax, xmin, ymin]], float)]
        walls = [o for o in scenario.obstacles if isinstance(o, WallObstacle)]
        for trap in scenario.traps:
            walls.extend(trap_walls(trap))
        shapes = [np.asarray(o.points, float) for o in scenario.obstacles
                  if isinstance(o, PolygonObstacle)]
        if walls:
            shapes.extend(wall_corners_many(walls))
        edges, bounds = polygons_edges(shapes)
        parts.append(edges)
        solids = [_Solid(4 + int(a), 4 + int(b)) for a, b in zip(bounds[:-1], bounds[1:],
                                                                  strict=True)]
        circles = [(o.x_m, o.y_m, o.radius_m) for o in scenario.obstacles
                   if isinstance(o, CircleObstacle)]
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

    def attach_crowd(self, crowd) -> None:
        """From now on the humans' positions at time t come from this crowd state (a
        sim.crowd.Crowd, which its owner advances; None: back to the blind walks)."""
        self._crowd = crowd
        self.humans_moved()

    def humans_moved(self) -> None:
        """The attached crowd was advanced: forget the cached human positions."""
        self._ccache = None

    def human_positions(self, time_s: float) -> np.ndarray:
        """(H, 2) human centres at time_s, a new array (the caller's to keep): a crowd's
        `positions_at`, else one copy of the bodies `_dynamic_circles` keeps for the last
        time asked."""
        if not self._humans:
            return np.zeros((0, 2))
        if self._crowd is not None:  # its centres, contiguous at the step's end
            return self._crowd.positions_at(time_s)
        return self._dynamic_circles(time_s)[:, :2].copy()

    def human_speeds_m_s(self, time_s: float) -> np.ndarray:
        """(H,) each human's speed over the ground [m/s] at time_s: a blind walker's walking
        speed (0 standing), a social human's speed in the crowd's current period."""
        if self._crowd is not None:
            return self._crowd.speeds_m_s()
        return self._walk_speed.copy()

    def _dynamic_circles(self, time_s: float) -> np.ndarray:
        """(H, 3) human discs [x, y, r] at time_s; cached per time, callers only read it: the
        crowd's bodies (`Crowd.discs_at`), or the blind walks' (one compiled call)."""
        if not self._humans:
            return _NO_DISCS
        if self._crowd is not None:
            return self._crowd.discs_at(time_s)
        cached = self._ccache
        if cached is not None and cached[0] == time_s:
            return cached[1]
        discs = self._radius_column.copy()
        table = self._walk_table
        table.positions_into(time_s, table.all_ids, discs)  # the centres into columns 0, 1
        self._ccache = (time_s, discs)
        return discs

    def _window(self, xlo: float, ylo: float, xhi: float, yhi: float) -> _Window:
        """The cached candidate window of the buckets the box touches (all geometry without an
        index; a box covering the whole grid gets every item through its buckets)."""
        key = self._window_key(xlo, ylo, xhi, yhi)
        win = self._windows.get(key)
        if win is None:
            win = self._build_window(key)
        return win

    def _window_key(self, xlo: float, ylo: float, xhi: float, yhi: float
                    ) -> tuple[int, int, int, int] | None:
        """The `_windows` key of the box: the clamped bucket columns and rows it touches
        (`_BucketIndex.window`), None without an index."""
        if not self._use_index:
            return None
        return self._seg_index.window(xlo, ylo, xhi, yhi)

    def _build_window(self, key: tuple[int, int, int, int] | None) -> _Window:
        """Build and cache the `_Window` of a bucket window key (None: everything)."""
        index = self._seg_index
        if (len(self._windows) >= MAX_CACHED_WINDOWS
                or self._cached_floats > MAX_CACHED_FLOATS):
            self._windows.clear()
            self._cached_floats = 0
        if key is None:
            ref = (0.5 * (self.bounds_m[0] + self.bounds_m[2]),
                   0.5 * (self.bounds_m[1] + self.bounds_m[3]))
            win = _Window(self, self._all_seg, None, ref)
        else:
            circ_ids = self._circ_index.window_items(key) if len(self._circ) else None
            win = _Window(self, index.window_items(key), circ_ids, index.window_centre(key))
        self._windows[key] = win
        self._cached_floats += 35 * len(win.seg_ids) + win.circles.size
        return win

    # ------------------------------------------------------------------------------------------
    def cast_rays(self, origins: np.ndarray, angles_rad: np.ndarray, max_range_m: float,
                  time_s: float = 0.0, include_humans: bool = True,
                  return_incidence: bool = False):
        """Distance along each ray to the first surface.

        origins: (N, 2) [m] (or (2,) for one shared origin); angles_rad: (N,) world angles.
        Returns distances (N,) [m], math.inf where nothing lies within max_range_m; with
        return_incidence=True also incidence (N,) [rad]: angle between the ray and the surface
        normal at the hit (0 = head-on, pi/2 = grazing; nan where no hit).
        All rays are tested against the candidates of ONE bucket window (the box of the origins
        grown by max_range_m) by `_cast_kernel` (see `_Window`).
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
        # ray columns [1, ox, oy, dx, dy, cross(d, o)] (6, N), origins still absolute here
        ray = np.empty((6, n))
        ray[0] = 1.0
        np.cos(ang, out=ray[3])
        np.sin(ang, out=ray[4])
        if org.shape[0] == 1:
            xlo, ylo = xhi, yhi = org[0].tolist()
            ray[1], ray[2] = xlo, ylo
        else:
            ray[1:3] = org.T
            if n <= 16:  # a few rays (the PIR's lines of sight): plain floats are cheaper
                xs, ys = ray[1].tolist(), ray[2].tolist()
                xlo, ylo, xhi, yhi = min(xs), min(ys), max(xs), max(ys)
            else:
                xlo, ylo = ray[1:3].min(axis=1).tolist()
                xhi, yhi = ray[1:3].max(axis=1).tolist()
        win = self._window(xlo - max_range_m, ylo - max_range_m,
                           xhi + max_range_m, yhi + max_range_m)
        ray[1] -= win.ref_x
        ray[2] -= win.ref_y
        ray[5] = ray[2] * ray[3] - ray[1] * ray[4]
        return self._cast(win, ray, max_range_m, time_s, include_humans, return_incidence)

    def pir_flags(self, axes_rad: np.ndarray, x_m: float, y_m: float, heading_rad: float,
                  offset_m: float, max_range_m: float, half_fov_rad: float,
                  motion_threshold_m_s: float, time_s: float) -> tuple[bool, ...]:
        """The PIR detectors (sim.sensors.PirSensors) in one compiled call: per detector at
        offset_m from the centre along its axis (heading_rad + axes_rad, (D,)), does a human
        moving at least motion_threshold_m_s lie within max_range_m and +-half_fov_rad of
        the axis, its line of sight reaching the body past every static surface? Unchecked
        (the crowd's hot path)."""
        win = self._disc_window(x_m, y_m, offset_m + max_range_m)  # every line of sight
        crowd = self._crowd
        if crowd is None:
            speeds, discs = self._walk_speed, self._dynamic_circles(time_s)
        else:  # _dynamic_circles inline
            speeds, discs = crowd._speed, crowd.discs_at(time_s)
        n_det = len(axes_rad)
        if n_det > PIR_MASK_MAX_DETECTORS:
            return tuple(_pir_flags_kernel(
                win.ray_mat, win.seg_len, win.circles, win.ref_x, win.ref_y, axes_rad, x_m,
                y_m, heading_rad, offset_m, max_range_m, half_fov_rad, discs, speeds,
                motion_threshold_m_s).tolist())
        # the detectors' bits (an int: no array to box), read as the flags' tuple
        mask = _pir_mask_kernel(win.ray_mat, win.seg_len, win.circles, win.ref_x, win.ref_y,
                                axes_rad, x_m, y_m, heading_rad, offset_m, max_range_m,
                                half_fov_rad, discs, speeds, motion_threshold_m_s)
        tuples = self._pir_tuples.get(n_det)
        if tuples is None:
            tuples = self._pir_tuples[n_det] = pir_flag_tuples(n_det)
        return tuples[mask]

    def cast_fan(self, fan: RayFan, x_m: float, y_m: float, heading_rad: float,
                 max_range_m: float, time_s: float = 0.0, include_humans: bool = True,
                 return_incidence: bool = False):
        """`cast_rays` of a body-fixed fan placed at the pose (x_m, y_m, heading_rad): the
        same distances (N,) [m] (and incidences (N,) [rad]) as casting its world rays one by
        one, without building them: candidates come from the buckets of the sensing disc
        (centre, fan.reach_m + max_range_m) and the rays from one (6, 6) placement matrix."""
        x, y, h = float(x_m), float(y_m), float(heading_rad)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(h)):
            raise ValueError(f"pose: must be finite, got ({x_m!r}, {y_m!r}, {heading_rad!r})")
        if not (math.isfinite(max_range_m) and max_range_m > 0):
            raise ValueError(f"max_range_m: must be finite and > 0, got {max_range_m!r}")
        if len(fan) == 0:
            return (np.zeros(0), np.zeros(0)) if return_incidence else np.zeros(0)
        win = self.fan_window(fan, x, y, max_range_m)
        discs = self._dynamic_circles(time_s) if include_humans else _NO_DISCS
        best, cos_inc = _cast_fan_kernel(win.ray_mat, win.seg_len, win.seg_rel, win.circles,
                                         discs, win.ref_x, win.ref_y, fan.body,
                                         fan.sensor_of_ray, fan.sensor_axis,
                                         fan.sensor_box(max_range_m), x, y, math.cos(h),
                                         math.sin(h), max_range_m, return_incidence)
        return self._incidence(best, cos_inc) if return_incidence else best

    def fan_nearest_m(self, fan: RayFan, x_m: float, y_m: float, heading_rad: float,
                      max_range_m: float, time_s: float = 0.0) -> np.ndarray:
        """(fan.n_sensors,) nearest echo [m] of each sensor of the fan at the pose, humans
        included (inf: none within max_range_m): the minimum of `cast_fan` over each sensor's
        rays, in one compiled call. Unchecked: the simulator's hot path (finite pose, range > 0).
        """
        win = self.fan_window(fan, x_m, y_m, max_range_m)
        return _fan_nearest_kernel(win.ray_mat, win.seg_len, win.seg_rel, win.circles,
                                   self._dynamic_circles(time_s), win.ref_x, win.ref_y,
                                   fan.body, fan.sensor_of_ray, fan.sensor_axis,
                                   fan.sensor_box(max_range_m), x_m, y_m,
                                   math.cos(heading_rad), math.sin(heading_rad), max_range_m)

    def fan_readings_m(self, fan: RayFan, x_m: float, y_m: float, heading_rad: float,
                       max_range_m: float, time_s: float, noise: np.ndarray,
                       model: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """`range_readings(fan_nearest_m(...), noise, model)` in one compiled call (the range
        sensors' hot path). Unchecked, like fan_nearest_m; noise (S,), model (S, 4); out: an
        (S,) float64 array to write the readings into and return (default: a new one)."""
        win = self._disc_window(x_m, y_m, fan.reach_m + max_range_m)  # fan_window's
        box = fan._boxes.get(max_range_m)
        if box is None:
            box = fan.sensor_box(max_range_m)
        # every human: the kernel rules out per sensor those none of its rays reaches
        discs = self._dynamic_circles(time_s) if self._humans else _NO_DISCS
        if out is None:
            out = np.empty(fan.n_sensors)
        _fan_readings_into(win.ray_mat, win.seg_len, win.seg_rel, win.circles, discs,
                           win.ref_x, win.ref_y, fan.body, fan.sensor_of_ray, fan.sensor_axis,
                           box, x_m, y_m, math.cos(heading_rad), math.sin(heading_rad),
                           max_range_m, noise, model, out)
        return out

    def fan_readings_pir(self, fan: RayFan, x_m: float, y_m: float, heading_rad: float,
                         max_range_m: float, time_s: float, noise: np.ndarray,
                         model: np.ndarray, out: np.ndarray, axes_rad: np.ndarray,
                         offset_m: float, pir_max_range_m: float, half_fov_rad: float,
                         motion_threshold_m_s: float) -> tuple[bool, ...]:
        """`fan_readings_m(...)` into out and `pir_flags(...)` at the same pose and time, in
        one compiled call (`_fan_readings_pir_kernel`): the same readings and flags; returns
        the flags. For a world with humans and at most PIR_MASK_MAX_DETECTORS detectors;
        unchecked (the robot's sensing, every control cycle of a crowd)."""
        box = fan._boxes.get(max_range_m)
        if box is None:
            box = fan.sensor_box(max_range_m)
        reach = fan.reach_m + max_range_m
        pir_reach = offset_m + pir_max_range_m
        win = self._disc_window(x_m, y_m, reach)
        crowd = self._crowd
        if crowd is None:
            speeds, discs = self._walk_speed, self._dynamic_circles(time_s)
        else:  # _dynamic_circles inline
            speeds, discs = crowd._speed, crowd.discs_at(time_s)
        if pir_reach == reach:
            # the same reach (the paper suite: sensors and detectors on the body edge, 3 m):
            # the same window, passed once
            mask = _fan_readings_pir_shared_kernel(
                win.ray_mat, win.seg_len, win.seg_rel, win.circles, discs, win.ref_x,
                win.ref_y, fan.body, fan.sensor_of_ray, fan.sensor_axis, box, x_m, y_m,
                math.cos(heading_rad), math.sin(heading_rad), max_range_m, noise, model, out,
                axes_rad, heading_rad, offset_m, pir_max_range_m, half_fov_rad, speeds,
                motion_threshold_m_s)
        else:
            pir_win = self._disc_window(x_m, y_m, pir_reach)
            mask = _fan_readings_pir_kernel(
                win.ray_mat, win.seg_len, win.seg_rel, win.circles, discs, win.ref_x,
                win.ref_y, fan.body, fan.sensor_of_ray, fan.sensor_axis, box, x_m, y_m,
                math.cos(heading_rad), math.sin(heading_rad), max_range_m, noise, model, out,
                pir_win.ray_mat, pir_win.seg_len, pir_win.circles, pir_win.ref_x,
                pir_win.ref_y, axes_rad, heading_rad, offset_m, pir_max_range_m,
                half_fov_rad, speeds, motion_threshold_m_s)
        n_det = len(axes_rad)
        tuples = self._pir_tuples.get(n_det)
        if tuples is None:
            tuples = self._pir_tuples[n_det] = pir_flag_tuples(n_det)
        return tuples[mask]

    def _disc_window(self, x_m: float, y_m: float, reach_m: float) -> _Window:
        """The cached window of the box of the disc (x_m, y_m, reach_m): `_window` with the
        key computed inline (`_BucketIndex.window`: two calls fewer on the sensing path, which
        runs every control cycle)."""
        if self._use_index:
            index = self._seg_index
            b, x0, y0 = index.bucket_m, index.x0, index.y0
            i0, i1 = int((x_m - reach_m - x0) // b), int((x_m + reach_m - x0) // b)
            j0, j1 = int((y_m - reach_m - y0) // b), int((y_m + reach_m - y0) // b)
            i_max, j_max = index.nx - 1, index.ny - 1
            key = (i0 if i0 > 0 else 0, i1 if i1 < i_max else i_max,
                   j0 if j0 > 0 else 0, j1 if j1 < j_max else j_max)
        else:
            key = None
        win = self._windows.get(key)
        if win is None:
            win = self._build_window(key)
        return win

    def fan_window(self, fan: RayFan, x_m: float, y_m: float, max_range_m: float) -> _Window:
        """The candidate window `cast_fan` uses at (x_m, y_m): the buckets of the sensing disc
        (centre, fan.reach_m + max_range_m). Unchecked (the hot path's internal)."""
        reach = fan.reach_m + max_range_m
        return self._window(x_m - reach, y_m - reach, x_m + reach, y_m + reach)

    def cast_scan(self, x_m: float, y_m: float, heading_rad: float, body_cos: np.ndarray,
                  body_sin: np.ndarray, step_rad: float, max_range_m: float,
                  time_s: float = 0.0) -> np.ndarray:
        """`cast_rays` of a planar scan from one point (a laser scanner at (x_m, y_m)): N beams
        at body angles beam 0 + k step_rad, body_cos / body_sin (N,) their cos and sin, turned
        by heading_rad; humans included. The same distances (N,) [m] (inf: none within
        max_range_m) up to rounding, computed per obstacle of the buckets within max_range_m
        (`sim.sensor_kernels.scan_sweep`): a 1081-beam scan costs about what the obstacles and
        the beam-obstacle pairs that meet cost. Unchecked (the simulator's hot path)."""
        win = self._window(x_m - max_range_m, y_m - max_range_m, x_m + max_range_m,
                           y_m + max_range_m)
        return scan_sweep(win.seg_rel, win.circles,
                          self._dynamic_circles(time_s) if self._humans else _NO_DISCS,
                          win.ref_x, win.ref_y, x_m, y_m, math.cos(heading_rad),
                          math.sin(heading_rad), body_cos, body_sin, step_rad, max_range_m)

    def _cast(self, win: _Window, ray: np.ndarray, max_range_m: float, time_s: float,
              include_humans: bool, want_incidence: bool):
        """Rays (6, N) relative to the window (see `_Window`) -> distances, [incidences]."""
        discs = self._dynamic_circles(time_s) if include_humans else _NO_DISCS
        best, cos_inc = _cast_kernel(win.ray_mat, win.seg_len, win.all_segments, win.all_count,
                                     np.zeros(ray.shape[1], dtype=np.int64), ray, win.circles,
                                     discs, win.ref_x, win.ref_y, max_range_m, want_incidence)
        return self._incidence(best, cos_inc) if want_incidence else best

    @staticmethod
    def _incidence(best: np.ndarray, cos_inc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distances, incidences [rad], nan where nothing was hit within range)."""
        # numpy's arccos (not the kernel's libm) so incidences keep their established values
        inc = np.arccos(np.clip(cos_inc, 0.0, 1.0))
        inc[~np.isfinite(best)] = np.nan
        return best, inc

    # ------------------------------------------------------------------------------------------
    def _raster_occupied(self, px: float, py: float) -> bool:
        """RasterLayer.occupied_at for one point, in plain floats (False outside the raster)."""
        raster = self.raster
        res = raster.resolution_m
        row = math.floor((py - raster.origin_xy[1]) / res)
        col = math.floor((px - raster.origin_xy[0]) / res)
        rows, cols = raster.occupied.shape
        return 0 <= row < rows and 0 <= col < cols and bool(raster.occupied[row, col])

    def inside_static(self, px: float, py: float) -> bool:
        """Is the point inside a solid (polygon, wall, occupied raster cell) or off the floor?"""
        xmin, ymin, xmax, ymax = self.bounds_m
        if not (xmin <= px <= xmax and ymin <= py <= ymax):
            return True
        if self.raster is not None and self._raster_occupied(px, py):
            return True
        if len(self._solids) == 0:
            return False
        # solids whose box may hold the point: those registered in the point's bucket
        return bool(_inside_solids_kernel(px, py, self._seg, self._solid_box, self._solid_start,
                                          self._solid_stop,
                                          self._solid_index.point_items(px, py)))

    def clearance(self, xy, time_s: float = 0.0) -> tuple[float, float]:
        """(static_m, human_m): distance from the point (2,) to the nearest static surface and to
        the nearest human's surface; inf if none; <= 0 inside (negative depth of penetration)."""
        if isinstance(xy, tuple) and len(xy) == 2:
            px, py = float(xy[0]), float(xy[1])
        else:
            px, py = (float(v) for v in np.asarray(xy, float).reshape(2))
        if not (math.isfinite(px) and math.isfinite(py)):
            raise ValueError(f"xy: must be finite, got {xy!r}")
        xmin, ymin, xmax, ymax = self.bounds_m
        outside = not (xmin <= px <= xmax and ymin <= py <= ymax) or (
            self.raster is not None and self._raster_occupied(px, py))
        # the static part and the humans' discs (none: inf) in one compiled call, its arrays
        # packed (_clearance_kernel's, few to convert per call)
        return _clearance_packed_kernel(
            px, py, self._seg_rows, self._index_ints, self._index_at, self._index_grid,
            self._use_index, outside, self._seg, self._solid_box, self._circ,
            self._dynamic_circles(time_s))

    def circle_collides(self, xy, radius_m: float, time_s: float = 0.0) -> bool:
        """Does a disc of radius_m at xy overlap a static surface or a human?"""
        static, human = self.clearance(xy, time_s)
        return static < radius_m or human < radius_m
