"""The registry flow end to end: train -> export (MLflow model, signature, lineage) -> servo from models:/...@champion.

Everything runs against a store that is not the default one (``paths.mlflow_uri`` of the
training fixture's temp folder), through the CLIs' own entry points.
"""

from __future__ import annotations

import json
import sys

import pytest
from mlflow import MlflowClient

from servonet.errors import PolicyError

pytestmark = pytest.mark.slow

SERVO_FAST = ["record.video=false", "record.scene_video=false", "record.plots=false", "control.max_duration_s=3"]


def _cli(monkeypatch, module, *args: str) -> None:
    monkeypatch.setattr(sys, "argv", [f"servonet-{module.__name__.rsplit('.', 1)[-1]}", *args])
    module.main()


def test_train_export_register_then_servo_names_the_version(tiny_checkpoint, tmp_path, monkeypatch, capsys):
    from servonet.cli import export, servo

    uri = tiny_checkpoint.tracking_uri
    assert uri != f"sqlite:///{tiny_checkpoint.cfg.paths.root_dir}/mlflow.db"  # not the default store
    out = tmp_path / "policy"
    _cli(
        monkeypatch,
        export,
        f"checkpoint={tiny_checkpoint.path}",
        f"out={out}",
        "parity.frames=2",
        "register=true",
        f"paths.mlflow_uri={uri}",
        f"hydra.run.dir={tmp_path / 'hydra_export'}",
    )
    printed = capsys.readouterr().out
    assert "as models:/servonet-coarse@champion" in printed and tiny_checkpoint.run_id in printed
    client = MlflowClient(uri, registry_uri=uri)
    version = client.get_model_version_by_alias("servonet-coarse", "champion")
    assert version.run_id == tiny_checkpoint.run_id  # the model is the training run's
    model = client.get_logged_model(version.source.removeprefix("models:/"))  # a LoggedModel, not a folder
    assert model.source_run_id == tiny_checkpoint.run_id
    assert {m.key for m in model.metrics} >= {"best_val_loss", "best_val_mae"}
    import mlflow

    mlflow.set_tracking_uri(uri)  # mlflow's own reader, on this store
    mlflow.set_registry_uri(uri)
    info = mlflow.models.get_model_info("models:/servonet-coarse@champion")
    assert set(info.flavors) >= {"onnx", "python_function"} and info.run_id == tiny_checkpoint.run_id
    assert info.signature.inputs.inputs[0].shape == (-1, 3, 48, 64)
    assert info.flavors["onnx"]["extra_files"] == [{"path": "extra_files/policy.json"}]

    record = tmp_path / "servo"
    with pytest.raises(SystemExit) as stopped:  # 3 s of a tiny network need not reach the die
        _cli(
            monkeypatch,
            servo,
            "policy.coarse=models:/servonet-coarse@champion",
            f"paths.mlflow_uri={uri}",
            f"paths.cache_dir={tmp_path / 'cache'}",
            f"out={record}",
            *SERVO_FAST,
            f"hydra.run.dir={tmp_path / 'hydra_servo'}",
        )
    assert stopped.value.code in (None, 0, 3)
    summary = json.loads((record / "summary.json").read_text())
    cached = list((tmp_path / "cache" / "models").glob(f"*/servonet-coarse/{version.version}/MLmodel"))
    assert len(cached) == 1  # downloaded into paths.cache_dir, once per store and version
    reg = summary["policies"]["coarse"]["registered"]
    assert reg["name"] == "servonet-coarse" and reg["version"] == int(version.version) and reg["alias"] == "champion"
    assert reg["run_id"] == tiny_checkpoint.run_id
    run = client.get_run(summary["mlflow_run_id"])
    assert run.data.tags["servonet.app"] == "servo"
    assert run.data.tags["servonet.policy.coarse"] == f"servonet-coarse/{version.version}"
    assert run.data.tags["servonet.policy.coarse.run_id"] == tiny_checkpoint.run_id

    from conftest import compose_app
    from servonet.evaluation import evaluate

    cfg = compose_app(
        "evaluate",
        [
            "policy.coarse=models:/servonet-coarse@champion",
            "baseline=coarse_only",
            "episodes=1",
            "max_duration_s=2",
            "progress=false",
            f"paths.mlflow_uri={uri}",
            f"paths.cache_dir={tmp_path / 'cache'}",
            f"out={tmp_path / 'eval'}",
        ],
    )
    report = evaluate(cfg)
    loaded = report["policies_loaded"]["coarse"]["registered"]
    assert (loaded["name"], loaded["version"], loaded["run_id"]) == (reg["name"], reg["version"], reg["run_id"])
    eval_run = client.get_run((tmp_path / "eval" / "mlflow_run_id.txt").read_text().strip())
    assert eval_run.data.tags["servonet.app"] == "evaluate"
    assert eval_run.data.tags["servonet.policy.coarse"] == f"servonet-coarse/{version.version}"


def test_a_missing_model_or_store_fails_clearly_and_creates_nothing(tiny_checkpoint, tmp_path):
    from conftest import compose_app
    from servonet.apps.servo import servo

    uri = tiny_checkpoint.tracking_uri
    cfg = compose_app(
        "servo",
        ["policy.coarse=models:/servonet-coarse@nope", f"paths.mlflow_uri={uri}", f"out={tmp_path / 'r'}", *SERVO_FAST],
    )
    with pytest.raises(PolicyError, match=r"not in the registry at sqlite:///.*registered models there"):
        servo(cfg)
    empty = tmp_path / "elsewhere"
    cfg = compose_app(
        "servo", ["policy.coarse=models:/servonet-coarse@champion", f"paths.root_dir={empty}", *SERVO_FAST]
    )
    with pytest.raises(PolicyError, match="no MLflow store there"):
        servo(cfg)
    assert not (empty / "mlflow.db").exists()
