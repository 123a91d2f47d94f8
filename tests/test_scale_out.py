"""Sweeps and training beyond one process: Hydra's joblib and submitit launchers, CPU DDP with 2 processes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mlflow import MlflowClient
from omegaconf import OmegaConf

from conftest import compose_app, quick_train_args, run_train_cli

pytestmark = pytest.mark.slow

TINY = ["model=small", "trainer.max_epochs=1"]


def _sweep(monkeypatch, tiny_checkpoint, tmp_path, launcher: str, *extra: str) -> tuple[list, str]:
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    sweep_dir = tmp_path / "sweep"
    args = quick_train_args(tiny_checkpoint, uri, *TINY, "model.dense_units=16,32", f"hydra.sweep.dir={sweep_dir}")
    run_train_cli(monkeypatch, "-m", f"launcher={launcher}", *args, *extra)
    client = MlflowClient(uri)
    exp = client.get_experiment_by_name("servonet-coarse")
    assert exp is not None
    return client.search_runs([exp.experiment_id]), str(sweep_dir)


def _check_sweep(runs: list, sweep_dir: str) -> None:
    assert len(runs) == 2 and all(r.info.status == "FINISHED" for r in runs)
    assert sorted(r.data.params["model.dense_units"] for r in runs) == ["16", "32"]
    assert len({r.data.tags["servonet.sweep_id"] for r in runs}) == 1  # one sweep, one selection
    for job in ("0", "1"):
        record = json.loads(Path(sweep_dir, job, "metrics.json").read_text())
        assert record["mlflow_run_id"] in {r.info.run_id for r in runs}


def test_joblib_launcher_runs_the_sweep_in_worker_processes(tiny_checkpoint, tmp_path, monkeypatch):
    runs, sweep_dir = _sweep(monkeypatch, tiny_checkpoint, tmp_path, "joblib")
    _check_sweep(runs, sweep_dir)
    launcher = OmegaConf.load(f"{sweep_dir}/multirun.yaml").hydra.launcher
    assert launcher._target_.endswith("JoblibLauncher") and launcher.n_jobs == 2
    hydra_cfg = [OmegaConf.load(f"{sweep_dir}/{j}/.hydra/hydra.yaml").hydra for j in ("0", "1")]
    assert all(h.launcher._target_.endswith("JoblibLauncher") for h in hydra_cfg)


def test_submitit_local_launcher_runs_the_sweep_as_submitit_jobs(tiny_checkpoint, tmp_path, monkeypatch):
    runs, sweep_dir = _sweep(monkeypatch, tiny_checkpoint, tmp_path, "submitit_local")
    _check_sweep(runs, sweep_dir)
    logs = sorted(p.name for p in (tmp_path / "sweep" / ".submitit").rglob("*_log.out"))
    assert len(logs) == 2  # one submitit job per sweep point, each with its own log


@pytest.mark.timeout(600)
def test_ray_launcher_runs_the_sweep_on_a_local_ray(tiny_checkpoint, tmp_path, monkeypatch):
    pytest.importorskip("ray", reason="ray is the cluster extra (scripts/test.sh installs it)")
    runs, sweep_dir = _sweep(monkeypatch, tiny_checkpoint, tmp_path, "ray", "hydra.launcher.ray.init.num_cpus=2")
    _check_sweep(runs, sweep_dir)
    assert OmegaConf.load(f"{sweep_dir}/multirun.yaml").hydra.launcher._target_.endswith("RayLauncher")


def test_every_launcher_option_composes():
    for name in ("joblib", "submitit_local", "submitit_slurm", "ray"):
        from hydra import compose, initialize_config_dir

        from servonet.conf import CONF_DIR
        from servonet.schemas import register_all

        register_all()
        with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
            cfg = compose("train", [f"launcher={name}"], return_hydra_config=True)
        assert name.split("_")[0] in cfg.hydra.launcher._target_.lower(), name


@pytest.mark.timeout(600)
def test_ddp_cpu_trains_with_two_processes(tiny_checkpoint, tmp_path):
    from servonet.training import train

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    cfg = compose_app(
        "train",
        quick_train_args(
            tiny_checkpoint,
            uri,
            "trainer=ddp_cpu",
            f"out_dir={tmp_path / 'run'}",
            *TINY,
            "trainer.limit_train_batches=4",  # 2 batches per rank (the later override wins)
            "trainer.limit_val_batches=2",
        ),
    )
    best = train(cfg)
    record = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert record["world_size"] == 2
    run = MlflowClient(uri).get_run(record["mlflow_run_id"])
    assert run.info.status == "FINISHED" and run.data.params["trainer.strategy"] == "ddp_spawn"
    assert run.data.metrics["best_val_loss"] == best
    assert list((tmp_path / "run" / "checkpoints").glob("best-*.ckpt"))
