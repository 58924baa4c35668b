"""The scenario JSON file format: Scenario <-> JSON object, and reading and writing the files.

The format is documented in docs/scenario-format.md: SI units, angles in degrees in the file
(radians in memory where a field name ends in `_rad`), validated on load with errors naming the
file and the field, e.g. `fig11.json: obstacles[3].radius_m: must be > 0`. The model and its
validation (`validate_scenario`) are in sim/scenario.py.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from nav.atomic_file import atomic_write
from nav.params import NavParams, nested_params_class
from nav.types import Pose2D
from sim.errors import ScenarioError
from sim.json_pieces import loads_in_pieces
from sim.params import SimParams
from sim.rosmap import load_ros_map
from sim.scenario import (
    INTIMATE_ZONE_M,
    PERSONAL_ZONE_M,
    CircleObstacle,
    GpsReceiver,
    Human,
    Obstacle,
    PolygonObstacle,
    Scenario,
    TrapPrefab,
    WallObstacle,
    _finite,
    _point,
    _short_repr,
    method_params_class,
    plain_numbers_within,
    validate_scenario,
)

FORMAT_NAME = "fusionnav-scenario"
FORMAT_VERSION = 1


# ----------------------------------------------------------------------------------------------
# Parameter sets <-> JSON objects (only fields that differ from the defaults; *_rad as *_deg)
# ----------------------------------------------------------------------------------------------

_NAV_SECTIONS = ("robot", "vfh", "network", "steering", "agpm", "localization")
_DERIVED_NAV_FIELDS = {("localization", "gps_receivers_m")}  # filled from gps_receivers
_DEG_DECIMALS = 9  # degrees written with this many decimals so deg -> rad -> deg is stable


def _to_deg(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_to_deg(v) for v in value]
    return round(math.degrees(value), _DEG_DECIMALS)


def _params_to_dict(params: Any, skip: set[str] = frozenset()) -> dict[str, Any]:
    default = type(params)()
    out: dict[str, Any] = {}
    for f in fields(params):
        value = getattr(params, f.name)
        if f.name in skip or value == getattr(default, f.name):
            continue
        if is_dataclass(value):  # a nested parameter set (a method's): its changed fields
            out[f.name] = _params_to_dict(value)
        elif f.name.endswith("_rad"):
            out[f.name[:-4] + "_deg"] = _to_deg(value)
        else:
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def _parse_value(value: Any, type_text: str, path: str, degrees: bool) -> Any:
    """Check a JSON value against a dataclass field annotation (as text) and convert it."""
    if value is None and "None" in type_text:
        return None
    base = type_text.replace("| None", "").strip()
    if base.startswith("tuple"):
        if not isinstance(value, list):
            raise ScenarioError(path, f"must be a list of numbers, got {_short_repr(value)}")
        return tuple(_parse_value(v, "float", f"{path}[{i}]", degrees)
                     for i, v in enumerate(value))
    if base == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(path, f"must be true or false, got {_short_repr(value)}")
        return value
    if base == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(path, f"must be an integer, got {_short_repr(value)}")
        return value
    if base == "str":
        if not isinstance(value, str):
            raise ScenarioError(path, f"must be a string, got {_short_repr(value)}")
        return value
    v = _finite(value, path)
    return math.radians(v) if degrees else v


def _params_from_dict(cls: type, data: Any, path: str, skip: set[str] = frozenset()) -> Any:
    if not isinstance(data, dict):
        raise ScenarioError(path, f"must be an object, got {type(data).__name__}")
    by_name = {f.name: f for f in fields(cls)}
    changes: dict[str, Any] = {}
    for key, value in data.items():
        name, degrees = key, False
        if key.endswith("_deg") and key[:-4] + "_rad" in by_name:
            name, degrees = key[:-4] + "_rad", True
        f = by_name.get(name)
        if f is None or name in skip or (name.endswith("_rad") and not degrees):
            hint = f" (write {key[:-4]}_deg in degrees)" if key.endswith("_rad") else ""
            raise ScenarioError(f"{path}.{key}", f"unknown field{hint}")
        nested = nested_params_class(cls, name)[0]
        if nested is not None and value is not None:  # a nested set: its fields, by name
            changes[name] = _params_from_dict(nested, value, f"{path}.{key}")
        else:
            changes[name] = _parse_value(value, str(f.type), f"{path}.{key}", degrees)
    return replace(cls(), **changes)


def _method_params_from_dict(data: Any) -> dict[str, Any]:
    """{method name: its parameter set} from the file's `method_params` object (checked by
    validate_scenario: their values)."""
    if not isinstance(data, dict):
        raise ScenarioError("method_params", f"must be an object, got {type(data).__name__}")
    return {name: _params_from_dict(method_params_class(name), body, f"method_params.{name}")
            for name, body in data.items()}


def _nav_from_dict(data: Any) -> NavParams:
    if not isinstance(data, dict):
        raise ScenarioError("nav", f"must be an object, got {type(data).__name__}")
    nav = NavParams()
    for section, body in data.items():
        if section not in _NAV_SECTIONS:
            raise ScenarioError(f"nav.{section}", "unknown section "
                                f"(expected one of {', '.join(_NAV_SECTIONS)})")
        skip = {f for s, f in _DERIVED_NAV_FIELDS if s == section}
        part = _params_from_dict(type(getattr(nav, section)), body, f"nav.{section}", skip)
        nav = replace(nav, **{section: part})
    return nav


def _nav_to_dict(nav: NavParams) -> dict[str, Any]:
    out = {}
    for section in _NAV_SECTIONS:
        skip = {f for s, f in _DERIVED_NAV_FIELDS if s == section}
        body = _params_to_dict(getattr(nav, section), skip)
        if body:
            out[section] = body
    return out


# ----------------------------------------------------------------------------------------------
# dict <-> Scenario
# ----------------------------------------------------------------------------------------------

_TOP_KEYS = {"format", "version", "name", "description", "bounds_m", "obstacles", "humans",
             "traps", "gps_receivers", "start", "goal", "goal_tolerance_m", "time_limit_s",
             "raster", "nav", "sim", "method", "method_params", "fusion"}
_REQUIRED_TOP = ("format", "version", "name", "bounds_m", "start", "goal")
_MISSING = object()


def _obj(data: Any, path: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
         ) -> dict[str, Any]:
    """Check `data` is an object with exactly the allowed keys and all required ones."""
    if not isinstance(data, dict):
        raise ScenarioError(path, f"must be an object, got {type(data).__name__}")
    for key in data:
        if key not in required and key not in optional:
            raise ScenarioError(f"{path}.{key}" if path else key, "unknown field")
    for key in required:
        if key not in data:
            raise ScenarioError(f"{path}.{key}" if path else key, "missing")
    return data


def _list(data: Any, path: str) -> list[Any]:
    if not isinstance(data, list):
        raise ScenarioError(path, f"must be a list, got {type(data).__name__}")
    return data


def _num(d: dict[str, Any], key: str, path: str, default: Any = _MISSING) -> float:
    value = d.get(key, default)
    if value is _MISSING:
        raise ScenarioError(f"{path}.{key}", "missing")
    return _finite(value, f"{path}.{key}")


def _str(d: dict[str, Any], key: str, path: str, default: Any = _MISSING) -> str:
    value = d.get(key, default)
    if not isinstance(value, str):
        raise ScenarioError(f"{path}.{key}" if path else key, f"must be a string, got {_short_repr(value)}")
    return value


def _points(value: Any, path: str) -> list[tuple[float, float]]:
    return [_point(p, f"{path}[{i}]") for i, p in enumerate(_list(value, path))]


_HUMAN_SOCIAL_KEYS = ("behaviour", "intimate_zone_m", "personal_zone_m", "group")


def _group(value: Any, path: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScenarioError(path, f"must be an integer >= 0 or null, got {value!r}")
    return value


def _human_to_dict(h: Human) -> dict[str, Any]:
    """A human's JSON object; the social fields only where they differ from the defaults, so
    files written before them read and write back unchanged."""
    out: dict[str, Any] = {"path": [[x, y] for x, y in h.path], "speed_m_s": h.speed_m_s,
                           "mode": h.mode, "radius_m": h.radius_m}
    if h.behaviour != "path":
        out["behaviour"] = h.behaviour
    if h.intimate_zone_m != INTIMATE_ZONE_M:
        out["intimate_zone_m"] = h.intimate_zone_m
    if h.personal_zone_m != PERSONAL_ZONE_M:
        out["personal_zone_m"] = h.personal_zone_m
    if h.group is not None:
        out["group"] = h.group
    return out


_CIRCLE_KEYS = frozenset(("type", "x_m", "y_m", "radius_m"))
_POLYGON_KEYS = frozenset(("type", "points"))
_WALL_KEYS = frozenset(("type", "x0_m", "y0_m", "x1_m", "y1_m"))
_THICK_WALL_KEYS = _WALL_KEYS | {"thickness_m"}
WALL_THICKNESS_DEFAULT_M = 0.1


def _obstacle_from_dict(d: Any, path: str) -> Obstacle:
    if not isinstance(d, dict):
        raise ScenarioError(path, f"must be an object, got {type(d).__name__}")
    kind = d.get("type")
    if kind == "circle":
        _obj(d, path, ("type", "x_m", "y_m", "radius_m"))
        return CircleObstacle(_num(d, "x_m", path), _num(d, "y_m", path),
                              _num(d, "radius_m", path))
    if kind == "polygon":
        _obj(d, path, ("type", "points"))
        return PolygonObstacle(_points(d["points"], f"{path}.points"))
    if kind == "wall":
        _obj(d, path, ("type", "x0_m", "y0_m", "x1_m", "y1_m"), ("thickness_m",))
        return WallObstacle(_num(d, "x0_m", path), _num(d, "y0_m", path), _num(d, "x1_m", path),
                            _num(d, "y1_m", path),
                            _num(d, "thickness_m", path, WALL_THICKNESS_DEFAULT_M))
    raise ScenarioError(f"{path}.type", f"must be circle, polygon or wall, got {_short_repr(kind)}")


def _obstacles_from_list(items: list[Any]) -> list[Obstacle]:
    """The file's obstacles as _obstacle_from_dict builds them, with its errors (the first bad
    obstacle named): well-formed ones are built in bulk (_plain_obstacles), the others one
    by one."""
    plain = _plain_obstacles(items)
    if plain is not None:
        return plain
    return [_obstacle_from_dict(o, f"obstacles[{i}]") for i, o in enumerate(items)]


def _plain_obstacles(items: list[Any]) -> list[Obstacle] | None:
    """The obstacles when each is an object with exactly its kind's keys and plain finite
    numbers, their numbers checked in one pass (~4x faster on a 100,000-obstacle file than
    one by one); None when any is not (the caller then names the first problem)."""
    numbers: list[Any] = []
    for d in items:
        if type(d) is not dict:
            return None
        kind = d.get("type")
        keys = d.keys()
        if kind == "circle" and keys == _CIRCLE_KEYS:
            numbers += (d["x_m"], d["y_m"], d["radius_m"])
        elif kind == "polygon" and keys == _POLYGON_KEYS:
            points = d["points"]
            if type(points) is not list:
                return None
            for point in points:
                if type(point) is not list or len(point) != 2:
                    return None
                numbers += point
        elif kind == "wall" and (keys == _WALL_KEYS or keys == _THICK_WALL_KEYS):
            numbers += (d["x0_m"], d["y0_m"], d["x1_m"], d["y1_m"],
                        d.get("thickness_m", WALL_THICKNESS_DEFAULT_M))
        else:
            return None
    if not plain_numbers_within(numbers, -math.inf, math.inf):
        return None
    value = map(float, numbers).__next__  # the numbers in the order they were gathered
    obstacles: list[Obstacle] = []
    for d in items:
        kind = d["type"]
        if kind == "circle":
            obstacles.append(CircleObstacle(value(), value(), value()))
        elif kind == "polygon":
            obstacles.append(PolygonObstacle([(value(), value()) for _ in d["points"]]))
        else:
            obstacles.append(WallObstacle(value(), value(), value(), value(), value()))
    return obstacles


def _obstacle_to_dict(ob: Obstacle) -> dict[str, Any]:
    if isinstance(ob, CircleObstacle):
        return {"type": "circle", "x_m": ob.x_m, "y_m": ob.y_m, "radius_m": ob.radius_m}
    if isinstance(ob, PolygonObstacle):
        return {"type": "polygon", "points": [[x, y] for x, y in ob.points]}
    return {"type": "wall", "x0_m": ob.x0_m, "y0_m": ob.y0_m, "x1_m": ob.x1_m, "y1_m": ob.y1_m,
            "thickness_m": ob.thickness_m}


def scenario_from_dict(data: Any, *, base_dir: str | os.PathLike | None = None) -> Scenario:
    """Build and validate a Scenario from a parsed JSON object.

    base_dir: folder that a relative raster.ros_map path is resolved against (default: cwd).
    Raises ScenarioError("field.path", "why") (without a file name; load_scenario adds it).
    """
    d = _obj(data, "", _REQUIRED_TOP, tuple(_TOP_KEYS))
    if d["format"] != FORMAT_NAME:
        raise ScenarioError("format", f"must be {FORMAT_NAME!r}, got {_short_repr(d['format'])} "
                            "(not a FusionNav scenario file?)")
    version = d["version"]
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ScenarioError("version", f"must be a positive integer, got {_short_repr(version)}")
    if version > FORMAT_VERSION:
        raise ScenarioError("version", f"version {_short_repr(version)} is newer than this FusionNav "
                            f"supports ({FORMAT_VERSION})")
    bounds = _list(d["bounds_m"], "bounds_m")
    if len(bounds) != 4:
        raise ScenarioError("bounds_m", "must be [xmin, ymin, xmax, ymax]")
    obstacles = _obstacles_from_list(_list(d.get("obstacles", []), "obstacles"))
    humans = []
    for i, h in enumerate(_list(d.get("humans", []), "humans")):
        path = f"humans[{i}]"
        _obj(h, path, ("path", "speed_m_s"), ("mode", "radius_m") + _HUMAN_SOCIAL_KEYS)
        humans.append(Human(_points(h["path"], f"{path}.path"), _num(h, "speed_m_s", path),
                            _str(h, "mode", path, "loop"), _num(h, "radius_m", path, 0.25),
                            _str(h, "behaviour", path, "path"),
                            _num(h, "intimate_zone_m", path, INTIMATE_ZONE_M),
                            _num(h, "personal_zone_m", path, PERSONAL_ZONE_M),
                            _group(h.get("group"), f"{path}.group")))
    traps = []
    for i, t in enumerate(_list(d.get("traps", []), "traps")):
        path = f"traps[{i}]"
        _obj(t, path, ("kind", "x_m", "y_m", "heading_deg", "width_m", "depth_m"),
             ("thickness_m",))
        traps.append(TrapPrefab(_str(t, "kind", path), _num(t, "x_m", path), _num(t, "y_m", path),
                                _num(t, "heading_deg", path), _num(t, "width_m", path),
                                _num(t, "depth_m", path), _num(t, "thickness_m", path, 0.1)))
    receivers = []
    for i, r in enumerate(_list(d.get("gps_receivers", []), "gps_receivers")):
        path = f"gps_receivers[{i}]"
        _obj(r, path, ("x_m", "y_m", "height_m"))
        receivers.append(GpsReceiver(_num(r, "x_m", path), _num(r, "y_m", path),
                                     _num(r, "height_m", path)))
    s = _obj(d["start"], "start", ("x_m", "y_m", "heading_deg"))
    start = Pose2D(_num(s, "x_m", "start"), _num(s, "y_m", "start"),
                   math.radians(_num(s, "heading_deg", "start")))
    g = _obj(d["goal"], "goal", ("x_m", "y_m"))
    raster = None
    if d.get("raster") is not None:
        rd = _obj(d["raster"], "raster", ("ros_map",))
        source = _str(rd, "ros_map", "raster")
        resolved = Path(base_dir or ".") / source
        try:
            raster = load_ros_map(resolved)
        except ScenarioError as exc:
            raise ScenarioError("raster.ros_map", str(exc)) from None
        raster.source = source
    sc = Scenario(
        name=_str(d, "name", ""), description=_str(d, "description", "", ""),
        bounds_m=tuple(_finite(v, f"bounds_m[{i}]") for i, v in enumerate(bounds)),
        obstacles=obstacles, humans=humans, traps=traps, gps_receivers=receivers, start=start,
        goal=(_num(g, "x_m", "goal"), _num(g, "y_m", "goal")),
        goal_tolerance_m=_finite(d.get("goal_tolerance_m", 0.3), "goal_tolerance_m"),
        time_limit_s=_finite(d.get("time_limit_s", 120.0), "time_limit_s"),
        raster=raster, nav=_nav_from_dict(d.get("nav", {})),
        sim=_params_from_dict(SimParams, d.get("sim", {}), "sim"),
        method=_str(d, "method", "", "paper"), fusion=_str(d, "fusion", "", "ekf"),
        method_params=_method_params_from_dict(d.get("method_params", {})))
    validate_scenario(sc)
    return sc


def scenario_to_dict(sc: Scenario, *, base_dir: str | os.PathLike | None = None
                     ) -> dict[str, Any]:
    """The JSON object of a (validated) scenario; raster paths are made relative to base_dir."""
    validate_scenario(sc)
    out: dict[str, Any] = {
        "format": FORMAT_NAME, "version": FORMAT_VERSION, "name": sc.name,
        "description": sc.description, "bounds_m": [float(v) for v in sc.bounds_m],
        "obstacles": [_obstacle_to_dict(o) for o in sc.obstacles],
        "humans": [_human_to_dict(h) for h in sc.humans],
        "traps": [{"kind": t.kind, "x_m": t.x_m, "y_m": t.y_m, "heading_deg": t.heading_deg,
                   "width_m": t.width_m, "depth_m": t.depth_m, "thickness_m": t.thickness_m}
                  for t in sc.traps],
        "gps_receivers": [{"x_m": r.x_m, "y_m": r.y_m, "height_m": r.height_m}
                          for r in sc.gps_receivers],
        "start": {"x_m": sc.start.x_m, "y_m": sc.start.y_m,
                  "heading_deg": _to_deg(sc.start.heading_rad)},
        "goal": {"x_m": sc.goal[0], "y_m": sc.goal[1]},
        "goal_tolerance_m": sc.goal_tolerance_m, "time_limit_s": sc.time_limit_s,
        "method": sc.method, "fusion": sc.fusion,
    }
    if sc.raster is not None:
        if sc.raster.path and base_dir is not None:
            ref = os.path.relpath(sc.raster.path, base_dir)
        elif sc.raster.source:
            ref = sc.raster.source
        else:
            raise ScenarioError("raster", "has no map file to refer to (import it from a ROS "
                                "map YAML first)")
        out["raster"] = {"ros_map": Path(ref).as_posix()}
    nav = _nav_to_dict(sc.nav)
    if nav:
        out["nav"] = nav
    sim = _params_to_dict(sc.sim)
    if sim:
        out["sim"] = sim
    method_params = {name: _params_to_dict(params)
                     for name, params in sorted(sc.method_params.items())}
    if method_params:
        out["method_params"] = method_params  # {} for a method's defaults: still named
    return out


_ONE_LINE = json.JSONEncoder(allow_nan=False, separators=(", ", ": "))  # numpy-free, C-fast
_INDENT = "  "


def json_text(value: Any, indent: str = "") -> str:
    """`value` as JSON laid out for reading and diffing: an object one key a line, indented;
    a list holding lists or objects one element a line, each element on its line (an
    obstacle, a human, a receiver); any other list on one line. (json.dumps with an indent
    put every number on a line of its own, and took ~4x as long: Python's encoder.)"""
    if isinstance(value, dict) and value:
        inner = indent + _INDENT
        lines = []
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"JSON object keys must be strings, got {key!r}")
            lines.append(f"{inner}{_ONE_LINE.encode(key)}: {json_text(item, inner)}")
        return "{\n" + ",\n".join(lines) + "\n" + indent + "}"
    if isinstance(value, list) and any(isinstance(item, (list, dict)) for item in value):
        inner = indent + _INDENT
        return ("[\n" + ",\n".join(inner + _ONE_LINE.encode(item) for item in value) + "\n"
                + indent + "]")
    return _ONE_LINE.encode(value)


MAX_JSON_DEPTH = 32  # a scenario nests 5 levels deep; anything deeper is not a scenario


def _json_depth_exceeds(data: Any, limit: int) -> bool:
    """Does parsed JSON `data` nest lists/objects deeper than `limit`? Level by level (no
    recursion limit), each level's containers gathered by one comprehension a container."""
    level = [data] if type(data) in (list, dict) else []
    depth = 1
    while level:
        if depth > limit:
            return True
        below: list[Any] = []
        for value in level:
            below += [child for child in (value.values() if type(value) is dict else value)
                      if type(child) in (list, dict)]
        level = below
        depth += 1
    return False


def read_json_file(path: str | os.PathLike) -> Any:
    """Parse a JSON file; ScenarioError("file: why") when it is unreadable, malformed or nested
    absurdly deep (json would raise RecursionError past ~1000 levels; 32 is plenty)."""
    path = Path(path)
    name = path.name
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("", "file not found", name) from None
    except IsADirectoryError:
        raise ScenarioError("", "is a folder, not a file", name) from None
    except OSError as exc:
        raise ScenarioError("", f"cannot read: {exc.strerror or exc}", name) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError("", f"not UTF-8 text (byte {exc.start})", name) from None
    except ValueError:  # an embedded NUL byte in the name
        raise ScenarioError("", "not a usable file name", name) from None
    try:
        data = loads_in_pieces(text)  # json.loads; other threads run between list elements
    except json.JSONDecodeError as exc:
        raise ScenarioError("", f"invalid JSON at line {exc.lineno}, column {exc.colno}: "
                            f"{exc.msg}", name) from None
    except RecursionError:
        raise ScenarioError("", f"JSON nested deeper than {MAX_JSON_DEPTH} levels",
                            name) from None
    if _json_depth_exceeds(data, MAX_JSON_DEPTH):
        raise ScenarioError("", f"JSON nested deeper than {MAX_JSON_DEPTH} levels", name)
    return data


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read, parse and validate a scenario JSON file. Errors: ScenarioError "file: field: why"."""
    path = Path(path)
    data = read_json_file(path)
    try:
        return scenario_from_dict(data, base_dir=path.parent)
    except ScenarioError as exc:
        raise exc.in_file(path.name) from None


def save_scenario(sc: Scenario, path: str | os.PathLike) -> None:
    """Validate and write atomically: a temp file in the same folder, then os.replace."""
    path = Path(path)
    try:
        data = scenario_to_dict(sc, base_dir=path.parent.resolve())
    except ScenarioError as exc:
        raise exc.in_file(path.name) from None
    text = json_text(data) + "\n"
    with atomic_write(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    if sc.raster is not None and sc.raster.path:
        sc.raster.source = data["raster"]["ros_map"]
