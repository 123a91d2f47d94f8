"""Exported policies as MLflow models, registered as ``servonet-coarse`` / ``servonet-refine``.

:func:`log_policy` logs a policy folder as an MLflow model of the ``onnx`` flavor
(MLmodel with a tensor signature ``images (-1, 3, H, W) float32 -> twist (-1, 6)``,
an input example made from a real dataset frame, ``policy.json`` beside the graph as
an extra file) into the training run when the store knows it, else into a run of
the export experiment; the model carries the training record's validation metrics
linked to its dataset. :func:`register_policy` registers it with
``mlflow.register_model`` and points an alias at the new version; :func:`fetch_policy`
resolves ``models:/name@alias`` (or ``models:/name/3``) against a given store and
downloads it through MLflow, so the same URI also loads as
``mlflow.pyfunc.load_model("models:/servonet-coarse@champion")``.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from servonet.deploy.policy import ONNX_FILE, POLICY_FILE
from servonet.errors import ConfigError, PolicyError
from servonet.tracking import experiment_id, mlflow_dataset, require_store, run_tags, store_lock

__all__ = ["RegisteredPolicy", "registered_name", "log_policy", "register_policy", "fetch_policy", "policy_files"]

_EXTRA = "extra_files"  # where the onnx flavor keeps extra_files inside the model folder
_MODELS = "models:/"


@dataclass(frozen=True)
class RegisteredPolicy:
    """A model version in the registry.

    Attributes:
        name: registered model name (``servonet-<role>``).
        version: model version number.
        uri: ``models:/<name>/<version>``.
        run_id: the run the model was logged in (the training run when known).
        model_id: the MLflow LoggedModel id.
        alias: the alias that resolved to it (None for a version URI).
    """

    name: str
    version: int
    uri: str
    run_id: str | None
    model_id: str | None
    alias: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def registered_name(role: str) -> str:
    """Registry name of a role: ``servonet-coarse`` / ``servonet-refine``."""
    return f"servonet-{role}"


@contextmanager
def _store(tracking_uri: str) -> Iterator[Any]:
    """``mlflow`` with its tracking and registry URIs set to ``tracking_uri`` (restored after)."""
    import mlflow

    old_tracking, old_registry = mlflow.get_tracking_uri(), mlflow.get_registry_uri()
    mlflow.set_tracking_uri(tracking_uri)
    mlflow.set_registry_uri(tracking_uri)
    try:
        yield mlflow
    finally:
        mlflow.set_tracking_uri(old_tracking)
        mlflow.set_registry_uri(old_registry)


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
    with _store(tracking_uri) as mlflow:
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
    with _store(tracking_uri) as mlflow:
        version = mlflow.register_model(f"models:/{model_id}", name, tags={"servonet.role": role})
        mlflow.MlflowClient(tracking_uri, registry_uri=tracking_uri).set_registered_model_alias(
            name, alias, version.version
        )
    reg = RegisteredPolicy(name, int(version.version), f"models:/{name}/{version.version}", run, model_id, alias)
    return reg.as_dict() | {"alias_uri": f"models:/{name}@{alias}"}


def _parse(uri: str) -> tuple[str, str | None, str | None]:
    """``models:/name@alias`` -> (name, alias, None); ``models:/name/3`` -> (name, None, "3")."""
    rest = uri[len(_MODELS) :]
    if "@" in rest:
        name, alias = rest.split("@", 1)
        return name, alias, None
    name, _, version = rest.partition("/")
    if not name or not version.isdigit():
        raise PolicyError(f"{uri}: give models:/<name>@<alias> or models:/<name>/<version>")
    return name, None, version


def fetch_policy(
    uri: str, tracking_uri: str, cache_dir: str | Path | None = None, key: str = "paths.mlflow_uri"
) -> tuple[Path, RegisteredPolicy]:
    """Resolves a ``models:/`` URI in the store at ``tracking_uri`` and downloads the model folder.

    Args:
        uri: ``models:/name@alias`` or ``models:/name/version``.
        tracking_uri: the store to look in (a ``sqlite:///`` file must exist: none is created).
        cache_dir: downloads go to ``<cache_dir>/<store hash>/<name>/<version>`` and are reused
            (default: a new temp folder).
        key: the config key that set ``tracking_uri``, for messages.

    Returns:
        ``(model folder, the resolved version)``.

    Raises:
        PolicyError: no store there, or the name, alias or version is not registered in it.
    """
    name, alias, version = _parse(uri)
    try:
        require_store(tracking_uri, key)
    except ConfigError as exc:
        raise PolicyError(f"{uri}: {exc}") from None
    with _store(tracking_uri) as mlflow:
        client = mlflow.MlflowClient(tracking_uri, registry_uri=tracking_uri)
        try:
            mv = client.get_model_version_by_alias(name, alias) if alias else client.get_model_version(name, version)
        except Exception as exc:  # noqa: BLE001 - MLflow raises RestException / MlflowException variants
            known = [m.name for m in client.search_registered_models()]
            raise PolicyError(
                f"{uri}: not in the registry at {tracking_uri} ({key}); registered models there: {known or 'none'} "
                f"({type(exc).__name__}); register one with servonet-export ... register=true"
            ) from None
        root = Path(cache_dir) if cache_dir else Path(tempfile.mkdtemp(prefix="servonet-policy-"))
        store = hashlib.sha1(tracking_uri.encode()).hexdigest()[:10]  # another store's v1 is another model
        local = root / store / name / str(mv.version)  # a version never changes: downloaded once
        if not (local / "MLmodel").is_file():
            local.mkdir(parents=True, exist_ok=True)
            mlflow.artifacts.download_artifacts(artifact_uri=f"models:/{name}/{mv.version}", dst_path=str(local))
    # the sqlite registry leaves ModelVersion.model_id empty; its source is the LoggedModel's models:/<model_id>
    model_id = mv.model_id or (mv.source[len(_MODELS) :] if str(mv.source).startswith(_MODELS) else None)
    return local, RegisteredPolicy(name, int(mv.version), f"models:/{name}/{mv.version}", mv.run_id, model_id, alias)


def policy_files(folder: Path) -> tuple[Path, Path]:
    """``(model.onnx, policy.json)`` of an exported folder or of a downloaded MLflow model folder."""
    if (folder / "MLmodel").is_file():  # the onnx flavor's data file is model.onnx too
        return folder / ONNX_FILE, folder / _EXTRA / POLICY_FILE
    return folder / ONNX_FILE, folder / POLICY_FILE
