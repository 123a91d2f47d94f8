"""servonet-train end to end on a real sim collection: MLflow runs, sweeps, the learning bound."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from mlflow import MlflowClient
from omegaconf import OmegaConf

from conftest import quick_train_args, run_train_cli
from servonet.data import VelocityDataModule
from servonet.models import VelocityRegressor, linear_direction_angle_deg
from servonet.training import predict_dataloader

pytestmark = pytest.mark.slow  # every test here uses a heavy fixture (the fast lane skips the module)

COMPONENT_METRICS = [f"val_mae_v{k}" for k in range(1, 7)]
# CLI runs sized for the test budget: tiny input, one thread, no progress bar.
FAST = [
    "model=small",
    "data.image_hw=[48,64]",
    "torch_threads=1",
    "~callbacks.progress_bar",
    "trainer.enable_model_summary=false",
    "plots.enabled=false",
    "trainer.limit_train_batches=5",
]


def test_run_is_tracked_with_params_metrics_and_artifacts(tiny_checkpoint, tmp_path):
    client = MlflowClient(tiny_checkpoint.tracking_uri)
    run = client.get_run(tiny_checkpoint.run_id)
    assert run.info.status == "FINISHED"
    assert client.get_experiment(run.info.experiment_id).name == "servonet-coarse"  # meta.json kind
    params = run.data.params
    assert params["model.dense_units"] == "64" and params["model.conv_filters"] == "[8, 16, 32, 32]"
    assert params["data.image_hw"] == "[48, 64]" and params["optim.lr"] == "0.001"
    dm = VelocityDataModule(tiny_checkpoint.cfg.data)
    assert params["dataset_hash"] == dm.dataset_hash == run.data.tags["servonet.dataset_hash"]
    assert run.data.tags["servonet.app"] == "train" and run.data.tags["servonet.dataset_kind"] == "coarse"
    exp = client.get_experiment(run.info.experiment_id)
    assert exp.tags["mlflow.experimentKind"] == "custom_model_development"  # the UI opens on training runs
    (ds,) = run.inputs.dataset_inputs  # mlflow.data lineage: the folder, its labels, its content hash
    assert ds.dataset.digest == dm.dataset_hash and str(Path(dm.cfg.paths[0]).resolve()) in ds.dataset.source
    assert {t.key: t.value for t in ds.tags}["mlflow.data.context"] == "training"
    assert "git_commit" in params
    metrics = run.data.metrics
    assert set([*COMPONENT_METRICS, "val_loss", "val_mae", "train_loss", "val_lin_angle_deg"]) <= set(metrics)
    assert metrics["best_val_loss"] == tiny_checkpoint.val_loss  # train() returns to a sweeper what MLflow shows
    history = client.get_metric_history(run.info.run_id, "val_mae_v1")
    assert len(history) == tiny_checkpoint.cfg.trainer.max_epochs  # one point per epoch: a learning curve
    names = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert {"config.yaml", "metrics.json", "checkpoints", "plots"} <= names
    plots = {a.path for a in client.list_artifacts(run.info.run_id, "plots")}
    assert plots == {"plots/learning_curves.png", "plots/val_predictions.png"}
    (ckpt_art,) = client.list_artifacts(run.info.run_id, "checkpoints")
    local = client.download_artifacts(run.info.run_id, ckpt_art.path, str(tmp_path))
    ckpt = torch.load(local, map_location="cpu", weights_only=True)
    assert ckpt["hyper_parameters"]["model"]["dense_units"] == 64
    logged_cfg = OmegaConf.load(client.download_artifacts(run.info.run_id, "config.yaml", str(tmp_path)))
    assert logged_cfg.model == tiny_checkpoint.cfg.model


def test_small_model_learns_the_linear_direction(tiny_checkpoint):
    """Bound: mean val angle of the linear direction < 6° and < 0.65 × the constant-mean predictor's.

    The four trajectories' directions lie ~13° apart, so the best constant (the train
    mean, MSE-optimal) scores ~9.3°; a network that ignored the image, or whose labels
    were shifted against the frames, cannot go below it. Measured 2.7–4.1° (seeds 0–2,
    12 epochs; with and without the sim's noisy angular labels): 6° leaves ~1.5× margin
    for other CPUs and library versions. Frame split = held-out frames of seen
    trajectories (interpolation); a held-out whole cell measured 6.5° vs 12.4°.
    """
    dm = VelocityDataModule(tiny_checkpoint.cfg.data)
    dm.setup("fit")
    model = VelocityRegressor.load_from_checkpoint(tiny_checkpoint.path, map_location="cpu")
    pred, label = predict_dataloader(model, dm.val_dataloader())
    angle = float(linear_direction_angle_deg(torch.from_numpy(pred), torch.from_numpy(label)).mean())
    mean = dm.labels[dm.train_indices].mean(axis=0, keepdims=True)
    constant = np.repeat(mean, len(label), axis=0)
    baseline = float(linear_direction_angle_deg(torch.from_numpy(constant), torch.from_numpy(label)).mean())
    assert baseline > 6.0, f"dataset too easy for the bound: constant predictor {baseline:.2f}°"
    assert angle < 6.0 and angle < 0.65 * baseline, f"trained {angle:.2f}° vs constant-mean {baseline:.2f}°"


def test_cli_run_and_two_point_sweep_create_mlflow_runs(tiny_checkpoint, tmp_path, monkeypatch):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    common = [
        f"data.paths=[{tiny_checkpoint.dataset_dir}]",
        f"data.cache_dir={tiny_checkpoint.cache_dir}",
        f"logger.tracking_uri={uri}",
        *FAST,
    ]
    run_train_cli(
        monkeypatch, *common, "trainer.max_epochs=2", "system_metrics_s=0.2", f"hydra.run.dir={tmp_path / 'single'}"
    )
    run_train_cli(
        monkeypatch,
        "-m",
        *common,
        "trainer.max_epochs=1",
        "model.dense_units=16,32",
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
    )
    client = MlflowClient(uri)
    exp = client.get_experiment_by_name("servonet-coarse")
    runs = client.search_runs([exp.experiment_id])
    assert len(runs) == 3 and all(r.info.status == "FINISHED" for r in runs)
    assert exp.artifact_location == (tmp_path / "mlartifacts").as_uri()  # next to the sqlite file
    sweep = [r for r in runs if "servonet.sweep_job" in r.data.tags]
    assert sorted(r.data.params["model.dense_units"] for r in sweep) == ["16", "32"]
    assert {r.data.tags["servonet.sweep_job"] for r in sweep} == {"0", "1"}
    (sweep_id,) = {r.data.tags["servonet.sweep_id"] for r in sweep}  # one selection in the UI
    assert {r.data.tags["servonet.sweep"] for r in sweep} == {"multirun"}
    assert len({r.info.run_name for r in sweep}) == 2  # distinct names
    found = client.search_runs([exp.experiment_id], filter_string=f"tags.`servonet.sweep_id` = '{sweep_id}'")
    assert {r.info.run_id for r in found} == {r.info.run_id for r in sweep}
    for r in runs:
        assert set(COMPONENT_METRICS) <= set(r.data.metrics)
    single = next(r for r in runs if "servonet.sweep_job" not in r.data.tags)
    assert len(client.get_metric_history(single.info.run_id, "val_loss")) == 2
    system = [k for k in single.data.metrics if k.startswith("system/")]  # MLflow's system metrics, sampled
    assert "system/cpu_utilization_percentage" in system and "system/system_memory_usage_megabytes" in system
    assert (tmp_path / "single" / "checkpoints").is_dir() and (tmp_path / "sweep" / "1" / "metrics.json").is_file()


def test_the_console_shows_each_lightning_line_once(tiny_checkpoint, tmp_path):
    """Lightning's own console handler is dropped: its lines go through Hydra's logging, once."""
    run = subprocess.run(
        [
            Path(sys.executable).parent / "servonet-train",
            f"data.paths=[{tiny_checkpoint.dataset_dir}]",
            f"data.cache_dir={tiny_checkpoint.cache_dir}",
            f"logger.tracking_uri=sqlite:///{tmp_path / 'mlflow.db'}",
            *FAST,
            "trainer.max_epochs=1",
            "trainer.limit_train_batches=1",
            "trainer.limit_val_batches=1",
            f"hydra.run.dir={tmp_path / 'run'}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    assert run.returncode == 0, run.stderr[-3000:]
    console = run.stdout + run.stderr
    assert console.count("`max_epochs=1` reached") == 1, console[-3000:]
    assert "`max_epochs=1` reached" in next((tmp_path / "run").glob("*.log")).read_text()  # and in the job log


def test_the_capacity_sweep_runs_the_thesis_ladder_as_one_selection(two_sweeps):
    client = MlflowClient(two_sweeps.uri)
    runs = client.search_runs([client.get_experiment_by_name("servonet-coarse").experiment_id])
    capacity = [r for r in runs if r.data.tags.get("servonet.sweep") == "capacity"]
    assert sorted(int(r.data.params["model.dense_units"]) for r in capacity) == [50, 100, 250, 500]
    ladder = {"c10-d50", "c10.50.100-d100", "c10.50.100.180-d250", "c10.50.100.180.250-d500"}  # thesis §6.1
    assert {r.info.run_name.split("-", 3)[3] for r in capacity} == ladder  # capacity-<job>-<model>-<rung>
    assert len({r.data.tags["servonet.sweep_id"] for r in capacity}) == 1
    assert all(r.info.status == "FINISHED" for r in runs) and len(runs) == 5  # and the one-point sweep


@pytest.mark.slow
def test_optuna_sweep_gives_the_sweeper_the_value_mlflow_shows(tiny_checkpoint, tmp_path, monkeypatch):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    common = quick_train_args(tiny_checkpoint, uri, "trainer.max_epochs=1")
    run_train_cli(
        monkeypatch,
        "-m",
        "hparams_search=optuna",
        "hydra.sweeper.n_trials=2",
        "model=small",
        *common,
        f"hydra.sweep.dir={tmp_path / 'opt'}",
    )
    client = MlflowClient(uri)
    runs = client.search_runs([client.get_experiment_by_name("servonet-coarse").experiment_id])
    optuna = [r for r in runs if r.data.tags.get("servonet.sweep") == "optuna"]
    assert len(runs) == 2 and len(optuna) == 2
    assert all(0.3 <= float(r.data.params["model.dropout"]) <= 0.5 for r in optuna)
    assert all(r.info.status == "FINISHED" for r in runs)
    results = OmegaConf.load(tmp_path / "opt" / "optimization_results.yaml")  # the sweeper got train()'s value
    best = min(optuna, key=lambda r: r.data.metrics["best_val_loss"])
    assert results.best_value == best.data.metrics["best_val_loss"]  # Optuna's best is the value MLflow shows
    assert float(best.data.params["optim.lr"]) == results.best_params["optim.lr"]
