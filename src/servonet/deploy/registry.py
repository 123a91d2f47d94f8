"""Exported policies in the MLflow model registry (``servonet-coarse`` / ``servonet-refine``).

A policy folder is logged as the artifact folder ``policy`` of an MLflow run
(the training run when its id is known, else a run in the export experiment)
and registered as a new version with an alias; ``models:/servonet-refine@champion``
then downloads it back for :meth:`servonet.deploy.Policy.load`.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mlflow import MlflowClient

from servonet.errors import PolicyError
from servonet.paths import default_paths
from servonet.tracking import experiment_id

__all__ = ["registered_name", "register_policy", "download_policy"]

_ARTIFACT_DIR = "policy"


def registered_name(role: str) -> str:
    """Registry name of a role: ``servonet-coarse`` / ``servonet-refine``."""
    return f"servonet-{role}"


def _client(tracking_uri: str | None) -> tuple[Any, MlflowClient, str]:
    import mlflow

    uri = tracking_uri or os.environ.get("MLFLOW_TRACKING_URI") or default_paths().mlflow_uri
    mlflow.set_tracking_uri(uri)
    return mlflow, mlflow.MlflowClient(uri), uri


def register_policy(
    folder: Path, role: str, alias: str, tracking_uri: str, experiment: str, run_id: str | None = None
) -> dict:
    """Logs ``folder`` and registers it as a new version of ``servonet-<role>`` with ``alias``.

    Args:
        folder: exported policy folder.
        role: ``coarse`` | ``refine``.
        alias: alias to point at the new version (e.g. ``champion``).
        tracking_uri: MLflow tracking URI (``paths.mlflow_uri``).
        experiment: experiment for a new run when ``run_id`` is None or unknown.
        run_id: training run to attach the artifacts to.

    Returns:
        ``{"name", "version", "alias", "uri", "run_id"}``.
    """
    _, client, uri = _client(tracking_uri)
    run = None
    if run_id:
        try:
            run = client.get_run(run_id)
        except Exception:  # noqa: BLE001 - unknown id in this store: fall back to an export run
            run = None
    if run is None:
        exp_id = experiment_id(client, experiment, uri)
        run = client.create_run(
            exp_id, tags={"servonet.kind": "export", "servonet.role": role, "servonet.training_run_id": str(run_id)}
        )
        client.set_terminated(run.info.run_id, "FINISHED")
    client.log_artifacts(run.info.run_id, str(folder), _ARTIFACT_DIR)
    name = registered_name(role)
    if not client.search_registered_models(filter_string=f"name = '{name}'"):
        client.create_registered_model(name)
    version = client.create_model_version(
        name, source=f"{run.info.artifact_uri}/{_ARTIFACT_DIR}", run_id=run.info.run_id
    )
    client.set_registered_model_alias(name, alias, version.version)
    return {
        "name": name,
        "version": int(version.version),
        "alias": alias,
        "uri": f"models:/{name}@{alias}",
        "run_id": run.info.run_id,
    }


def download_policy(uri: str, cache_dir: str | Path | None = None, tracking_uri: str | None = None) -> Path:
    """Downloads a registered policy folder.

    Args:
        uri: ``models:/name@alias`` or ``models:/name/version``.
        cache_dir: destination (default: a new temp folder).
        tracking_uri: MLflow tracking URI (default: ``$MLFLOW_TRACKING_URI``, else ``paths.mlflow_uri``).

    Raises:
        PolicyError: the name, alias or version is not in the registry.
    """
    mlflow, _, store = _client(tracking_uri)
    dst = Path(cache_dir) if cache_dir else Path(tempfile.mkdtemp(prefix="servonet-policy-"))
    dst.mkdir(parents=True, exist_ok=True)
    try:
        return Path(mlflow.artifacts.download_artifacts(artifact_uri=uri, dst_path=str(dst)))
    except Exception as exc:  # noqa: BLE001 - MLflow raises several types for a bad name/alias
        raise PolicyError(
            f"{uri}: cannot be fetched from the registry at {store} ({exc}); "
            "register it with servonet-export ... register=true"
        ) from None
