"""Exported policies as MLflow models, registered as ``servonet-coarse`` / ``servonet-refine``.

:func:`log_policy` logs a policy folder as an MLflow model of the ``onnx`` flavor
(MLmodel with a tensor signature ``images (-1, 3, H, W) float32 -> twist (-1, 6)``,
an input example made from a real dataset frame, ``policy.json`` beside the graph as
an extra file) into the training run when the store knows it, else into a run of
the export experiment; the model carries the training record's validation metrics
linked to its dataset. :func:`register_policy` registers it with
``mlflow.register_model`` and points an alias at the new version;
:func:`servonet.deploy.fetch.fetch_policy` brings it back, and the same URI also
loads as ``mlflow.pyfunc.load_model("models:/servonet-coarse@champion")``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from servonet.deploy.fetch import RegisteredPolicy, mlflow_store
from servonet.deploy.files import ONNX_FILE, POLICY_FILE
from servonet.errors import ConfigError
from servonet.tracking import experiment_id, mlflow_dataset, run_tags, store_lock

__all__ = ["log_policy", "model_requirements", "register_policy", "registered_name"]

# What loading the onnx flavour needs: the packages MLflow's own inference finds for it, given
# here so that logging skips that inference (a subprocess that loads the model, ~4 s of each export).
MODEL_REQUIREMENTS = ("mlflow", "numpy", "onnx", "onnxruntime")


def registered_name(role: str) -> str:
    """Registry name of a role: ``servonet-coarse`` / ``servonet-refine``."""
    return f"servonet-{role}"


def model_requirements() -> list[str]:
    """``MODEL_REQUIREMENTS`` pinned at the versions installed here (``name==version``)."""
    from importlib.metadata import version

    return [f"{name}=={version(name)}" for name in MODEL_REQUIREMENTS]


def _signature(meta: dict) -> Any:
    import numpy as np
    from mlflow.models import ModelSignature
    from mlflow.types import Schema, TensorSpec

    h, w = (int(v) for v in meta["input_hw"])
    return ModelSignature(
        inputs=Schema([TensorSpec(np.dtype(np.float32), (-1, 3, h, w), meta["input_name"])]),
        outputs=Schema([TensorSpec(np.dtype(np.float32), (-1, 6), meta["output_name"])]),
    )


def _input_example(folder: Path, meta: dict) -> Any:
    """(1, 3, H, W) float32: the first parity frame preprocessed by the policy runtime itself."""
    from servonet.deploy.export import dataset_frames
    from servonet.deploy.policy import Policy

    policy = Policy.load(folder)
    return policy.preprocess(dataset_frames(meta["parity"]["dataset"], 1)[0])


def log_policy(folder: str | Path, tracking_uri: str, experiment: str, run_id: str | None = None) -> tuple[str, str]:
    """Logs an exported folder as an MLflow ``onnx`` model linked to its training run, metrics and dataset.

    Args:
        folder: exported policy folder (``model.onnx``, ``policy.json`` with a ``parity`` record).
        tracking_uri: MLflow tracking URI (``registry.tracking_uri``).
        experiment: experiment of a new export run when ``run_id`` is None or not in this store.
        run_id: the training run (default: policy.json ``training.run_id``).

    Returns:
        ``(model_id, run_id)`` of the logged model.
    """
    import onnx
    from mlflow.entities import LoggedModelInput

    folder = Path(folder)
    meta = json.loads((folder / POLICY_FILE).read_text())
    run_id = run_id or meta["training"].get("run_id")
    role = meta["role"]
    with mlflow_store(tracking_uri) as mlflow:
        client = mlflow.MlflowClient(tracking_uri, registry_uri=tracking_uri)
        run = None
        if run_id:
            try:
                run = client.get_run(run_id)
            except Exception:  # noqa: BLE001 - an id this store does not know: log into an export run
                run = None
        tags = run_tags("export", role=role, training_run_id=run_id, dataset_hash=meta["training"].get("dataset_hash"))
        if run is None:
            with store_lock(tracking_uri):
                run = client.create_run(experiment_id(client, experiment, tracking_uri), tags=tags)
        else:
            client.set_tag(run.info.run_id, "servonet.policy", registered_name(role))
        with mlflow.start_run(run_id=run.info.run_id):
            info = mlflow.onnx.log_model(
                onnx.load(str(folder / ONNX_FILE)),
                name=registered_name(role),
                signature=_signature(meta),
                input_example=_input_example(folder, meta),
                pip_requirements=model_requirements(),
                extra_files=[str(folder / POLICY_FILE)],
                save_as_external_data=False,
                params={k: json.dumps(meta[k]) for k in ("input_hw", "frame_hw", "model", "opset")},
                tags=tags,
            )
            datasets = [mlflow_dataset(p) for p in meta["training"].get("dataset_paths") or [meta["parity"]["dataset"]]]
            for dataset in datasets:
                mlflow.log_input(dataset, context="training", model=LoggedModelInput(info.model_id))
            val = {f"best_{k}": float(v) for k, v in (meta["training"].get("val_metrics") or {}).items()}
            if val:
                mlflow.log_metrics(val, model_id=info.model_id, dataset=datasets[0])
    return info.model_id, run.info.run_id


def register_policy(
    folder: str | Path, role: str, alias: str, tracking_uri: str, experiment: str, run_id: str | None = None
) -> dict[str, Any]:
    """Logs ``folder`` (:func:`log_policy`), registers it as a new version of ``servonet-<role>``, sets ``alias``.

    Args:
        folder: exported policy folder.
        role: ``coarse`` | ``refine`` (must be policy.json's).
        alias: alias pointed at the new version (e.g. ``champion``).
        tracking_uri: MLflow tracking URI (``registry.tracking_uri``).
        experiment: experiment of the export run when the training run is unknown there.
        run_id: the training run (default: from policy.json).

    Returns:
        :meth:`RegisteredPolicy.as_dict` plus ``alias_uri`` (``models:/<name>@<alias>``).
    """
    meta = json.loads((Path(folder) / POLICY_FILE).read_text())
    if meta["role"] != role:
        raise ConfigError(f"role={role}: {folder} holds a {meta['role']} policy (policy.json role)")
    model_id, run = log_policy(folder, tracking_uri, experiment, run_id)
    name = registered_name(role)
    with mlflow_store(tracking_uri) as mlflow:
        version = mlflow.register_model(f"models:/{model_id}", name, tags={"servonet.role": role})
        mlflow.MlflowClient(tracking_uri, registry_uri=tracking_uri).set_registered_model_alias(
            name, alias, version.version
        )
    reg = RegisteredPolicy(name, int(version.version), f"models:/{name}/{version.version}", run, model_id, alias)
    return reg.as_dict() | {"alias_uri": f"models:/{name}@{alias}"}
