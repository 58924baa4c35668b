"""File actions: new / open / save / save-as, unsaved-changes prompt, autosaved recovery copy,
ROS map import, CSV and PNG export.

Every question to the user goes through an injectable `Dialogs` object (app/dialogs.py), so
tests answer with a `ScriptedDialogs` instead of a modal box. Errors are reported through the
controller's sigError (the main window shows them in the status bar and, in normal use, a
message box) and change nothing: a malformed file keeps the old scenario.

With `background=True` (the File menu's actions) the slow part of an action (reading, parsing
and checking a file; writing one) runs in the `FileJobs` worker thread and the rest (adopting
the scenario, the messages) when it ends, in the GUI thread; the main window takes no edits
meanwhile. Without it (closing the window, scripts, most tests) an action is done when it
returns.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

from PySide6.QtCore import QObject, QTimer, Signal

from app.dialogs import ANSWER_DISCARD, ANSWER_SAVE, Dialogs
from app.file_jobs import FileJobs
from app.resources import documents_dir, is_shipped, recovery_path, scenarios_dir
from app.timeline_store import TRACE_COLUMNS

SCENARIO_FILTER = "FusionNav scenario (*.json)"
ROS_MAP_FILTER = "ROS map (*.yaml *.yml)"
CSV_FILTER = "CSV table (*.csv)"
PNG_FILTER = "PNG image (*.png)"
AUTOSAVE_INTERVAL_MS = 30_000  # the recovery copy is rewritten this often while modified
# What loading a file may raise: ScenarioError (a ValueError naming the file and field) for any
# bad content; the others only if a reader misses a case: the message is still one line.
LOAD_ERRORS = (ValueError, OSError, OverflowError, RecursionError, MemoryError)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300] or type(exc).__name__


def scenario_snapshot(scenario: Any) -> Any:
    """A copy of `scenario` whose lists (obstacles, humans, traps, receivers) are its own, the
    objects in them shared: what a write in another thread reads while the editor goes on
    (an edit adds, removes or replaces an object in a list; a drag moves one in place, and
    the recovery copy may then hold it where the drag was)."""
    return dataclasses.replace(scenario, obstacles=list(scenario.obstacles),
                               humans=list(scenario.humans), traps=list(scenario.traps),
                               gps_receivers=list(scenario.gps_receivers))


def _write_recovery(scenario: Any, target: Path) -> str | None:
    """Write the recovery copy; None, or why it was not written (any thread)."""
    from sim.scenario_file import save_scenario

    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        save_scenario(scenario, target)
    except (ValueError, OSError) as exc:  # a half-edited scenario may not validate yet
        return str(exc)
    except Exception as exc:  # noqa: BLE001 - an edit raced the write: say so, try again later
        return f"{type(exc).__name__}: {exc}"
    return None


@dataclasses.dataclass(frozen=True)
class _Prepared:
    """A scenario read in the file thread, with its session and obstacle batch built there."""

    scenario: Any
    session: Any  # app.controller.PreparedSession
    batch: Any  # app.map_shapes.StaticBatch, or None without a map view


class FileActions(QObject):
    """File menu behaviour for one controller + editor (+ map view for PNG export)."""

    sigPathChanged = Signal(str)  # "" = unsaved new scenario
    sigMessage = Signal(str)
    _sigAutosaveSkipped = Signal(str)  # from the autosave thread; delivered in the GUI thread

    def __init__(self, controller: Any, editor: Any, map_view: Any = None,
                 dialogs: Dialogs | None = None, recovery_file: str | Path | None = None,
                 autosave_interval_ms: int = AUTOSAVE_INTERVAL_MS,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.controller = controller
        self.editor = editor
        self.map_view = map_view
        self.dialogs = dialogs if dialogs is not None else Dialogs()
        self.jobs = FileJobs(self.dialogs, self)  # the background=True actions' worker
        self.current_path: Path | None = None
        self.example_source: Path | None = None  # the shipped example an untitled copy came from
        self.last_dir: Path | None = None  # the folder of the last file opened or saved
        self._recovery_file = Path(recovery_file) if recovery_file is not None else None
        # The timer's recovery copy is written in a thread of its own: a 100,000-obstacle world
        # takes over a second to check and write, and the GUI must not stop for it.
        self._autosave_pool: ThreadPoolExecutor | None = None
        self._autosave_in_flight: Future | None = None
        self._sigAutosaveSkipped.connect(self._report_autosave_skipped)
        self._autosave_timer = QTimer(self)
        self._autosave_timer.setInterval(int(autosave_interval_ms))
        self._autosave_timer.timeout.connect(self.autosave_in_background)
        if autosave_interval_ms > 0:
            self._autosave_timer.start()

    # -- helpers ---------------------------------------------------------------------------
    @property
    def recovery_file(self) -> Path:
        return self._recovery_file if self._recovery_file is not None else recovery_path()

    def _error(self, message: str) -> None:
        self.controller.sigError.emit(message)

    def _idle(self, action: str) -> bool:
        """True when no file job runs; else says which one and that `action` waits for it."""
        if not self.jobs.busy:
            return True
        self.sigMessage.emit(f"{action}: {self.jobs.title.lower()} is not finished yet")
        return False

    def _report_failure(self, action: str, exc: BaseException) -> None:
        """A background job's exception, as the synchronous action would report it."""
        text = _one_line(exc)
        if not isinstance(exc, LOAD_ERRORS):  # not a reader's own message: say what it was
            text = f"{type(exc).__name__}: {text}"
        self._error(f"{action}: {text}")

    def set_current_path(self, path: Path | None) -> None:
        self.current_path = path
        if path is not None:
            self.example_source = None
            self.last_dir = Path(path).parent
        self.sigPathChanged.emit(str(path) if path is not None else "")

    def set_opened_path(self, path: str | Path) -> None:
        """The scenario now shown came from `path`: a shipped example (resources/) becomes an
        untitled copy, so Save asks where to keep it instead of overwriting the example."""
        path = Path(path)
        if is_shipped(path):
            self.example_source = path
            self.current_path = None
            self.sigPathChanged.emit("")
            self.sigMessage.emit(f"opened the example {path.name} as an untitled copy: "
                                 f"Save asks where to keep it")
        else:
            self.set_current_path(path)

    def start_dir(self) -> Path:
        """Where a file dialog opens: the last folder used, else the documents folder
        (never the shipped resources/ folder)."""
        if self.last_dir is not None and self.last_dir.is_dir() and not is_shipped(self.last_dir):
            return self.last_dir
        return documents_dir()

    @property
    def display_name(self) -> str:
        if self.current_path is not None:
            return self.current_path.name
        if self.example_source is not None:
            return f"{self.example_source.stem} (copy of the example)"
        scenario = self.controller.scenario
        return getattr(scenario, "name", "untitled") if scenario is not None else "untitled"

    def maybe_discard(self) -> bool:
        """Ask about unsaved changes. True when it is fine to drop the current scenario."""
        if not self.controller.modified:
            return True
        answer = self.dialogs.unsaved_changes(self.display_name)
        if answer == ANSWER_SAVE:
            return self.save()
        return answer == ANSWER_DISCARD

    def _adopt(self, scenario: Any, path: Path | None) -> None:
        self.controller.load_scenario(scenario)
        self.editor.undo_stack.clear()
        self.editor.selection = None
        self.example_source = None
        self.set_current_path(path)

    # -- new / open / save -----------------------------------------------------------------
    def new_scenario(self) -> bool:
        if not self._idle("new") or not self.maybe_discard():
            return False
        from sim.scenario import Scenario

        self._adopt(Scenario(), None)
        return True

    def open_scenario(self, path: str | Path | None = None, background: bool = False) -> bool:
        """Open a scenario JSON; a bad file reports why and keeps the current scenario.
        In the background: True when the file is being read (it is shown when read)."""
        if not self._idle("open") or not self.maybe_discard():
            return False
        if path is None:
            path = self.dialogs.open_path("Open scenario", SCENARIO_FILTER, str(self.start_dir()))
            if path is None:
                return False
        from sim.scenario_file import load_scenario

        path = Path(path)
        if background:
            prepare = self._preparer()
            return self.jobs.start(f"Opening {path.name}", lambda: prepare(load_scenario(path)),
                                   lambda prepared: self._show_opened(prepared, path),
                                   lambda exc: self._report_failure("open", exc))
        try:
            scenario = load_scenario(path)
        except LOAD_ERRORS as exc:  # ScenarioError names the file and field
            self._error(f"open: {_one_line(exc)}")
            return False
        self._show_opened(scenario, path)
        return True

    def _preparer(self) -> Any:
        """In the GUI thread: a function for the file thread that takes a scenario just read
        and builds what showing it takes as well (its session, the map's obstacle batch: ~1 s
        of a 100,000-obstacle world that the GUI need not wait for); `_offered` hands them
        over."""
        build_session = self.controller.session_builder()
        build_batch = self.map_view.batch_builder() if self.map_view is not None else None

        def prepare(scenario: Any) -> Any:
            batch = build_batch(scenario) if build_batch is not None else None
            return _Prepared(scenario, build_session(scenario), batch)

        return prepare

    def _offered(self, loaded: Any) -> Any:
        """The scenario of a `_Prepared` (its session and batch offered to the controller and
        the map, which take them if nothing changed meanwhile), or `loaded` itself."""
        if not isinstance(loaded, _Prepared):
            return loaded
        self.controller.offer_session(loaded.session)
        if loaded.batch is not None:
            self.map_view.offer_static_batch(loaded.scenario.obstacles, loaded.scenario.traps,
                                             loaded.batch)
        return loaded.scenario

    def _show_opened(self, loaded: Any, path: Path) -> None:
        self._adopt(self._offered(loaded), None)
        self.set_opened_path(path)
        if self.current_path is not None:
            self.sigMessage.emit(f"opened {path.name}")

    def open_example(self, background: bool = False) -> bool:
        """File > Open example: the open dialog in the shipped scenarios folder; the example
        opens as an untitled copy."""
        if not self._idle("open example") or not self.maybe_discard():
            return False
        path = self.dialogs.open_path("Open example scenario", SCENARIO_FILTER,
                                      str(scenarios_dir()))
        if path is None:
            return False
        self.controller.modified = False  # already asked: do not ask again
        return self.open_scenario(path, background)

    def save(self, background: bool = False) -> bool:
        """Save to the scenario's file (Save as when it has none). In the background: True
        when the file is being written; a failed write makes the scenario unsaved again."""
        if not self._idle("save"):
            return False
        if self.current_path is None:
            return self.save_as(background=background)
        return self._write(self.current_path, background)

    def save_as(self, path: str | Path | None = None, background: bool = False) -> bool:
        if not self._idle("save as"):
            return False
        if path is None:
            stem = (self.current_path.stem if self.current_path is not None
                    else self.example_source.stem if self.example_source is not None
                    else self.display_name.removesuffix(".json"))
            suggested = str(self.start_dir() / f"{stem}.json")
            path = self.dialogs.save_path("Save scenario as", SCENARIO_FILTER, suggested)
            if path is None:
                return False
        path = Path(path)
        if path.suffix == "":
            path = path.with_suffix(".json")
        return self._write(path, background)

    def _write(self, path: Path, background: bool = False) -> bool:
        from sim.scenario_file import save_scenario

        scenario = self.controller.scenario
        if scenario is None:
            self._error("save: no scenario loaded")
            return False
        if background:
            # what is written is the scenario now: saved (and the undo stack clean) from here,
            # unless the write fails; the window takes no edits until it ends
            snapshot = scenario_snapshot(scenario)
            before = (self.current_path, self.example_source, self.last_dir)
            self._mark_saved(path)
            return self.jobs.start(f"Saving {path.name}", lambda: save_scenario(snapshot, path),
                                   lambda _none: self._saved(path),
                                   lambda exc: self._save_failed(before, exc))
        try:
            save_scenario(scenario, path)  # atomic: temp file + rename
        except (ValueError, OSError) as exc:
            self._error(f"save: {exc}")
            return False
        self._mark_saved(path)
        self._saved(path)
        return True

    def _mark_saved(self, path: Path) -> None:
        self.controller.mark_saved()
        self.editor.undo_stack.setClean()  # undoing from here makes the scenario unsaved again
        self.set_current_path(path)

    def _saved(self, path: Path) -> None:
        if path.resolve() != self.recovery_file.resolve():
            self.discard_recovery()  # the work is safe in a real file now
        self.sigMessage.emit(f"saved {path.name}")

    def _save_failed(self, before: tuple, exc: BaseException) -> None:
        """A background write failed: the scenario is unsaved, with the file (or example) it
        had before."""
        self.current_path, self.example_source, self.last_dir = before
        self.sigPathChanged.emit(str(self.current_path) if self.current_path is not None else "")
        self.controller.modified = True
        self.editor.undo_stack.resetClean()  # no state of the stack is saved now
        self._report_failure("save", exc)

    # -- recovery copy ---------------------------------------------------------------------
    def autosave_now(self) -> Path | None:
        """Write the recovery copy if the scenario has unsaved changes, now (after one being
        written in the background); returns its path."""
        self.wait_for_autosave()
        scenario = self.controller.scenario
        if scenario is None or not self.controller.modified:
            return None
        reason = _write_recovery(scenario, self.recovery_file)
        if reason is not None:
            self.sigMessage.emit(f"autosave skipped: {reason}")
            return None
        return self.recovery_file

    def autosave_in_background(self) -> Future | None:
        """The autosave timer: write the recovery copy of a snapshot of the scenario (its
        lists copied, so an edit meanwhile adds or removes nothing mid-write) in the autosave
        thread, if there are unsaved changes and no copy is being written already. The
        future, or None when nothing was started."""
        scenario = self.controller.scenario
        if (scenario is None or not self.controller.modified
                or (self._autosave_in_flight is not None
                    and not self._autosave_in_flight.done())):
            return None
        if self._autosave_pool is None:
            self._autosave_pool = ThreadPoolExecutor(max_workers=1,
                                                     thread_name_prefix="fusionnav-autosave")
        future = self._autosave_pool.submit(_write_recovery, scenario_snapshot(scenario),
                                            self.recovery_file)
        future.add_done_callback(self._autosave_done)
        self._autosave_in_flight = future
        return future

    def _autosave_done(self, future: Future) -> None:  # the autosave thread
        reason = future.exception() or future.result()
        if reason is not None:
            self._sigAutosaveSkipped.emit(str(reason))

    def _report_autosave_skipped(self, reason: str) -> None:  # the GUI thread
        self.sigMessage.emit(f"autosave skipped: {reason}")

    def wait_for_autosave(self) -> None:
        """Let a recovery copy being written in the background finish."""
        future, self._autosave_in_flight = self._autosave_in_flight, None
        if future is not None:
            future.exception()  # waits; what went wrong is reported by _autosave_done

    def has_recovery(self) -> bool:
        return self.recovery_file.exists()

    def restore_recovery(self, background: bool = False) -> bool:
        """Open the autosaved recovery copy as an unsaved scenario (it keeps no file path)."""
        if not self._idle("restore"):
            return False
        if not self.has_recovery():
            self._error("restore: there is no recovery copy")
            return False
        if not self.maybe_discard():
            return False
        from sim.scenario_file import load_scenario

        source = self.recovery_file
        if background:
            prepare = self._preparer()
            return self.jobs.start("Reading the recovery copy",
                                   lambda: prepare(load_scenario(source)), self._show_restored,
                                   lambda exc: self._report_failure("restore", exc))
        try:
            scenario = load_scenario(source)
        except LOAD_ERRORS as exc:
            self._error(f"restore: {_one_line(exc)}")
            return False
        self._show_restored(scenario)
        return True

    def _show_restored(self, loaded: Any) -> None:
        self._adopt(self._offered(loaded), None)
        self.controller.modified = True  # not saved anywhere yet
        self.sigMessage.emit("restored the recovery copy: save it to keep it")

    def discard_recovery(self) -> None:
        self.wait_for_autosave()  # else a copy being written would appear after this
        try:
            self.recovery_file.unlink()
        except FileNotFoundError:
            pass
        except OSError as exc:
            self.sigMessage.emit(f"recovery copy: {exc}")

    def stop_autosave(self) -> None:
        self._autosave_timer.stop()
        self.wait_for_autosave()
        if self._autosave_pool is not None:
            self._autosave_pool.shutdown(wait=True)
            self._autosave_pool = None

    # -- import / export -------------------------------------------------------------------
    def import_ros_map(self, path: str | Path | None = None, background: bool = False) -> bool:
        """Load a map_server YAML as the scenario's raster layer (one undoable edit)."""
        if not self._idle("import ROS map"):
            return False
        if path is None:
            path = self.dialogs.open_path("Import ROS map", ROS_MAP_FILTER, str(self.start_dir()))
            if path is None:
                return False
        from sim.rosmap import load_ros_map

        path = Path(path)
        if background:  # the image is read and decoded in the worker, set in the GUI thread
            return self.jobs.start(f"Reading the ROS map {path.name}",
                                   lambda: load_ros_map(path),
                                   lambda raster: self._set_raster(raster, path),
                                   lambda exc: self._report_failure("import ROS map", exc))
        try:
            raster = load_ros_map(path)
        except LOAD_ERRORS as exc:
            self._error(f"import ROS map: {_one_line(exc)}")
            return False
        return self._set_raster(raster, path)

    def _set_raster(self, raster: Any, path: Path) -> bool:
        try:
            self.editor.set_raster(raster)
        except LOAD_ERRORS as exc:
            self._error(f"import ROS map: {_one_line(exc)}")
            return False
        self.sigMessage.emit(f"imported ROS map {path.name}")
        return True

    def export_csv(self, path: str | Path | None = None, background: bool = False) -> bool:
        """The run so far, one row per kept step (columns: TRACE_COLUMNS)."""
        if not self._idle("export CSV"):
            return False
        if path is None:
            path = self.dialogs.save_path("Export run as CSV", CSV_FILTER,
                                          str(self.start_dir() / "run.csv"))
            if path is None:
                return False
        path = Path(path)
        trace = self.controller.timeline.trace
        if background:  # a copy: the run may go on while the table is written
            rows = trace.copy()
            return self.jobs.start(f"Writing {path.name}", lambda: _write_trace_csv(rows, path),
                                   lambda _none: self._exported(len(rows), path),
                                   lambda exc: self._report_failure("export CSV", exc))
        try:
            _write_trace_csv(trace, path)
        except OSError as exc:
            self._error(f"export CSV: {exc}")
            return False
        self._exported(len(trace), path)
        return True

    def _exported(self, n_steps: int, path: Path) -> None:
        self.sigMessage.emit(f"exported {n_steps} steps to {path.name}")

    def export_png(self, path: str | Path | None = None, width_px: int = 1600) -> bool:
        if self.map_view is None:
            self._error("export PNG: no map view")
            return False
        if path is None:
            path = self.dialogs.save_path("Export map as PNG", PNG_FILTER,
                                          str(self.start_dir() / "map.png"))
            if path is None:
                return False
        try:
            self.map_view.export_png(str(path), width_px)
        except (OSError, RuntimeError, ValueError) as exc:
            self._error(f"export PNG: {exc}")
            return False
        if not Path(path).exists():
            self._error(f"export PNG: nothing was written to {path}")
            return False
        self.sigMessage.emit(f"exported map to {Path(path).name}")
        return True


def _write_trace_csv(trace: Any, path: Path) -> None:
    """The trace rows as a CSV table with a header row (any thread)."""
    int_cols = {TRACE_COLUMNS.index(c) for c in ("index", "nn_choice", "trap_count",
                                                 "collisions", "collided")}
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(TRACE_COLUMNS)
        for row in trace:
            writer.writerow([_cell(v, i in int_cols) for i, v in enumerate(row)])


def _cell(value: float, as_int: bool) -> str:
    if not math.isfinite(value):
        return "" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return str(int(value)) if as_int else f"{value:.6g}"
