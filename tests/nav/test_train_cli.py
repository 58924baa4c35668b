"""`fusionnav train` (nav/train_cli.py), run in-process."""

from __future__ import annotations

import json

import pytest

from nav.neural import SteeringNetwork, read_metadata
from nav.train_cli import main


def test_train_json(tmp_path, capsys) -> None:
    out = tmp_path / "w.npz"
    code = main(["--epochs", "2000", "--json", "--out", str(out), "--seed", "3"])
    captured = capsys.readouterr()
    assert code == 0
    summary = json.loads(captured.out)  # exactly one JSON object on stdout
    assert set(summary) == {"epochs", "final_mse", "seconds", "heldout_accuracy",
                            "heldout_near_accuracy", "weights"}
    assert summary["epochs"] == 2000
    assert summary["weights"] == str(out)
    assert 0 < summary["final_mse"] < 0.05  # initial weights give ~0.25; 2000 epochs learn
    assert 0 <= summary["heldout_accuracy"] <= summary["heldout_near_accuracy"] <= 1
    assert "2000/2000 epochs" in captured.err  # progress bar on stderr
    SteeringNetwork.load(out)
    assert read_metadata(out)["epochs"] == 2000


@pytest.mark.parametrize(("argv", "message"), [
    (["--epochs", "-3"], "--epochs"),
    (["--epochs", "x"], "--epochs"),
    (["--learning-rate", "nan"], "--learning-rate"),
    (["--momentum", "1.5"], "--momentum"),
    (["--bogus"], "unrecognized"),
])
def test_bad_arguments_exit_2(argv: list[str], message: str, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_training_set_exit_2(tmp_path, capsys) -> None:
    bad = tmp_path / "set.csv"
    bad.write_text("s0,s1\n0,1\n")
    assert main(["--training-set", str(bad), "--out", str(tmp_path / "w.npz")]) == 2
    err = capsys.readouterr().err
    assert "set.csv: header must be" in err and err.count("\n") == 1
    assert not (tmp_path / "w.npz").exists()
