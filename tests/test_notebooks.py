"""The notebooks run end to end on tiny data (so they never rot) and are stored stripped."""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
import pandas as pd
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def _run(name: str, env: dict[str, str], cwd: Path) -> nbformat.NotebookNode:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return nb


def _text(nb: nbformat.NotebookNode) -> str:
    out = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            out.append(o.get("text", ""))
            out.append(str(o.get("data", {}).get("text/plain", "")))
    return "\n".join(out)


def _images(nb: nbformat.NotebookNode) -> int:
    return sum("image/png" in o.get("data", {}) for c in nb.cells for o in c.get("outputs", []))


@pytest.mark.parametrize("name", ["dataset_explorer.ipynb", "compare_runs.ipynb"])
def test_notebooks_are_stored_without_outputs(name):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


def test_dataset_explorer_on_tiny_dataset(tiny_coarse_dataset, tmp_path):
    nb = _run(
        "dataset_explorer.ipynb",
        {"SERVONET_DATASET": str(tiny_coarse_dataset), "SERVONET_SAMPLE_TRAJECTORIES": "2"},
        tmp_path,  # not the repository
    )
    labels = pd.read_csv(Path(tiny_coarse_dataset) / "labels.csv")
    text = _text(nb)
    assert f"{len(labels)} frames, {labels['trajectory'].nunique()} trajectories, kind=coarse" in text
    assert _images(nb) == 4  # frames per cell, label fields, trajectories, sample frames


def test_compare_runs_selects_one_sweep_and_its_best_values(two_sweeps, tmp_path):
    """Two sweeps in one store: the notebook compares the newest one, its runs and best values only."""
    from mlflow import MlflowClient

    uri = two_sweeps.uri
    client = MlflowClient(uri)
    runs = client.search_runs([client.get_experiment_by_name("servonet-coarse").experiment_id])
    new = [r for r in runs if r.data.tags.get("servonet.sweep") == "capacity"]  # the sweep run last
    (sweep_id,) = {r.data.tags["servonet.sweep_id"] for r in new}
    cwd = tmp_path / "elsewhere"  # not the repository: paths come from the config
    cwd.mkdir()
    nb = _run("compare_runs.ipynb", {"SERVONET_TRACKING_URI": uri}, cwd)
    text = _text(nb)
    assert f"2 sweeps; comparing {sweep_id}: 4 runs" in text
    best = min(new, key=lambda r: r.data.metrics["best_val_loss"])
    assert f"best of the sweep: {best.info.run_name} best_val_loss={best.data.metrics['best_val_loss']:.6g}" in text
    assert _images(nb) >= 2  # learning curves + best values
