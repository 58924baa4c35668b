"""Training panel: the table edits the set, training runs on a QThread, Stop works, weights save."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

from nav.neural import SteeringNetwork  # noqa: E402
from nav.teacher import load_training_set, make_training_set, teacher_rule  # noqa: E402


@pytest.fixture
def panel(qtbot):
    from app.panels import TrainingPanel

    widget = TrainingPanel()
    qtbot.addWidget(widget)
    yield widget
    widget.cleanup()  # joins the training thread: a running QThread must not be destroyed


def test_table_shows_patterns_and_edits_target(panel, tmp_path):
    model = panel.model
    assert model.rowCount() == 1024 and model.columnCount() == 13
    # Row 24 has bits 3 and 4 set (24 = 0b11000): front blocked, no human.
    row = 24
    assert [model.data(model.index(row, c)) for c in range(10)] == list("0001100000")
    teacher = teacher_rule([0, 0, 0, 1, 1, 0, 0, 0, 0, 0])
    assert model.data(model.index(row, 10)) == str(teacher)
    new_class = (teacher + 3) % 8
    assert model.setData(model.index(row, 10), str(new_class))
    assert model.labels[row] == new_class and list(model.edited_rows()) == [row]
    expected = ("-10 deg", "-20 deg", "-45 deg", "-90 deg",
                "+10 deg", "+20 deg", "+45 deg", "+90 deg")[new_class]
    assert model.data(model.index(row, 11)) == expected
    assert model.data(model.index(row, 11 - 1), Qt.ItemDataRole.BackgroundRole) is not None
    assert "1 target(s) differ" in panel.counts.text()
    # Invalid target: refused, with a message naming row and column.
    rejected = []
    model.sigEditRejected.connect(rejected.append)
    assert not model.setData(model.index(row, 10), "9")
    assert rejected == ["row 24, column target: must be an integer 0..7, got '9'"]
    assert model.labels[row] == new_class
    # CSV round trip through nav.teacher keeps the edit.
    path = panel.save_csv(tmp_path / "edited.csv")
    loaded = load_training_set(path)
    assert loaded.labels[row] == new_class
    np.testing.assert_array_equal(loaded.heldout, model.heldout)


def test_load_bad_csv_shows_error_and_keeps_table(panel, tmp_path, qtbot):
    bad = tmp_path / "bad.csv"
    bad.write_text("s0,s1\n1,0\n")
    before = panel.model.labels.copy()
    with qtbot.waitSignal(panel.sigError) as blocker:
        panel.load_csv(bad)
    assert "bad.csv: header must be" in blocker.args[0]
    np.testing.assert_array_equal(panel.model.labels, before)


def test_training_runs_on_thread_curve_and_saved_weights(panel, qtbot, tmp_path):
    panel.epochs.setValue(400)
    panel.seed.setValue(3)
    with qtbot.waitSignal(panel.sigTrainingFinished, timeout=30_000) as blocker:
        panel.start_training()
        assert panel.is_training and not panel.train_button.isEnabled()
    qtbot.waitUntil(lambda: not panel.is_training, timeout=10_000)
    result = blocker.args[0]
    assert result.epochs_run == 400 and not result.stopped
    epochs, mse = panel.curve_data()
    # callback_every = max(1, 400 // 500) = 1: one point per epoch, epochs 0..399.
    assert list(epochs) == list(range(400))
    np.testing.assert_allclose(mse, result.mse_history)
    assert mse[-1] < mse[0]  # backprop lowers the error
    x, y = panel.curve.getData()
    assert len(x) == 400
    assert panel.progress.value() == 400
    with qtbot.waitSignal(panel.sigWeightsReady) as ready:
        saved = panel.save_weights(tmp_path / "w.npz")
    assert ready.args == [str(saved)]
    loaded = SteeringNetwork.load(saved)
    np.testing.assert_array_equal(loaded.w_hidden, result.network.w_hidden)
    np.testing.assert_array_equal(loaded.b_out, result.network.b_out)
    if os.environ.get("FUSIONNAV_PANEL_PNG"):
        panel.resize(900, 500)
        panel.grab().save(os.path.join(os.environ["FUSIONNAV_PANEL_PNG"], "training.png"))


def test_stop_ends_training_early(panel, qtbot):
    panel.epochs.setValue(5_000_000)  # far more than the test will wait for
    panel.start_training()
    qtbot.waitUntil(lambda: len(panel.curve_data()[0]) >= 2, timeout=30_000)
    with qtbot.waitSignal(panel.sigTrainingFinished, timeout=30_000) as blocker:
        panel.stop_button.click()
    qtbot.waitUntil(lambda: not panel.is_training, timeout=10_000)
    result = blocker.args[0]
    assert result.stopped and result.epochs_run < 5_000_000
    assert panel.train_button.isEnabled() and panel.save_weights_button.isEnabled()


def test_save_weights_before_training_is_refused(panel, qtbot, tmp_path):
    with qtbot.assertNotEmitted(panel.sigWeightsReady):
        assert panel.save_weights(tmp_path / "w.npz") is None
    assert not (tmp_path / "w.npz").exists()


def test_training_uses_only_the_train_split(qtbot):
    from app.panels.training_panel import TrainingWorker

    ts = make_training_set()
    worker = TrainingWorker(ts, 1, 0.5, 0.9, seed=0)
    assert worker._inputs.shape == (int((~ts.heldout).sum()), 10)
