"""Map editor: tools (select/move, draw, place, drag markers) and undoable edit commands.

Every edit is a QUndoCommand on one QUndoStack (PySide6.QtGui); redo/undo change the
controller's scenario in place and call `controller.notify_scenario_edited()`, which resets the
run and redraws the map. Edits are refused while the run is running (the controller's
`can_edit`); an edit of a paused/finished run resets it to idle.

Object references are tuples: ("obstacles", i), ("humans", i), ("traps", i),
("gps_receivers", i), ("start",), ("goal",), ("waypoint", human_i, waypoint_i).
The mouse handlers work in world metres, so tests drive `press/drag/release/click` directly.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand, QUndoStack

from app.map_shapes import outlines_of
from nav.types import Pose2D

TOOLS = ("select", "wall", "box", "polygon", "circle", "human", "human_path", "trap_U",
         "trap_box", "trap_V", "gps", "start", "goal")
LISTS = ("obstacles", "humans", "traps", "gps_receivers")
PICK_TOLERANCE_M = 0.2  # a click this close to a marker or outline picks it
MIN_SIZE_M = 0.05  # drags shorter than this do not create a shape
DEFAULT_WALL_THICKNESS_M = 0.1
DEFAULT_TRAP = {"width_m": 2.0, "depth_m": 1.6, "thickness_m": 0.1}
DEFAULT_HUMAN_SPEED_M_S = 0.5
DEFAULT_GPS_HEIGHT_M = 2.5
ROTATE_STEP_DEG = 15.0
ROTATABLE = ("obstacles", "traps", "humans", "start")  # what a Shift+drag can turn
DUPLICATE_VERTEX_M = MIN_SIZE_M  # a polygon vertex this close to the previous one is a repeat
# How each tool is used: the toolbar tooltips and the status-bar hint say this.
TOOL_HINTS = {
    "select": "click an object to select it (Delete removes it), drag to move it, Shift+drag to "
              "rotate it (the start pose: Shift+drag points its heading); drag empty floor to pan",
    "wall": "drag from one end of the wall to the other",
    "box": "drag from one corner of the box to the opposite corner",
    "polygon": "click each vertex; double-click the last one or press Return to finish "
               "(choosing another tool drops it)",
    "circle": "press at the centre and drag out the radius",
    "human": "click where a standing human is placed; then give it a path with Human path",
    "human_path": "select a human (Select tool), then click here to add waypoints it walks "
                  "(back and forth, or in a loop)",
    "trap_U": "click where the U-shaped trap's centre goes (Shift+drag with Select turns it)",
    "trap_box": "click where the box canyon's centre goes (Shift+drag with Select turns it)",
    "trap_V": "click where the V trap's centre goes (Shift+drag with Select turns it)",
    "gps": "click where a ceiling GPS receiver is placed (height 2.5 m)",
    "start": "click the robot's start position (Shift+drag with Select sets its heading)",
    "goal": "click where the goal goes (with Select, drag it)",
}


class EditError(ValueError):
    """An edit that cannot be made (nothing selected, run in progress, bad value)."""


# -- pure geometry of edits ---------------------------------------------------------------
def translated(obj: Any, dx_m: float, dy_m: float) -> Any:
    """A copy of a scenario object moved by (dx, dy) metres."""
    if hasattr(obj, "points"):
        return dataclasses.replace(obj, points=[(x + dx_m, y + dy_m) for x, y in obj.points])
    if hasattr(obj, "x0_m"):
        return dataclasses.replace(obj, x0_m=obj.x0_m + dx_m, y0_m=obj.y0_m + dy_m,
                                   x1_m=obj.x1_m + dx_m, y1_m=obj.y1_m + dy_m)
    if hasattr(obj, "path"):
        return dataclasses.replace(obj, path=[(x + dx_m, y + dy_m) for x, y in obj.path])
    if isinstance(obj, Pose2D):
        return Pose2D(obj.x_m + dx_m, obj.y_m + dy_m, obj.heading_rad)
    if isinstance(obj, tuple):
        return (obj[0] + dx_m, obj[1] + dy_m)
    return dataclasses.replace(obj, x_m=obj.x_m + dx_m, y_m=obj.y_m + dy_m)


def _rotate_pts(pts: list[tuple[float, float]], cx: float, cy: float,
                angle_rad: float) -> list[tuple[float, float]]:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return [(cx + c * (x - cx) - s * (y - cy), cy + s * (x - cx) + c * (y - cy)) for x, y in pts]


def centre_of(obj: Any) -> tuple[float, float]:
    """Centre used for rotation: vertex mean, wall midpoint, path start, or (x, y)."""
    if hasattr(obj, "points"):
        arr = np.asarray(obj.points, dtype=float)
        return float(arr[:, 0].mean()), float(arr[:, 1].mean())
    if hasattr(obj, "x0_m"):
        return 0.5 * (obj.x0_m + obj.x1_m), 0.5 * (obj.y0_m + obj.y1_m)
    if hasattr(obj, "path"):
        return float(obj.path[0][0]), float(obj.path[0][1])
    return float(obj.x_m), float(obj.y_m)


def rotated(obj: Any, angle_rad: float) -> Any:
    """A copy of a scenario object rotated CCW by angle_rad about its centre."""
    cx, cy = centre_of(obj)
    if hasattr(obj, "points"):
        return dataclasses.replace(obj, points=_rotate_pts(list(obj.points), cx, cy, angle_rad))
    if hasattr(obj, "x0_m"):
        (x0, y0), (x1, y1) = _rotate_pts([(obj.x0_m, obj.y0_m), (obj.x1_m, obj.y1_m)], cx, cy,
                                         angle_rad)
        return dataclasses.replace(obj, x0_m=x0, y0_m=y0, x1_m=x1, y1_m=y1)
    if hasattr(obj, "heading_deg"):
        return dataclasses.replace(obj, heading_deg=(obj.heading_deg + math.degrees(angle_rad)
                                                     + 180.0) % 360.0 - 180.0)
    if hasattr(obj, "path"):
        return dataclasses.replace(obj, path=_rotate_pts(list(obj.path), cx, cy, angle_rad))
    if isinstance(obj, Pose2D):
        heading = (obj.heading_rad + angle_rad + math.pi) % (2 * math.pi) - math.pi
        return Pose2D(obj.x_m, obj.y_m, heading)
    return obj  # circles and receivers look the same rotated


def _point_in_polygon(x: float, y: float, poly: np.ndarray) -> bool:
    """Even-odd rule; poly (N, 2), closed or not."""
    inside = False
    n = poly.shape[0]
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            t = (y - y1) / (y2 - y1)
            if x < x1 + t * (x2 - x1):
                inside = not inside
    return inside


def _distance_to_polyline(x: float, y: float, poly: np.ndarray) -> float:
    a, b = poly[:-1], poly[1:]
    ab = b - a
    denom = np.maximum((ab ** 2).sum(axis=1), 1e-12)
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / denom, 0.0, 1.0)
    px, py = a[:, 0] + t * ab[:, 0], a[:, 1] + t * ab[:, 1]
    return float(np.min(np.hypot(px - x, py - y))) if poly.shape[0] > 1 else math.inf


def cleaned_polygon(points: list[tuple[float, float]],
                    min_gap_m: float = DUPLICATE_VERTEX_M) -> list[tuple[float, float]]:
    """The vertices without repeats: a vertex within `min_gap_m` of the one kept before it is
    dropped (a double-click lands twice on its vertex), and so is a last vertex on the first."""
    kept: list[tuple[float, float]] = []
    for x, y in points:
        if kept and math.hypot(x - kept[-1][0], y - kept[-1][1]) < min_gap_m:
            continue
        kept.append((float(x), float(y)))
    while len(kept) > 1 and math.hypot(kept[-1][0] - kept[0][0],
                                       kept[-1][1] - kept[0][1]) < min_gap_m:
        kept.pop()
    return kept


def hits_shape(obj: Any, x: float, y: float, tolerance_m: float) -> bool:
    """True when (x, y) is inside one of the object's outlines or within tolerance of it."""
    for outline in outlines_of(obj):
        if outline.shape[0] >= 3 and _point_in_polygon(x, y, outline):
            return True
        if _distance_to_polyline(x, y, outline) <= tolerance_m:
            return True
    return False


# -- undo commands ------------------------------------------------------------------------
class _EditCommand(QUndoCommand):
    def __init__(self, editor: MapEditor, text: str) -> None:
        super().__init__(text)
        self.editor = editor

    def _list(self, name: str) -> list[Any]:
        return getattr(self.editor.scenario, name)

    def _changed(self) -> None:
        self.editor._after_change()


class InsertCommand(_EditCommand):
    """Add `obj` to scenario.<list_name> at `index` (append when None)."""

    def __init__(self, editor: MapEditor, list_name: str, obj: Any, index: int | None = None,
                 text: str = "") -> None:
        super().__init__(editor, text or f"add {type(obj).__name__}")
        self.list_name, self.obj = list_name, obj
        self.index = len(self._list(list_name)) if index is None else index

    def redo(self) -> None:
        self._list(self.list_name).insert(self.index, self.obj)
        self.editor.selection = (self.list_name, self.index)
        self._changed()

    def undo(self) -> None:
        del self._list(self.list_name)[self.index]
        self.editor.selection = None
        self._changed()


class RemoveCommand(_EditCommand):
    def __init__(self, editor: MapEditor, list_name: str, index: int) -> None:
        obj = getattr(editor.scenario, list_name)[index]
        super().__init__(editor, f"delete {type(obj).__name__}")
        self.list_name, self.index, self.obj = list_name, index, obj

    def redo(self) -> None:
        del self._list(self.list_name)[self.index]
        self.editor.selection = None
        self._changed()

    def undo(self) -> None:
        self._list(self.list_name).insert(self.index, self.obj)
        self.editor.selection = (self.list_name, self.index)
        self._changed()


class ReplaceCommand(_EditCommand):
    """Replace scenario.<list_name>[index] (move, rotate, path edit)."""

    def __init__(self, editor: MapEditor, list_name: str, index: int, new: Any, text: str) -> None:
        super().__init__(editor, text)
        self.list_name, self.index = list_name, index
        self.old = self._list(list_name)[index]
        self.new = new

    def redo(self) -> None:
        self._list(self.list_name)[self.index] = self.new
        self._changed()

    def undo(self) -> None:
        self._list(self.list_name)[self.index] = self.old
        self._changed()


class SetAttributeCommand(_EditCommand):
    """Set scenario.<attr> (start pose, goal, raster layer)."""

    def __init__(self, editor: MapEditor, attr: str, new: Any, text: str) -> None:
        super().__init__(editor, text)
        self.attr, self.new = attr, new
        self.old = getattr(editor.scenario, attr)

    def redo(self) -> None:
        setattr(self.editor.scenario, self.attr, self.new)
        self._changed()

    def undo(self) -> None:
        setattr(self.editor.scenario, self.attr, self.old)
        self._changed()


# -- the editor ---------------------------------------------------------------------------
class MapEditor(QObject):
    """Tools and edits on the controller's scenario; `undo_stack` holds every edit."""

    sigToolChanged = Signal(str)
    sigSelectionChanged = Signal(object)
    sigMessage = Signal(str)

    def __init__(self, controller: Any, view: Any = None, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.controller = controller
        self.view = view
        self.undo_stack = QUndoStack(self)
        # The unsaved-changes state is the stack's: undoing back to the saved edit is clean.
        self.undo_stack.cleanChanged.connect(
            lambda clean: self.controller.set_undo_stack_clean(bool(clean)))
        self.tool = "select"
        self._selection: tuple | None = None
        self._press_xy: tuple[float, float] | None = None
        self._drag_ref: tuple | None = None
        self._drag_original: Any = None
        self._drag_rotates = False  # a Shift+drag turns the picked item about its centre
        self._polygon_pts: list[tuple[float, float]] = []
        self._suspend_change = False
        if view is not None:
            view.view_box.handler = self

    @property
    def scenario(self) -> Any:
        return self.controller.scenario

    # -- selection & tools -----------------------------------------------------------------
    @property
    def selection(self) -> tuple | None:
        return self._selection

    @selection.setter
    def selection(self, ref: tuple | None) -> None:
        self._selection = ref
        self._show_selection()
        self.sigSelectionChanged.emit(ref)

    def set_tool(self, tool: str) -> None:
        if tool not in TOOLS:
            raise EditError(f"tool: unknown tool {tool!r} (choose from {', '.join(TOOLS)})")
        self.tool = tool
        self._polygon_pts = []
        self._preview([])
        self.sigToolChanged.emit(tool)
        self.sigMessage.emit(TOOL_HINTS[tool])

    def get(self, ref: tuple) -> Any:
        """The scenario object a reference names."""
        if ref[0] in LISTS:
            return getattr(self.scenario, ref[0])[ref[1]]
        if ref[0] == "start":
            return self.scenario.start
        if ref[0] == "goal":
            return tuple(self.scenario.goal)
        if ref[0] == "waypoint":
            return tuple(self.scenario.humans[ref[1]].path[ref[2]])
        raise EditError(f"reference: unknown {ref!r}")

    def pick(self, x_m: float, y_m: float, tolerance_m: float = PICK_TOLERANCE_M) -> tuple | None:
        """The topmost object at (x, y): markers first, then humans, traps, obstacles."""
        s = self.scenario
        if s is None:
            return None
        if math.hypot(s.start.x_m - x_m, s.start.y_m - y_m) <= max(tolerance_m, 0.25):
            return ("start",)
        if math.hypot(s.goal[0] - x_m, s.goal[1] - y_m) <= max(tolerance_m, 0.25):
            return ("goal",)
        for i, g in enumerate(s.gps_receivers):
            if math.hypot(g.x_m - x_m, g.y_m - y_m) <= max(tolerance_m, 0.2):
                return ("gps_receivers", i)
        sel = self._selection
        if sel is not None and sel[0] == "humans" and sel[1] < len(s.humans):
            for j, (wx, wy) in enumerate(s.humans[sel[1]].path):
                if math.hypot(wx - x_m, wy - y_m) <= tolerance_m:
                    return ("waypoint", sel[1], j)
        for i, h in enumerate(s.humans):
            hx, hy = h.position_at(0.0)
            if math.hypot(hx - x_m, hy - y_m) <= h.radius_m + tolerance_m:
                return ("humans", i)
        for name in ("traps", "obstacles"):
            items = getattr(s, name)
            for i in range(len(items) - 1, -1, -1):
                if hits_shape(items[i], x_m, y_m, tolerance_m):
                    return (name, i)
        return None

    # -- edits (each one undoable) ---------------------------------------------------------
    def _check_can_edit(self) -> None:
        if self.scenario is None:
            raise EditError("edit: no scenario loaded")
        if not self.controller.can_edit:
            raise EditError("edit: pause or reset the run before editing the map")

    def _push(self, command: QUndoCommand) -> None:
        self._check_can_edit()
        self.undo_stack.push(command)

    def add(self, list_name: str, obj: Any) -> tuple:
        """Add an obstacle / human / trap / GPS receiver; returns its reference."""
        if list_name not in LISTS:
            raise EditError(f"list: must be one of {', '.join(LISTS)}, got {list_name!r}")
        self._push(InsertCommand(self, list_name, obj))
        return (list_name, len(getattr(self.scenario, list_name)) - 1)

    def delete(self, ref: tuple | None = None) -> None:
        ref = ref if ref is not None else self._selection
        if ref is None:
            raise EditError("delete: nothing selected")
        if ref[0] == "waypoint":
            human = self.scenario.humans[ref[1]]
            if len(human.path) <= 1:
                raise EditError("delete: a human needs at least one waypoint")
            path = [p for j, p in enumerate(human.path) if j != ref[2]]
            mode = human.mode if len(path) > 1 else "stand"
            self._push(ReplaceCommand(self, "humans", ref[1],
                                      dataclasses.replace(human, path=path, mode=mode),
                                      "delete waypoint"))
            return
        if ref[0] not in LISTS:
            raise EditError(f"delete: {ref[0]} cannot be deleted")
        self._push(RemoveCommand(self, ref[0], ref[1]))

    def move(self, ref: tuple, dx_m: float, dy_m: float) -> None:
        if not (math.isfinite(dx_m) and math.isfinite(dy_m)):
            raise EditError(f"move: offsets must be finite, got ({dx_m!r}, {dy_m!r})")
        if ref[0] in LISTS:
            obj = self.get(ref)
            self._push(ReplaceCommand(self, ref[0], ref[1], translated(obj, dx_m, dy_m),
                                      f"move {type(obj).__name__}"))
        elif ref[0] == "start":
            self._push(SetAttributeCommand(self, "start", translated(self.scenario.start, dx_m,
                                                                      dy_m), "move start"))
        elif ref[0] == "goal":
            self._push(SetAttributeCommand(self, "goal", translated(tuple(self.scenario.goal),
                                                                     dx_m, dy_m), "move goal"))
        elif ref[0] == "waypoint":
            human = self.scenario.humans[ref[1]]
            path = list(human.path)
            path[ref[2]] = (path[ref[2]][0] + dx_m, path[ref[2]][1] + dy_m)
            self._push(ReplaceCommand(self, "humans", ref[1],
                                      dataclasses.replace(human, path=path), "move waypoint"))
        else:
            raise EditError(f"move: unknown reference {ref!r}")

    def rotate(self, ref: tuple | None = None, angle_deg: float = ROTATE_STEP_DEG) -> None:
        ref = ref if ref is not None else self._selection
        if ref is None:
            raise EditError("rotate: nothing selected")
        if not math.isfinite(angle_deg):
            raise EditError(f"rotate: angle must be finite, got {angle_deg!r}")
        angle = math.radians(angle_deg)
        if ref[0] in LISTS:
            obj = self.get(ref)
            self._push(ReplaceCommand(self, ref[0], ref[1], rotated(obj, angle),
                                      f"rotate {type(obj).__name__}"))
        elif ref[0] == "start":
            self._push(SetAttributeCommand(self, "start", rotated(self.scenario.start, angle),
                                           "rotate start"))
        else:
            raise EditError(f"rotate: {ref[0]} cannot be rotated")

    def set_start(self, x_m: float, y_m: float, heading_rad: float | None = None) -> None:
        heading = self.scenario.start.heading_rad if heading_rad is None else heading_rad
        self._push(SetAttributeCommand(self, "start", Pose2D(float(x_m), float(y_m),
                                                             float(heading)), "set start"))

    def set_goal(self, x_m: float, y_m: float) -> None:
        self._push(SetAttributeCommand(self, "goal", (float(x_m), float(y_m)), "set goal"))

    def set_raster(self, raster: Any) -> None:
        """Import a ROS map as the scenario's raster layer (undoable)."""
        self._push(SetAttributeCommand(self, "raster", raster, "import ROS map"))

    def set_human(self, human_index: int, **fields: Any) -> None:
        """Edit a human's behaviour, speed, mode, zones or group (one undoable step); the new
        human is validated first, so a bad value changes nothing (EditError names it)."""
        from sim.scenario import ScenarioError, validate_scenario

        human = self.scenario.humans[human_index]
        try:
            new = dataclasses.replace(human, **fields)
            trial = copy.copy(self.scenario)  # shallow: only its humans list is replaced
            trial.humans = list(self.scenario.humans)
            trial.humans[human_index] = new
            validate_scenario(trial)
        except (TypeError, ScenarioError) as exc:
            raise EditError(str(exc)) from None
        if new != human:
            self._push(ReplaceCommand(self, "humans", human_index, new, "edit human"))

    def add_waypoint(self, human_index: int, x_m: float, y_m: float) -> None:
        human = self.scenario.humans[human_index]
        path = list(human.path) + [(float(x_m), float(y_m))]
        mode = "pingpong" if human.mode == "stand" else human.mode
        self._push(ReplaceCommand(self, "humans", human_index,
                                  dataclasses.replace(human, path=path, mode=mode),
                                  "add waypoint"))

    def undo(self) -> None:
        if self.controller.can_edit:
            self.undo_stack.undo()

    def redo(self) -> None:
        if self.controller.can_edit:
            self.undo_stack.redo()

    # -- mouse (world coordinates) ---------------------------------------------------------
    def click(self, x_m: float, y_m: float, double: bool = False) -> bool:
        """A click with the current tool. True when the editor used it."""
        tool = self.tool
        if self.scenario is None:
            return False
        if tool == "select":
            self.selection = self.pick(x_m, y_m)
            return True
        if not self.controller.can_edit:
            self.sigMessage.emit("pause or reset the run before editing the map")
            return False
        from sim.scenario import GpsReceiver, Human, TrapPrefab

        if tool == "polygon":
            if double and len(self._polygon_pts) >= 3:
                return self.finish_polygon()
            self._polygon_pts.append((x_m, y_m))
            self._preview([np.array(self._polygon_pts + self._polygon_pts[:1])])
            return True
        if tool == "human":
            self.add("humans", Human(path=[(x_m, y_m)], speed_m_s=DEFAULT_HUMAN_SPEED_M_S,
                                     mode="stand", radius_m=self.scenario.sim.human_radius_m))
        elif tool == "human_path":
            sel = self._selection
            if sel is None or sel[0] != "humans":
                self.sigMessage.emit("select a human first, then click its waypoints")
                return False
            self.add_waypoint(sel[1], x_m, y_m)
        elif tool.startswith("trap_"):
            self.add("traps", TrapPrefab(kind=tool[5:], x_m=x_m, y_m=y_m, heading_deg=0.0,
                                         **DEFAULT_TRAP))
        elif tool == "gps":
            self.add("gps_receivers", GpsReceiver(x_m, y_m, DEFAULT_GPS_HEIGHT_M))
        elif tool == "start":
            self.set_start(x_m, y_m)
        elif tool == "goal":
            self.set_goal(x_m, y_m)
        else:
            return False
        return True

    def finish_polygon(self) -> bool:
        """Return / double-click: add the polygon drawn so far (repeated vertices removed);
        refused with a message when it is still not a simple polygon. With another tool, or no
        vertex yet, there is nothing to finish and nothing is said."""
        from sim.scenario import PolygonObstacle, polygon_is_simple

        if self.tool != "polygon" or not self._polygon_pts:
            return False
        pts = cleaned_polygon(self._polygon_pts)
        self._polygon_pts = []
        self._preview([])
        if len(pts) < 3:
            self.sigMessage.emit("polygon: needs at least 3 distinct vertices; draw it again")
            return False
        if not polygon_is_simple(pts):
            self.sigMessage.emit("polygon: its edges cross (or it has no area); draw it again")
            return False
        self.add("obstacles", PolygonObstacle(points=pts))
        return True

    def press(self, x_m: float, y_m: float, rotate: bool = False) -> bool:
        """Start of a left-button drag. True when the editor takes the drag (else: pan).

        rotate (Shift held, select tool): the drag turns the picked obstacle, trap, human path or
        start pose about its centre by the angle the pointer sweeps around that centre.
        """
        if self.scenario is None:
            return False
        self._press_xy = (x_m, y_m)
        if self.tool == "select":
            ref = self.pick(x_m, y_m)
            if ref is None or not self.controller.can_edit:
                self._press_xy = None
                return False
            self.selection = ref if ref[0] != "waypoint" else self._selection
            self._drag_ref = ref
            self._drag_original = copy.deepcopy(self.get(ref))
            self._drag_rotates = rotate and ref[0] in ROTATABLE
            if self.view is not None and ref[0] in ("obstacles", "traps"):
                self.view.begin_drag(ref)
            return True
        return self.tool in ("wall", "box", "circle") and self.controller.can_edit

    def drag(self, x_m: float, y_m: float) -> None:
        """Mouse moved during a drag: preview the result (only the dragged item is redrawn)."""
        if self._press_xy is None:
            return
        x0, y0 = self._press_xy
        if self.tool == "select" and self._drag_ref is not None and self._drag_rotates:
            turned = rotated(self._drag_original, self._swept_angle_rad(x0, y0, x_m, y_m))
            self._preview(outlines_of(turned) if self._drag_ref[0] in ("obstacles", "traps")
                          else self._heading_marker(turned))
            return
        if self.tool == "select" and self._drag_ref is not None:
            ref = self._drag_ref
            if ref[0] in ("obstacles", "traps") and self.view is not None:
                self.view.update_drag(outlines_of(translated(self._drag_original, x_m - x0,
                                                             y_m - y0)))
            else:
                self._preview([np.array([[x_m - 0.15, y_m], [x_m + 0.15, y_m], [np.nan, np.nan],
                                         [x_m, y_m - 0.15], [x_m, y_m + 0.15]])])
            return
        shape = self._shape_from_drag(x0, y0, x_m, y_m)
        self._preview(outlines_of(shape) if shape is not None else [])

    def release(self, x_m: float, y_m: float) -> bool:
        """End of a drag: one undoable command for the whole drag."""
        if self._press_xy is None:
            return False
        x0, y0 = self._press_xy
        self._press_xy = None
        self._preview([])
        if self.tool == "select" and self._drag_ref is not None:
            ref = self._drag_ref
            self._drag_ref = None
            if self.view is not None:
                self.view.end_drag()
            if self._drag_rotates:
                self._drag_rotates = False
                angle = self._swept_angle_rad(x0, y0, x_m, y_m)
                if abs(angle) > 1e-9:
                    self.rotate(ref, angle_deg=math.degrees(angle))
            elif math.hypot(x_m - x0, y_m - y0) > 1e-9:
                self.move(ref, x_m - x0, y_m - y0)
            return True
        shape = self._shape_from_drag(x0, y0, x_m, y_m)
        if shape is None:
            return False
        self.add("obstacles", shape)
        return True

    def _swept_angle_rad(self, x0: float, y0: float, x_m: float, y_m: float) -> float:
        """CCW turn for a rotating drag: the angle the pointer swept about the item's centre
        since the press; for the start pose, the turn that points its heading at the pointer
        (the press lands on the marker itself, too near the centre to measure a sweep)."""
        original = self._drag_original
        cx, cy = centre_of(original)
        if math.hypot(x_m - cx, y_m - cy) < 1e-9:
            return 0.0  # on the centre itself: no defined direction
        if isinstance(original, Pose2D):
            swept = math.atan2(y_m - cy, x_m - cx) - original.heading_rad
        elif math.hypot(x0 - cx, y0 - cy) < 1e-9:
            return 0.0
        else:
            swept = math.atan2(y_m - cy, x_m - cx) - math.atan2(y0 - cy, x0 - cx)
        return math.remainder(swept, 2.0 * math.pi)

    @staticmethod
    def _heading_marker(obj: Any) -> list[np.ndarray]:
        """Preview of a rotated start pose or human path: the path, or a 0.5 m heading arrow."""
        if isinstance(obj, Pose2D):
            tip = (obj.x_m + 0.5 * math.cos(obj.heading_rad),
                   obj.y_m + 0.5 * math.sin(obj.heading_rad))
            return [np.array([[obj.x_m, obj.y_m], tip])]
        return [np.asarray(obj.path, dtype=float).reshape(-1, 2)]

    def _shape_from_drag(self, x0: float, y0: float, x1: float, y1: float) -> Any:
        from sim.scenario import CircleObstacle, PolygonObstacle, WallObstacle

        size = math.hypot(x1 - x0, y1 - y0)
        if size < MIN_SIZE_M:
            return None
        if self.tool == "wall":
            return WallObstacle(x0, y0, x1, y1, DEFAULT_WALL_THICKNESS_M)
        if self.tool == "circle":
            return CircleObstacle(x0, y0, size)
        if self.tool == "box":
            if abs(x1 - x0) < MIN_SIZE_M or abs(y1 - y0) < MIN_SIZE_M:
                return None
            return PolygonObstacle(points=[(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        return None

    # Called by MapViewBox with pyqtgraph mouse events.
    def mouse_click(self, ev: Any, xy: tuple[float, float]) -> bool:
        from PySide6.QtCore import Qt

        if ev.button() != Qt.MouseButton.LeftButton:
            return False
        return self._guard(self.click, xy[0], xy[1], bool(ev.double()))

    def mouse_double_click(self, ev: Any, xy: tuple[float, float]) -> bool:
        from PySide6.QtCore import Qt

        if ev.button() != Qt.MouseButton.LeftButton:
            return False
        return self._guard(self.click, xy[0], xy[1], True)

    def mouse_drag(self, ev: Any, xy: tuple[float, float]) -> bool:
        from PySide6.QtCore import Qt

        if ev.isStart():
            start = ev.buttonDownScenePos()
            p = self.view.view_box.mapSceneToView(start) if self.view is not None else None
            sx, sy = (p.x(), p.y()) if p is not None else xy
            shift = bool(ev.modifiers() & Qt.KeyboardModifier.ShiftModifier)
            return bool(self._guard(self.press, sx, sy, shift))
        if self._press_xy is None:
            return False
        if ev.isFinish():
            self._guard(self.release, xy[0], xy[1])
        else:
            self.drag(xy[0], xy[1])
        return True

    def _guard(self, fn: Any, *args: Any) -> Any:
        """Run a mouse action; an EditError becomes a message, never a traceback."""
        try:
            return fn(*args)
        except EditError as exc:
            self.sigMessage.emit(str(exc))
            return False

    # -- feedback --------------------------------------------------------------------------
    def _preview(self, shapes: list[np.ndarray]) -> None:
        if self.view is not None:
            self.view.update_drag(shapes)

    def _show_selection(self) -> None:
        if self.view is None:
            return
        ref = self._selection
        shapes: list[np.ndarray] = []
        try:
            if ref is not None and ref[0] in ("obstacles", "traps"):
                shapes = outlines_of(self.get(ref))
            elif ref is not None and ref[0] == "humans":
                human = self.get(ref)
                shapes = [np.asarray(human.path, dtype=float).reshape(-1, 2)]
                from app.map_shapes import circle_points

                hx, hy = human.position_at(0.0)
                shapes.append(circle_points(hx, hy, human.radius_m + 0.05))
                # Hall's zones around the body: the intimate and the personal ring
                for zone_m in (human.intimate_zone_m, human.personal_zone_m):
                    shapes.append(circle_points(hx, hy, human.radius_m + zone_m))
            elif ref is not None:
                from app.map_shapes import circle_points

                obj = self.get(ref)
                x, y = (obj.x_m, obj.y_m) if hasattr(obj, "x_m") else obj[:2]
                shapes = [circle_points(x, y, 0.3)]
        except (IndexError, AttributeError):
            shapes = []
        self.view.set_selection(shapes)

    def _after_change(self) -> None:
        sel = self._selection
        if sel is not None and sel[0] in LISTS and sel[1] >= len(getattr(self.scenario, sel[0])):
            self._selection = None
        self.controller.notify_scenario_edited(on_undo_stack=True)
        self._show_selection()
