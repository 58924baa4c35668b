"""Scenario model (editable dataclasses) and its validation.

The map editor edits these dataclasses in place and snapshots them with `copy.deepcopy` for undo;
`World.from_scenario` compiles them into ray-castable geometry. `validate_scenario` checks every
field, raising ScenarioError naming the field, e.g. `obstacles[3].radius_m: must be > 0`; the JSON
file format that loads and saves these dataclasses (and uses that validation) is in
sim/scenario_file.py.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nav.params import NavParams
from nav.types import Pose2D
from sim.errors import ScenarioError
from sim.params import SimParams
from sim.polygon import polygon_is_simple
from sim.raster import RasterLayer

# ScenarioError and RasterLayer live in their own modules so that sim.rosmap can use them
# without importing this one (no import cycle); `from sim.scenario import ...` still gives them.

MAX_COORD_M = 10_000.0  # |coordinate| beyond this is absurd for an indoor floor
MAX_SIZE_M = 1_000.0  # radius / width / thickness beyond this is absurd
MAX_SPEED_M_S = 20.0  # a walking human; anything faster is a typo
MAX_TIME_S = 1.0e6
MAX_HEADING_DEG = 3600.0  # ten turns: any larger heading is a typo
HUMAN_MODES = ("loop", "pingpong", "stand")
HUMAN_BEHAVIOURS = ("path", "social")  # blind waypoint walker / social force pedestrian
INTIMATE_ZONE_M = 0.45  # Hall's proxemics: intimate distance
PERSONAL_ZONE_M = 1.2  # Hall's proxemics: personal distance
TRAP_KINDS = ("U", "box", "V")
FUSION_MODES = ("odometry", "reset", "ekf")


# ----------------------------------------------------------------------------------------------
# The model
# ----------------------------------------------------------------------------------------------


@dataclass
class CircleObstacle:
    """A solid disc: centre [m], radius [m]."""

    x_m: float
    y_m: float
    radius_m: float


@dataclass
class PolygonObstacle:
    """A solid simple polygon: >= 3 vertices (x_m, y_m), either orientation, not closed."""

    points: list[tuple[float, float]]


@dataclass
class WallObstacle:
    """A thick segment: the rectangle of width thickness_m centred on (x0, y0)-(x1, y1)."""

    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
    thickness_m: float = 0.1


Obstacle = CircleObstacle | PolygonObstacle | WallObstacle


@dataclass
class Human:
    """A walking person: a disc that walks its waypoints at constant speed.

    mode "loop": p0 -> p1 -> ... -> p[n-1] -> p0 -> ...; "pingpong": p0 -> ... -> p[n-1] -> ...
    -> p0 -> ...; "stand": stays at p0. At time 0 the human is at p0.
    behaviour "path": walks the route blind (position_at is exact at any time); "social": the
    social force model of sim/crowd.py walks toward the same waypoints at speed_m_s (its desired
    speed) and steps around other humans, walls and the robot (a standing one returns to p0).
    intimate_zone_m / personal_zone_m: Hall's zones around the body surface [m], for the social
    metrics and the editor's rings. group: humans with the same group number >= 0 keep together
    (the group terms of the social force model); None = alone.
    """

    path: list[tuple[float, float]]
    speed_m_s: float
    mode: str = "loop"
    radius_m: float = 0.25
    behaviour: str = "path"
    intimate_zone_m: float = INTIMATE_ZONE_M
    personal_zone_m: float = PERSONAL_ZONE_M
    group: int | None = None

    def position_at(self, time_s: float) -> tuple[float, float]:
        """World position (x_m, y_m) at simulation time time_s."""
        return HumanWalk(self).position_at(time_s)



class HumanWalk:
    """A human's walk with its waypoint table built once: `Human.position_at` uses it, and the
    world keeps one per human so a step does not rebuild the table."""

    __slots__ = ("pts", "cum", "total", "speed", "loop", "still")

    def __init__(self, human: Human):
        pts = [(float(x), float(y)) for x, y in human.path]
        if human.mode == "loop" and len(pts) > 1:
            pts = pts + [pts[0]]  # closed walk back to the start
        cum = [0.0]
        for (xa, ya), (xb, yb) in zip(pts[:-1], pts[1:], strict=True):
            cum.append(cum[-1] + math.hypot(xb - xa, yb - ya))
        self.pts, self.cum, self.total = pts, cum, cum[-1]
        self.speed = human.speed_m_s
        self.loop = human.mode == "loop"
        self.still = human.mode == "stand" or self.total <= 0.0 or self.speed <= 0.0

    def position_at(self, time_s: float) -> tuple[float, float]:
        pts, cum, total = self.pts, self.cum, self.total
        if self.still:
            return pts[0]
        s = self.speed * max(time_s, 0.0)
        if self.loop:
            s = s % total
        else:  # pingpong: out and back is one period of 2 * total
            s = s % (2.0 * total)
            if s > total:
                s = 2.0 * total - s
        i = min(max(bisect.bisect_right(cum, s) - 1, 0), len(pts) - 2)
        seg = cum[i + 1] - cum[i]
        f = 0.0 if seg <= 0.0 else (s - cum[i]) / seg
        (xa, ya), (xb, yb) = pts[i], pts[i + 1]
        return (xa + f * (xb - xa), ya + f * (yb - ya))


@dataclass
class TrapPrefab:
    """A trap built from thick walls (geometry in sim/traps.py and docs/scenario-format.md).

    (x_m, y_m) is the centre of the trap's width_m x depth_m footprint. heading_deg is the
    direction INTO the trap: a robot travelling along heading_deg enters through the mouth and
    drives toward the closed back, so the mouth faces heading_deg + 180.
    """

    kind: str
    x_m: float
    y_m: float
    heading_deg: float
    width_m: float
    depth_m: float
    thickness_m: float = 0.1


@dataclass
class GpsReceiver:
    """A ceiling ultrasonic receiver: position [m] and height above the robot's emitter [m]."""

    x_m: float
    y_m: float
    height_m: float = 2.5


def _default_receivers() -> list[GpsReceiver]:
    return [GpsReceiver(0.5, 0.5, 2.5), GpsReceiver(9.5, 0.5, 2.5), GpsReceiver(5.0, 9.5, 2.5)]


@dataclass
class Scenario:
    """One navigation task: the floor, its obstacles, humans, traps, receivers, start and goal."""

    name: str = "untitled"
    description: str = ""
    bounds_m: tuple[float, float, float, float] = (0.0, 0.0, 10.0, 10.0)  # xmin, ymin, xmax, ymax
    obstacles: list[Obstacle] = field(default_factory=list)
    humans: list[Human] = field(default_factory=list)
    traps: list[TrapPrefab] = field(default_factory=list)
    gps_receivers: list[GpsReceiver] = field(default_factory=_default_receivers)
    start: Pose2D = field(default_factory=lambda: Pose2D(1.0, 1.0, 0.0))
    goal: tuple[float, float] = (9.0, 9.0)
    goal_tolerance_m: float = 0.3
    time_limit_s: float = 120.0
    raster: RasterLayer | None = None
    nav: NavParams = field(default_factory=NavParams)
    sim: SimParams = field(default_factory=SimParams)
    method: str = "paper"
    fusion: str = "ekf"
    # a method's own parameters (nav/methods: `Method.params_class`) by method name; a method
    # not named runs with its defaults
    method_params: dict[str, Any] = field(default_factory=dict)

    def nav_params(self) -> NavParams:
        """`nav` with localization.gps_receivers_m filled from gps_receivers (robot as in nav)."""
        receivers = tuple((float(r.x_m), float(r.y_m), float(r.height_m))
                          for r in self.gps_receivers)
        return self.nav.replace_in("localization", gps_receivers_m=receivers)

    def validate(self) -> Scenario:
        """Raise ScenarioError naming the first bad field; return self."""
        validate_scenario(self)
        return self


# ----------------------------------------------------------------------------------------------
# Validation of the model (shared by loading and saving)
# ----------------------------------------------------------------------------------------------


def _short_repr(value: Any, limit: int = 40) -> str:
    """repr for an error message, cut so a 400-digit integer or a huge list stays one line."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**limit:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _finite(value: Any, path: str, lo: float | None = None, hi: float | None = None,
            lo_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ScenarioError(path, f"must be a number, got {_short_repr(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer too large for a float (1e400 written out in digits)
        raise ScenarioError(path, f"must be a finite number, got "
                            f"{_short_repr(value)}") from None
    if not math.isfinite(v):
        raise ScenarioError(path, f"must be finite, got {_short_repr(value)}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ScenarioError(path, f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
    if hi is not None and v > hi:
        raise ScenarioError(path, f"must be <= {hi:g}, got {v:g}")
    return v


def _coord(value: Any, path: str) -> float:
    return _finite(value, path, -MAX_COORD_M, MAX_COORD_M)


def _size(value: Any, path: str) -> float:
    return _finite(value, path, 0.0, MAX_SIZE_M, lo_open=True)


def _point(value: Any, path: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ScenarioError(path, f"must be a point [x_m, y_m], got {_short_repr(value)}")
    return (_coord(value[0], f"{path}[0]"), _coord(value[1], f"{path}[1]"))


def _validate_obstacle(ob: Any, path: str) -> None:
    if isinstance(ob, CircleObstacle):
        _coord(ob.x_m, f"{path}.x_m")
        _coord(ob.y_m, f"{path}.y_m")
        _size(ob.radius_m, f"{path}.radius_m")
    elif isinstance(ob, PolygonObstacle):
        if not isinstance(ob.points, (list, tuple)) or len(ob.points) < 3:
            raise ScenarioError(f"{path}.points", "must list at least 3 points")
        pts = [_point(p, f"{path}.points[{i}]") for i, p in enumerate(ob.points)]
        if not polygon_is_simple(pts):
            raise ScenarioError(f"{path}.points",
                                "must form a simple polygon (no self-intersection, area > 0)")
    elif isinstance(ob, WallObstacle):
        for name in ("x0_m", "y0_m", "x1_m", "y1_m"):
            _coord(getattr(ob, name), f"{path}.{name}")
        _size(ob.thickness_m, f"{path}.thickness_m")
        if ob.x0_m == ob.x1_m and ob.y0_m == ob.y1_m:
            raise ScenarioError(path, "wall must have nonzero length")
    else:
        raise ScenarioError(path, f"unknown obstacle object {type(ob).__name__}")


_PLAIN_NUMBER_TYPES = frozenset((float, int))  # what JSON numbers load as (bool is not int here)


def plain_numbers_within(values: list[Any], lo: float, hi: float, lo_open: bool = False) -> bool:
    """Are all `values` plain Python floats or ints (no bool, no numpy scalar), finite and in
    [lo, hi] ((lo, hi] with lo_open), each as _finite would accept it? Checked in one pass
    (a 100,000-obstacle scenario holds ~700,000 coordinates: ~1 us each through _finite)."""
    if not set(map(type, values)) <= _PLAIN_NUMBER_TYPES:
        return False
    try:
        array = np.array(values, dtype=np.float64)
    except OverflowError:  # an integer too large for a float
        return False
    above = array > lo if lo_open else array >= lo
    return bool(np.all(np.isfinite(array) & above & (array <= hi)))


def _obstacles_pass_in_bulk(obstacles: list[Any]) -> bool:
    """True when every obstacle passes _validate_obstacle, checked with the numbers in bulk;
    False when one may not (the caller then checks them one by one, which names the first
    problem). Only exact obstacle classes and plain numbers take this path."""
    coords: list[Any] = []
    sizes: list[Any] = []
    polygons: list[Any] = []
    walls: list[Any] = []
    for ob in obstacles:
        kind = type(ob)
        if kind is CircleObstacle:
            coords += (ob.x_m, ob.y_m)
            sizes.append(ob.radius_m)
        elif kind is PolygonObstacle:
            points = ob.points
            if type(points) not in (list, tuple) or len(points) < 3:
                return False
            for point in points:
                if type(point) not in (list, tuple) or len(point) != 2:
                    return False
                coords += point
            polygons.append(points)
        elif kind is WallObstacle:
            coords += (ob.x0_m, ob.y0_m, ob.x1_m, ob.y1_m)
            sizes.append(ob.thickness_m)
            walls.append(ob)
        else:
            return False
    if not (plain_numbers_within(coords, -MAX_COORD_M, MAX_COORD_M)
            and plain_numbers_within(sizes, 0.0, MAX_SIZE_M, lo_open=True)):
        return False
    # the coordinates are numbers now
    if any(w.x0_m == w.x1_m and w.y0_m == w.y1_m for w in walls):
        return False
    return all(map(polygon_is_simple, polygons))


def validate_scenario(sc: Scenario) -> None:
    """Check every field of `sc`; raise ScenarioError("field.path", "why") at the first problem."""
    if not isinstance(sc.name, str) or not sc.name.strip():
        raise ScenarioError("name", "must be a non-empty string")
    if not isinstance(sc.description, str):
        raise ScenarioError("description", "must be a string")
    if not isinstance(sc.bounds_m, (list, tuple)) or len(sc.bounds_m) != 4:
        raise ScenarioError("bounds_m", "must be [xmin, ymin, xmax, ymax]")
    xmin, ymin, xmax, ymax = (_coord(v, f"bounds_m[{i}]") for i, v in enumerate(sc.bounds_m))
    if not (xmin < xmax and ymin < ymax):
        raise ScenarioError("bounds_m", "must satisfy xmin < xmax and ymin < ymax (inverted?)")
    if not _obstacles_pass_in_bulk(sc.obstacles):
        for i, ob in enumerate(sc.obstacles):
            _validate_obstacle(ob, f"obstacles[{i}]")
    for i, h in enumerate(sc.humans):
        path = f"humans[{i}]"
        if not isinstance(h, Human):
            raise ScenarioError(path, "must be a Human")
        if not isinstance(h.path, (list, tuple)) or len(h.path) < 1:
            raise ScenarioError(f"{path}.path", "must list at least 1 point")
        for j, p in enumerate(h.path):
            _point(p, f"{path}.path[{j}]")
        _finite(h.speed_m_s, f"{path}.speed_m_s", 0.0, MAX_SPEED_M_S)
        if h.mode not in HUMAN_MODES:
            raise ScenarioError(f"{path}.mode", f"must be one of {', '.join(HUMAN_MODES)}, "
                                f"got {_short_repr(h.mode)}")
        _size(h.radius_m, f"{path}.radius_m")
        if h.behaviour not in HUMAN_BEHAVIOURS:
            raise ScenarioError(f"{path}.behaviour", f"must be one of "
                                f"{', '.join(HUMAN_BEHAVIOURS)}, got {h.behaviour!r}")
        _size(h.intimate_zone_m, f"{path}.intimate_zone_m")
        _size(h.personal_zone_m, f"{path}.personal_zone_m")
        if h.personal_zone_m < h.intimate_zone_m:
            raise ScenarioError(f"{path}.personal_zone_m",
                                f"must be >= intimate_zone_m ({h.intimate_zone_m!r})")
        if h.group is not None and (isinstance(h.group, bool) or not isinstance(h.group, int)
                                    or h.group < 0):
            raise ScenarioError(f"{path}.group", f"must be an integer >= 0 or absent, "
                                f"got {h.group!r}")
    for i, t in enumerate(sc.traps):
        path = f"traps[{i}]"
        if not isinstance(t, TrapPrefab):
            raise ScenarioError(path, "must be a TrapPrefab")
        if t.kind not in TRAP_KINDS:
            raise ScenarioError(f"{path}.kind", f"must be one of {', '.join(TRAP_KINDS)}, "
                                f"got {_short_repr(t.kind)}")
        _coord(t.x_m, f"{path}.x_m")
        _coord(t.y_m, f"{path}.y_m")
        _finite(t.heading_deg, f"{path}.heading_deg", -MAX_HEADING_DEG, MAX_HEADING_DEG)
        _size(t.width_m, f"{path}.width_m")
        _size(t.depth_m, f"{path}.depth_m")
        _size(t.thickness_m, f"{path}.thickness_m")
        if t.thickness_m >= min(t.width_m, t.depth_m) / 2:
            raise ScenarioError(f"{path}.thickness_m", "must be below half the width and depth")
    for i, r in enumerate(sc.gps_receivers):
        path = f"gps_receivers[{i}]"
        if not isinstance(r, GpsReceiver):
            raise ScenarioError(path, "must be a GpsReceiver")
        _coord(r.x_m, f"{path}.x_m")
        _coord(r.y_m, f"{path}.y_m")
        _finite(r.height_m, f"{path}.height_m", 0.0, 100.0)
    if not isinstance(sc.start, Pose2D):
        raise ScenarioError("start", "must be a Pose2D")
    sx, sy = _coord(sc.start.x_m, "start.x_m"), _coord(sc.start.y_m, "start.y_m")
    _finite(sc.start.heading_rad, "start.heading_deg")
    heading_deg = math.degrees(float(sc.start.heading_rad))
    if abs(heading_deg) > MAX_HEADING_DEG:  # the file's unit, so the message quotes degrees
        raise ScenarioError("start.heading_deg", f"must be in [-{MAX_HEADING_DEG:g}, "
                            f"{MAX_HEADING_DEG:g}] deg, got {heading_deg:g}")
    gx, gy = _point(sc.goal, "goal")
    for label, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            raise ScenarioError(label, f"({x:g}, {y:g}) lies outside bounds_m "
                                f"[{xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}]")
    _size(sc.goal_tolerance_m, "goal_tolerance_m")
    _finite(sc.time_limit_s, "time_limit_s", 0.0, MAX_TIME_S, lo_open=True)
    if sc.raster is not None:
        r = sc.raster
        if not isinstance(r, RasterLayer):
            raise ScenarioError("raster", "must be a RasterLayer")
        occ = np.asarray(r.occupied)
        if occ.ndim != 2 or occ.dtype != bool or occ.size == 0:
            raise ScenarioError("raster.occupied", "must be a non-empty 2-D bool array")
        if r.unknown is not None and np.shape(r.unknown) != occ.shape:
            raise ScenarioError("raster.unknown", "must have the shape of raster.occupied")
        _size(r.resolution_m, "raster.resolution_m")
        _point(r.origin_xy, "raster.origin_xy")
    if not isinstance(sc.method, str) or not sc.method:
        raise ScenarioError("method", "must be a non-empty string")
    if sc.fusion not in FUSION_MODES:
        raise ScenarioError("fusion", f"must be one of {', '.join(FUSION_MODES)}, "
                            f"got {_short_repr(sc.fusion)}")
    if not isinstance(sc.nav, NavParams):
        raise ScenarioError("nav", "must be a NavParams")
    if not isinstance(sc.sim, SimParams):
        raise ScenarioError("sim", "must be a SimParams")
    for prefix, params in (("nav", sc.nav), ("sim", sc.sim)):
        try:
            params.validate()
        except ValueError as exc:
            field_path, _, why = str(exc).partition(": ")
            raise ScenarioError(f"{prefix}.{field_path}", why or str(exc)) from None
    validate_method_params(sc.method_params)


def validate_method_params(method_params: Any) -> None:
    """ScenarioError naming the path (`method_params.<name>...`) unless `method_params` maps
    known methods to valid sets of their own parameter classes (a scenario's, or the
    workbench's Parameters panel's before they are stored)."""
    if not isinstance(method_params, dict):
        raise ScenarioError("method_params", "must be a dict of method name -> parameters")
    for name, params in method_params.items():
        _validate_method_params(name, params)


def method_params_class(name: Any) -> type:
    """The parameter class of the method called `name` (`Method.params_class`); ScenarioError
    at `method_params.<name>` for an unknown method or one without parameters of its own."""
    # imported here: the method registry loads every method's module (and its kernels)
    from nav.methods.base import UnknownMethodError, method_class

    path = f"method_params.{name}"
    try:
        params_class = method_class(name).params_class
    except (UnknownMethodError, TypeError):
        raise ScenarioError(path, f"unknown method {_short_repr(name)}") from None
    if params_class is None:
        raise ScenarioError(path, f"{name} has no parameters of its own")
    return params_class


def _validate_method_params(name: Any, params: Any) -> None:
    """A method's own parameter set: a known method that has one, of its class, valid."""
    params_class = method_params_class(name)
    path = f"method_params.{name}"
    if not isinstance(params, params_class):
        raise ScenarioError(path, f"must be a {params_class.__name__}, got "
                            f"{type(params).__name__}")
    try:
        params.validate()
    except ValueError as exc:
        raise ScenarioError(path, str(exc)) from None
