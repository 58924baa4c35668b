"""Training panel: edit the teacher's training set, train the 10-5-8 network, save the weights.

Training runs what `fusionnav train` runs (`nav.train_cli.train_network`: the same defaults,
seed and code path) on a QThread (a TrainingWorker moved to the thread), so the GUI
never freezes: the training callback emits progress through a queued signal and returns False
once Stop has set a thread-safe flag. Saved weights are written atomically
(SteeringNetwork.save) and announced with sigWeightsReady(path) so the next run uses them.
cleanup() (also on close) stops and joins the thread: a QThread destroyed while running aborts
the process.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QObject, Qt, QThread, QTimer, Signal, Slot
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QSplitter,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from app.panels._common import COLOR_SPOD, COLOR_THRESHOLD, make_plot
from app.panels.training_model import TrainingSetModel
from app.resources import documents_dir
from nav.neural import SteeringNetwork, TrainingResult
from nav.params import NetworkParams
from nav.teacher import (
    DEFAULT_TRAINING_SET,
    TrainingSet,
    load_training_set,
    make_training_set,
    write_training_set,
)
from nav.train_cli import DEFAULT_INIT_SEED, train_network

REDRAW_INTERVAL_MS = 250  # the live curve is redrawn at most this often: a busy GUI thread
# holds the GIL and slowed the training thread 10x when every sample was drawn at once
_JOIN_TIMEOUT_MS = 10_000


ROWS_SAMPLED_FOR_WIDTHS = 32


class TrainingWorker(QObject):
    """Runs one training job; lives on a QThread. All signals reach the GUI queued."""

    sigProgress = Signal(int, float)  # epoch, MSE
    sigFinished = Signal(object)  # TrainingResult
    sigFailed = Signal(str)

    def __init__(self, training_set: TrainingSet, epochs: int, learning_rate: float,
                 momentum: float, seed: int, target_mse: float | None = None) -> None:
        super().__init__()
        self._training_set = training_set  # a copy (TrainingSetModel.training_set())
        self._epochs = int(epochs)
        self._learning_rate = float(learning_rate)
        self._momentum = float(momentum)
        self._seed = int(seed)
        self._target_mse = target_mse
        self._stop = threading.Event()  # set from the GUI thread, read on the worker thread

    def request_stop(self) -> None:
        self._stop.set()

    def _callback(self, epoch: int, mse: float) -> bool:
        self.sigProgress.emit(int(epoch), float(mse))
        return not self._stop.is_set()

    @Slot()
    def run(self) -> None:
        try:
            result = train_network(self._training_set, self._epochs, self._learning_rate,
                                   self._momentum, self._seed, callback=self._callback,
                                   target_mse=self._target_mse)
        except (ValueError, FloatingPointError, MemoryError) as exc:
            self.sigFailed.emit(f"training failed: {exc}")
            return
        self.sigFinished.emit(result)


class TrainingPanel(QWidget):
    """Training set editor + trainer.

    Signals: sigWeightsReady(str path) after weights are saved; sigTrainingFinished(object
    TrainingResult); sigError(str).
    """

    sigWeightsReady = Signal(str)
    sigTrainingFinished = Signal(object)
    sigError = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        params = NetworkParams()
        self.result: TrainingResult | None = None
        self.network: SteeringNetwork | None = None
        self._thread: QThread | None = None
        self._worker: TrainingWorker | None = None
        self._epochs_done: list[int] = []
        self._mse: list[float] = []
        self.heldout_accuracy = ""

        self.model = TrainingSetModel(self._initial_training_set())
        self.model.sigEditRejected.connect(self._show_error)
        self.model.dataChanged.connect(self._update_counts)
        self.model.modelReset.connect(self._update_counts)
        self.table = QTableView()
        self.table.setModel(self.model)
        self.table.verticalHeader().setDefaultSectionSize(18)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        # Columns fitted to a sample of rows: a column's values all have the same width (bits,
        # a digit, a signed angle, "train"/"heldout"), and fitting every one of the 1,024 rows
        # cost the window's first layout ~0.6 s (104,000 calls of the model's data()), even
        # with the panel hidden.
        self.table.horizontalHeader().setResizeContentsPrecision(ROWS_SAMPLED_FOR_WIDTHS)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.DoubleClicked
                                   | QAbstractItemView.EditTrigger.EditKeyPressed)
        self.counts = QLabel("")

        self.epochs = QSpinBox()
        self.epochs.setRange(1, 10_000_000)
        self.epochs.setSingleStep(1000)
        self.epochs.setValue(params.epochs)
        self.learning_rate = QDoubleSpinBox()
        self.learning_rate.setDecimals(4)
        self.learning_rate.setRange(0.0001, 10.0)
        self.learning_rate.setValue(params.learning_rate)
        self.momentum = QDoubleSpinBox()
        self.momentum.setDecimals(3)
        self.momentum.setRange(0.0, 0.999)
        self.momentum.setValue(params.momentum)
        self.target_mse = QDoubleSpinBox()
        self.target_mse.setDecimals(4)
        self.target_mse.setRange(0.0, 1.0)
        self.target_mse.setSingleStep(0.001)
        self.target_mse.setValue(0.0)
        self.target_mse.setSpecialValueText("run all epochs")
        self.target_mse.setToolTip(f"stop once the MSE reaches this (0 = run all epochs; "
                                   f"paper: {params.target_mse})")
        self.seed = QSpinBox()
        self.seed.setRange(0, 2**31 - 1)
        self.seed.setValue(DEFAULT_INIT_SEED)  # the seed `fusionnav train` starts from
        self.seed.setToolTip(f"seed of the initial weights (fusionnav train: {DEFAULT_INIT_SEED})")
        self._redraw_timer = QTimer(self)
        self._redraw_timer.setSingleShot(True)
        self._redraw_timer.setInterval(REDRAW_INTERVAL_MS)
        self._redraw_timer.timeout.connect(self._redraw_progress)

        self.load_button = QPushButton("Load CSV…")
        self.save_set_button = QPushButton("Save CSV…")
        self.reset_button = QPushButton("Teacher rule")
        self.reset_button.setToolTip("Replace the table by the teacher rule's training set")
        self.train_button = QPushButton("Train")
        self.stop_button = QPushButton("Stop")
        self.stop_button.setEnabled(False)
        self.save_weights_button = QPushButton("Save weights…")
        self.save_weights_button.setEnabled(False)
        self.load_button.clicked.connect(self._ask_load_csv)
        self.save_set_button.clicked.connect(self._ask_save_csv)
        self.reset_button.clicked.connect(lambda: self.model.set_training_set(make_training_set()))
        self.train_button.clicked.connect(self.start_training)
        self.stop_button.clicked.connect(self.stop_training)
        self.save_weights_button.clicked.connect(self._ask_save_weights)

        self.progress = QProgressBar()
        self.progress.setRange(0, 1)
        self.progress.setValue(0)
        self.status = QLabel("not trained")
        self.status.setWordWrap(True)
        self.plot = make_plot("Training error", "epoch", "MSE (log scale)")
        self.plot.setLogMode(x=False, y=True)
        self.curve = self.plot.plot(pen=pg.mkPen(COLOR_SPOD, width=2), name="MSE")
        self.target_line = pg.InfiniteLine(
            pos=math.log10(params.target_mse), angle=0,
            pen=pg.mkPen(COLOR_THRESHOLD, width=1, style=Qt.PenStyle.DashLine),
            label=f"paper {params.target_mse}", labelOpts={"position": 0.9,
                                                           "color": COLOR_THRESHOLD})
        self.plot.addItem(self.target_line)

        set_buttons = QHBoxLayout()
        for button in (self.load_button, self.save_set_button, self.reset_button):
            set_buttons.addWidget(button)
        set_buttons.addStretch(1)
        left = QWidget()
        left_layout = QVBoxLayout(left)
        left_layout.setContentsMargins(0, 0, 0, 0)
        left_layout.addLayout(set_buttons)
        left_layout.addWidget(self.table, 1)
        left_layout.addWidget(self.counts)
        settings = QFormLayout()
        settings.addRow("epochs", self.epochs)
        settings.addRow("learning rate", self.learning_rate)
        settings.addRow("momentum", self.momentum)
        settings.addRow("stop at MSE", self.target_mse)
        settings.addRow("seed", self.seed)
        run_buttons = QHBoxLayout()
        for button in (self.train_button, self.stop_button, self.save_weights_button):
            run_buttons.addWidget(button)
        right = QWidget()
        right_layout = QVBoxLayout(right)
        right_layout.setContentsMargins(0, 0, 0, 0)
        right_layout.addLayout(settings)
        right_layout.addLayout(run_buttons)
        right_layout.addWidget(self.progress)
        right_layout.addWidget(self.plot, 1)
        right_layout.addWidget(self.status)
        splitter = QSplitter()
        splitter.addWidget(left)
        splitter.addWidget(right)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(splitter)
        self._update_counts()

    # ----- training set -----------------------------------------------------------------
    def load_csv(self, path: str | Path) -> None:
        """Replace the table by a training-set CSV; a bad file shows its error, changes nothing."""
        try:
            training_set = load_training_set(path)
        except ValueError as exc:
            self._show_error(str(exc))
            return
        self.model.set_training_set(training_set)
        self.status.setText(f"loaded {Path(path).name}")

    def save_csv(self, path: str | Path) -> Path | None:
        try:
            written = write_training_set(self.model.training_set(), path)
        except OSError as exc:
            self._show_error(f"{Path(path).name}: cannot write ({exc})")
            return None
        self.status.setText(f"saved {written.name}")
        return written

    def training_set(self) -> TrainingSet:
        return self.model.training_set()

    # ----- training ---------------------------------------------------------------------
    @property
    def is_training(self) -> bool:
        """True from start_training() until the thread has finished and been released."""
        return self._thread is not None

    def curve_data(self) -> tuple[np.ndarray, np.ndarray]:
        """(epochs (M,), mse (M,)) received so far in this run."""
        return np.array(self._epochs_done, dtype=np.int64), np.array(self._mse, dtype=float)

    def start_training(self) -> None:
        if self._thread is not None:
            return  # one job at a time
        self._epochs_done.clear()
        self._mse.clear()
        self.curve.setData([], [])
        self.result = None
        self.network = None
        target = self.target_mse.value()
        worker = TrainingWorker(self.model.training_set(), self.epochs.value(),
                                self.learning_rate.value(), self.momentum.value(),
                                self.seed.value(), target_mse=target if target > 0 else None)
        thread = QThread(self)
        worker.moveToThread(thread)
        queued = Qt.ConnectionType.QueuedConnection
        # Queued so run() executes inside the thread's event loop: a quit() issued while it
        # runs (cleanup, or the finished signal below) then reliably ends the loop after it.
        thread.started.connect(worker.run, queued)
        worker.sigProgress.connect(self._on_progress, queued)
        worker.sigFinished.connect(self._on_finished, queued)
        worker.sigFailed.connect(self._on_failed, queued)
        worker.sigFinished.connect(thread.quit)
        worker.sigFailed.connect(thread.quit)
        thread.finished.connect(self._on_thread_finished)
        self._thread, self._worker = thread, worker
        self.progress.setRange(0, self.epochs.value())
        self.progress.setValue(0)
        self.status.setText("training…")
        self._set_running(True)
        thread.start()

    def stop_training(self) -> None:
        if self._worker is not None:
            self._worker.request_stop()
            self.status.setText("stopping…")

    def save_weights(self, path: str | Path) -> Path | None:
        """Write the trained network atomically and emit sigWeightsReady(path)."""
        if self.network is None or self.result is None:
            self._show_error("save weights: train the network first")
            return None
        metadata = {"epochs": int(self.result.epochs_run),
                    "final_mse": float(self.result.final_mse),
                    "learning_rate": self.learning_rate.value(),
                    "momentum": self.momentum.value(), "seed": self.seed.value(),
                    "stopped": bool(self.result.stopped), "source": "app training panel"}
        try:
            written = self.network.save(path, metadata=metadata)
        except OSError as exc:
            self._show_error(f"{Path(path).name}: cannot write ({exc})")
            return None
        self.status.setText(f"weights saved to {written}")
        self.sigWeightsReady.emit(str(written))
        return written

    def cleanup(self) -> None:
        """Stop a running job and join its thread (call before the panel is destroyed)."""
        self._redraw_timer.stop()
        thread = self._thread
        if thread is not None:
            if self._worker is not None:
                self._worker.request_stop()
            thread.quit()
            thread.wait(_JOIN_TIMEOUT_MS)
            self._on_thread_finished()

    def closeEvent(self, event: Any) -> None:  # noqa: N802 (Qt override)
        self.cleanup()
        super().closeEvent(event)

    # ----- slots ------------------------------------------------------------------------
    @Slot(int, float)
    def _on_progress(self, epoch: int, mse: float) -> None:
        self._epochs_done.append(epoch)
        self._mse.append(mse)
        if not self._redraw_timer.isActive():
            self._redraw_timer.start()

    def _redraw_progress(self) -> None:
        if not self._epochs_done:
            return
        epoch, mse = self._epochs_done[-1], self._mse[-1]
        self.curve.setData(self._epochs_done, self._mse)
        self.progress.setValue(min(epoch + 1, self.progress.maximum()))
        if self._thread is not None:
            self.status.setText(f"epoch {epoch + 1}: MSE {mse:.5f}")

    @Slot(object)
    def _on_finished(self, result: TrainingResult) -> None:
        self._redraw_timer.stop()
        self._redraw_progress()
        self.result = result
        self.network = result.network
        ts = self.model.training_set()
        held = ts.heldout_inputs
        accuracy = ""
        if held.shape[0]:
            predicted = np.asarray(result.network.predict(held))
            correct = float(np.mean(predicted == ts.heldout_labels))
            accuracy = f"; held-out patterns answered as the teacher: {100 * correct:.1f} %"
        train_ok = float(np.mean(np.asarray(result.network.predict(ts.train_inputs))
                                 == ts.train_labels))
        self.heldout_accuracy = accuracy
        how = "stopped" if result.stopped else "finished"
        self.status.setText(f"{how} after {result.epochs_run} epochs in {result.seconds:.2f} s: "
                            f"MSE {result.final_mse:.5f}; training patterns correct "
                            f"{100 * train_ok:.1f} %{accuracy}")
        if not result.stopped:
            self.progress.setValue(self.progress.maximum())
        self.save_weights_button.setEnabled(True)
        self.sigTrainingFinished.emit(result)

    @Slot(str)
    def _on_failed(self, message: str) -> None:
        self._show_error(message)

    @Slot()
    def _on_thread_finished(self) -> None:
        if self._thread is None:
            return
        thread, worker = self._thread, self._worker
        self._thread, self._worker = None, None
        thread.deleteLater()
        if worker is not None:
            worker.deleteLater()
        self._set_running(False)

    def _set_running(self, running: bool) -> None:
        self.train_button.setEnabled(not running)
        self.stop_button.setEnabled(running)
        for widget in (self.load_button, self.reset_button, self.epochs, self.learning_rate,
                       self.momentum, self.seed, self.target_mse):
            widget.setEnabled(not running)
        self.table.setEnabled(not running)
        self.save_weights_button.setEnabled(not running and self.network is not None)

    def _show_error(self, message: str) -> None:
        self.status.setText(f"<span style='color:#d62728'><b>{message}</b></span>")
        self.sigError.emit(message)

    def _update_counts(self, *_args: Any) -> None:
        n = self.model.rowCount()
        held = int(self.model.heldout.sum())
        edited = int(self.model.edited_rows().size)
        self.counts.setText(f"{n} patterns: {n - held} train, {held} held out; "
                            f"{edited} target(s) differ from the teacher rule")

    # ----- dialogs (thin wrappers over the methods above) -------------------------------
    def _ask_load_csv(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Load training set", str(documents_dir()),
                                              "CSV (*.csv)")
        if path:
            self.load_csv(path)

    def _ask_save_csv(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save training set",
                                              str(documents_dir() / "training_set.csv"),
                                              "CSV (*.csv)")
        if path:
            self.save_csv(path)

    def _ask_save_weights(self) -> None:
        start = documents_dir() / "trained_weights.npz"
        path, _ = QFileDialog.getSaveFileName(self, "Save network weights", str(start),
                                              "Weights (*.npz)")
        if path:
            self.save_weights(path)

    @staticmethod
    def _initial_training_set() -> TrainingSet:
        """The shipped CSV when it is there and valid, else the teacher rule's set."""
        if DEFAULT_TRAINING_SET.exists():
            try:
                return load_training_set(DEFAULT_TRAINING_SET)
            except ValueError:
                pass  # a broken shipped file must not stop the app: fall back to the rule
        return make_training_set()
