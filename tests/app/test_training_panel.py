"""Training panel: the table edits the set, training runs on a QThread, Stop works, weights save."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

from nav.neural import SteeringNetwork  # noqa: E402
from nav.teacher import load_training_set, teacher_rule  # noqa: E402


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
    # callback_every = max(1, 400 // 100) = 4: the MSE after epochs 3, 7, ..., 399.
    assert list(epochs) == list(range(3, 400, 4))
    np.testing.assert_allclose(mse, result.mse_history)
    assert mse[-1] < mse[0]  # backprop lowers the error
    x, y = panel.curve.getData()
    assert len(x) == 100  # the finished run's whole curve is drawn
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
    panel.epochs.setValue(500_000)  # far more than the test will wait for (5,000 a sample)
    panel.start_training()
    qtbot.waitUntil(lambda: len(panel.curve_data()[0]) >= 2, timeout=30_000)
    with qtbot.waitSignal(panel.sigTrainingFinished, timeout=30_000) as blocker:
        panel.stop_button.click()
    qtbot.waitUntil(lambda: not panel.is_training, timeout=10_000)
    result = blocker.args[0]
    assert result.stopped and result.epochs_run < 500_000
    assert panel.train_button.isEnabled() and panel.save_weights_button.isEnabled()


def test_save_weights_before_training_is_refused(panel, qtbot, tmp_path):
    with qtbot.assertNotEmitted(panel.sigWeightsReady):
        assert panel.save_weights(tmp_path / "w.npz") is None
    assert not (tmp_path / "w.npz").exists()


def test_panel_trains_with_the_cli_defaults_and_code_path(panel, qtbot):
    """Same defaults as `fusionnav train` (seed 9, epochs, rate, momentum, training set) and the
    same function: 300 epochs give bit-identical weights."""
    from nav.train_cli import build_parser, train_network

    args = build_parser().parse_args([])
    assert panel.seed.value() == args.seed == 9
    assert panel.epochs.value() == args.epochs
    assert panel.learning_rate.value() == pytest.approx(args.learning_rate)
    assert panel.momentum.value() == pytest.approx(args.momentum)
    cli_set = load_training_set(args.training_set)
    np.testing.assert_array_equal(panel.training_set().train_inputs, cli_set.train_inputs)
    panel.epochs.setValue(300)
    with qtbot.waitSignal(panel.sigTrainingFinished, timeout=30_000) as blocker:
        panel.start_training()
    qtbot.waitUntil(lambda: not panel.is_training, timeout=10_000)
    expected = train_network(cli_set, 300, args.learning_rate, args.momentum, args.seed)
    got = blocker.args[0].network
    np.testing.assert_array_equal(got.w_hidden, expected.network.w_hidden)
    np.testing.assert_array_equal(got.w_out, expected.network.w_out)
    # The held-out split is not trained on: its patterns are fewer than all 1024.
    assert cli_set.train_inputs.shape[0] < 1024
