"""MLflow for the apps that are not Lightning's: where experiments live and how a run is logged.

With a ``sqlite:///`` tracking URI (``paths.mlflow_uri``, ``conf/paths/default.yaml``)
MLflow would put artifacts under ``./mlruns`` of whatever folder a command ran
in; every experiment servonet creates puts them next to the database instead
(``runs/mlartifacts`` by default), so nothing needs a server and nothing lands
in the tree. ``servonet-servo`` and ``servonet-evaluate`` log their one run each
through :func:`log_run`; training logs through Lightning's ``MLFlowLogger``
(:mod:`servonet.training.mlflow_logging`), into the same store.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # mlflow is imported where it is used: importing servonet.tracking stays cheap
    from mlflow import MlflowClient

__all__ = ["default_artifact_location", "experiment_id", "log_run"]

_SQLITE_PREFIX = "sqlite:///"
_MAX_PARAM_CHARS = 500  # MLflow's limit on a param value
_BATCH = 100  # MLflow's limit on params per log_batch call


def default_artifact_location(tracking_uri: str) -> str | None:
    """``file://<folder of the sqlite file>/mlartifacts`` for a ``sqlite:///`` URI.

    Also creates the sqlite file's folder, which SQLAlchemy does not.

    Returns:
        The artifact root URI, or None for other stores (the server decides).
    """
    if not tracking_uri.startswith(_SQLITE_PREFIX):
        return None
    db = Path(tracking_uri[len(_SQLITE_PREFIX) :]).resolve()
    db.parent.mkdir(parents=True, exist_ok=True)
    return (db.parent / "mlartifacts").as_uri()


def experiment_id(client: MlflowClient, name: str, tracking_uri: str) -> str:
    """Id of the experiment ``name``, created with :func:`default_artifact_location` if missing.

    Args:
        client: an ``mlflow.MlflowClient`` for ``tracking_uri``.
        name: experiment name (e.g. ``servonet-servo``).
        tracking_uri: the client's tracking URI.
    """
    exp = client.get_experiment_by_name(name)
    if exp is not None:
        return exp.experiment_id
    return client.create_experiment(name, default_artifact_location(tracking_uri))


def log_run(
    tracking_uri: str,
    experiment: str,
    *,
    params: Mapping[str, Any],
    metrics: Mapping[str, float],
    artifacts_dir: str | Path | None = None,
    tags: Mapping[str, str] | None = None,
    run_name: str | None = None,
) -> str:
    """Logs one finished run: params, metrics (step 0), tags and a folder of artifacts.

    Args:
        tracking_uri: MLflow tracking URI.
        experiment: experiment name (created next to a sqlite store if missing).
        params: name -> value (as text, cut to MLflow's 500 characters).
        metrics: name -> number (names with spaces get ``_``).
        artifacts_dir: folder uploaded as the run's artifacts, or None.
        tags: run tags.
        run_name: MLflow run name (None: MLflow picks one).

    Returns:
        The run id.
    """
    import mlflow
    from mlflow.entities import Metric, Param, RunTag

    client = mlflow.MlflowClient(tracking_uri)
    run = client.create_run(experiment_id(client, experiment, tracking_uri), run_name=run_name or None)
    run_id = run.info.run_id
    texts = [Param(str(k), str(v)[:_MAX_PARAM_CHARS]) for k, v in params.items()]
    for i in range(0, len(texts), _BATCH):
        client.log_batch(run_id, params=texts[i : i + _BATCH])
    numbers = [Metric(str(k).replace(" ", "_"), float(v), 0, 0) for k, v in metrics.items()]
    for i in range(0, len(numbers), _BATCH):
        client.log_batch(run_id, metrics=numbers[i : i + _BATCH])
    if tags:
        client.log_batch(run_id, tags=[RunTag(str(k), str(v)) for k, v in tags.items()])
    if artifacts_dir is not None:
        client.log_artifacts(run_id, str(artifacts_dir))
    client.set_terminated(run_id, "FINISHED")
    return run_id
