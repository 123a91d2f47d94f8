"""Progress a person can follow when output is piped: lines instead of a bar that draws nothing."""

from __future__ import annotations

import io
import sys
from types import SimpleNamespace

import pytest

from servonet.progress import LineProgress, open_progress


def test_lines_come_at_the_interval_and_once_more_at_the_end(monkeypatch):
    clock = iter(float(t) for t in range(100))
    monkeypatch.setattr("servonet.progress.time.monotonic", lambda: next(clock))
    out = io.StringIO()
    with LineProgress(interval_s=3.0, stream=out) as bar:
        task = bar.add_task("evaluate", total=10, ok=0)
        for k in range(10):
            bar.update(task, advance=1, ok=k + 1)
    lines = out.getvalue().splitlines()
    assert 2 <= len(lines) <= 5  # every ~3 "seconds" of 10 updates, plus the last
    assert lines[-1].startswith("evaluate: 10/10 (100%)") and lines[-1].endswith("ok 10")
    assert "ETA" in lines[0] and "/10 (" in lines[0]


def test_piped_output_gets_lines_and_a_terminal_gets_the_rich_bar(monkeypatch):
    from rich.progress import Progress

    monkeypatch.setattr(sys, "stdout", io.StringIO())  # not a tty
    assert isinstance(open_progress(enabled=True), LineProgress)
    assert isinstance(open_progress(enabled=False), Progress)  # quiet: a disabled bar
    monkeypatch.setattr(sys, "stdout", SimpleNamespace(isatty=lambda: True, write=lambda s: None))
    assert isinstance(open_progress(enabled=True), Progress)


@pytest.mark.slow  # imports lightning (seconds on a loaded machine)
def test_training_prints_one_line_per_epoch_when_piped(monkeypatch, capsys):
    import torch

    from servonet.training.progress import ProgressLines

    monkeypatch.setattr(sys.stdout, "isatty", lambda: False, raising=False)
    cb = ProgressLines(interval_s=1e9)
    trainer = SimpleNamespace(
        is_global_zero=True,
        current_epoch=2,
        max_epochs=10,
        num_training_batches=5,
        callback_metrics={"train_loss": torch.tensor(0.5), "val_loss": torch.tensor(0.25), "val_mae_v1": 1.0},
    )
    cb.on_train_start(trainer, None)
    cb.on_train_batch_end(trainer, None, None, None, 0)  # within the interval: quiet
    cb.on_train_epoch_end(trainer, None)
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 1 and out[0].startswith("epoch 3/10  train_loss 0.5  val_loss 0.25")
    assert "val_mae_v1" not in out[0]
