"""MLflow in servonet: where experiments live, the tag vocabulary, sweeps, datasets, one-run logging.

With a ``sqlite:///`` tracking URI (``paths.mlflow_uri``, ``conf/paths/default.yaml``)
MLflow would put artifacts under ``./mlruns`` of whatever folder a command ran
in; every experiment servonet creates puts them next to the database instead
(``runs/mlartifacts`` by default), so nothing needs a server and nothing lands
in the tree. ``servonet-servo`` and ``servonet-evaluate`` log their one run each
through :func:`log_run`; training logs through Lightning's ``MLFlowLogger``
(:mod:`servonet.training.mlflow_logging`), into the same store; exported policies
are MLflow models of the training run (:mod:`servonet.deploy.registry`).

Tag vocabulary (every app, :func:`run_tags`): ``servonet.app`` (``train`` | ``export`` |
``servo`` | ``evaluate``) and ``servonet.<key>`` for the rest (``dataset_kind``,
``dataset_hash``, ``model``, ``role``, ``stop_reason``, ``policy.<slot>``...); a Hydra
``-m`` sweep adds ``servonet.sweep`` (the ``hparams_search`` option, else ``multirun``),
``servonet.sweep_id`` (one value per sweep: one selection in the UI,
``tags.servonet.sweep_id = '...'``) and ``servonet.sweep_job`` (:func:`sweep_tags`).
Experiments are created with ``mlflow.experimentKind`` set, so the MLflow 3 UI
opens them on its model-training view.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # mlflow is imported where it is used: importing servonet.tracking stays cheap
    from mlflow import MlflowClient

__all__ = [
    "TAG_PREFIX",
    "APP_TAG",
    "default_artifact_location",
    "store_lock",
    "require_store",
    "mark_experiment",
    "experiment_id",
    "run_tags",
    "policy_tags",
    "sweep_tags",
    "mlflow_dataset",
    "dataset_input",
    "log_run",
]

TAG_PREFIX = "servonet."
APP_TAG = TAG_PREFIX + "app"
EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
EXPERIMENT_KIND = "custom_model_development"  # the MLflow 3 UI's model-training view (not GenAI traces)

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


@contextmanager
def store_lock(tracking_uri: str) -> Iterator[None]:
    """Holds a file lock on a ``sqlite:///`` store, its tables created; other stores: no lock.

    Parallel sweep jobs (``launcher=joblib``, submitit, Ray) that open a new store or
    create the same experiment at the same moment would otherwise race MLflow's schema
    migration ("duplicate column name") or its experiment creation ("already exists").
    """
    if not tracking_uri.startswith(_SQLITE_PREFIX):
        yield
        return
    import fcntl

    import mlflow

    default_artifact_location(tracking_uri)  # the folder
    db = Path(tracking_uri[len(_SQLITE_PREFIX) :])
    with open(db.with_name(db.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        mlflow.MlflowClient(tracking_uri).search_experiments(max_results=1)  # creates/migrates the tables
        yield


def require_store(tracking_uri: str, key: str) -> None:
    """Raises unless ``tracking_uri`` can hold something to read (a ``sqlite:///`` file must exist).

    MLflow would silently create an empty database at a wrong path; a reader
    (``models:/`` lookup, notebook) should say where it looked instead.

    Args:
        tracking_uri: the MLflow tracking URI.
        key: the config key that set it, for the message.

    Raises:
        ConfigError: a ``sqlite:///`` URI whose file does not exist.
    """
    from servonet.errors import ConfigError

    if tracking_uri.startswith(_SQLITE_PREFIX) and not Path(tracking_uri[len(_SQLITE_PREFIX) :]).is_file():
        raise ConfigError(
            f"{key}={tracking_uri}: no MLflow store there (no such file); point {key} (or paths.root_dir) "
            "at the store the model was registered in"
        )


def mark_experiment(client: MlflowClient, exp_id: str) -> None:
    """Sets ``mlflow.experimentKind`` on an experiment that has none (the UI's training view)."""
    if EXPERIMENT_KIND_TAG not in client.get_experiment(exp_id).tags:
        client.set_experiment_tag(exp_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)


def experiment_id(client: MlflowClient, name: str, tracking_uri: str) -> str:
    """Id of the experiment ``name``, created with :func:`default_artifact_location` if missing.

    Args:
        client: an ``mlflow.MlflowClient`` for ``tracking_uri``.
        name: experiment name (e.g. ``servonet-servo``).
        tracking_uri: the client's tracking URI.
    """
    exp = client.get_experiment_by_name(name)
    if exp is not None:
        exp_id = exp.experiment_id
    else:
        exp_id = client.create_experiment(
            name, default_artifact_location(tracking_uri), tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND}
        )
    mark_experiment(client, exp_id)
    return exp_id


def run_tags(app: str, **values: Any) -> dict[str, str]:
    """``{"servonet.app": app, "servonet.<key>": str(value), ...}`` plus :func:`sweep_tags` (None values left out)."""
    tags = {APP_TAG: app} | {TAG_PREFIX + k: str(v) for k, v in values.items() if v is not None}
    return tags | sweep_tags()


def policy_tags(policies: Mapping[str, Mapping[str, Any] | None]) -> dict[str, Any]:
    """``{"policy.coarse": "servonet-coarse/3", "policy.coarse.run_id": ...}`` for :func:`run_tags`.

    Args:
        policies: slot -> the run record's policy info (``source``, ``registered``: the
            resolved registry version or None for a folder).
    """
    out: dict[str, Any] = {}
    for slot, info in policies.items():
        if not info:
            continue
        reg = info.get("registered")
        out[f"policy.{slot}"] = f"{reg['name']}/{reg['version']}" if reg else info.get("source")
        out[f"policy.{slot}.run_id"] = reg["run_id"] if reg else info.get("run_id")
    return out


def sweep_tags() -> dict[str, str]:
    """``servonet.sweep``, ``servonet.sweep_id`` and ``servonet.sweep_job`` of a running Hydra ``-m`` job, else ``{}``.

    The sweep id is the sweep folder's name plus a hash of its absolute path, the same
    for every job of one sweep whichever launcher runs them (in this process, joblib
    workers, SLURM or Ray).
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return {}
    hc = HydraConfig.get()
    folder = Path(str(hc.sweep.dir)).resolve()
    sweep_id = f"{folder.name}-{hashlib.sha1(str(folder).encode()).hexdigest()[:8]}"
    return {
        TAG_PREFIX + "sweep": str(hc.runtime.choices.get("hparams_search") or "multirun"),
        TAG_PREFIX + "sweep_id": sweep_id,
        TAG_PREFIX + "sweep_job": str(hc.job.num),
    }


def mlflow_dataset(folder: str | Path) -> Any:
    """A dataset folder as an ``mlflow.data`` dataset: its labels.csv, source = the folder, digest = its content hash.

    Args:
        folder: a complete servonet dataset folder (``meta.json``, ``labels.csv``).
    """
    import pandas as pd
    from mlflow.data.pandas_dataset import from_pandas

    from servonet.data.format import LABELS_FILE, content_hash, read_meta

    path = Path(folder).resolve()
    kind = read_meta(path).get("kind", "unknown")
    table = pd.read_csv(path / LABELS_FILE)
    with warnings.catch_warnings():  # its schema hint on integer columns (trajectory, cell) is about serving
        warnings.simplefilter("ignore", UserWarning)
        return from_pandas(table, source=str(path), name=f"{kind}/{path.name}", digest=content_hash(path))


def dataset_input(folder: str | Path, context: str) -> Any:
    """:func:`mlflow_dataset` as an ``mlflow.entities.DatasetInput`` for ``MlflowClient.log_inputs``.

    Args:
        folder: a complete servonet dataset folder.
        context: ``mlflow.data.context`` tag, e.g. ``training``.
    """
    from mlflow.entities import DatasetInput, InputTag

    # the entity mlflow.log_input builds; the client API (a Lightning-owned run) takes it as is
    return DatasetInput(mlflow_dataset(folder)._to_mlflow_entity(), tags=[InputTag("mlflow.data.context", context)])


def log_run(
    tracking_uri: str,
    experiment: str,
    *,
    params: Mapping[str, Any],
    metrics: Mapping[str, float],
    artifacts_dir: str | Path | None = None,
    tags: Mapping[str, str] | None = None,
    run_name: str | None = None,
    status: str = "FINISHED",
) -> str:
    """Logs one ended run: params, metrics (step 0), tags and a folder of artifacts.

    Args:
        tracking_uri: MLflow tracking URI.
        experiment: experiment name (created next to a sqlite store if missing).
        params: name -> value (as text, cut to MLflow's 500 characters).
        metrics: name -> number (names with spaces get ``_``).
        artifacts_dir: folder uploaded as the run's artifacts, or None.
        tags: run tags.
        run_name: MLflow run name (None: MLflow picks one).
        status: how the run ended (MLflow's ``FINISHED``, ``FAILED`` or ``KILLED``).

    Returns:
        The run id.
    """
    import mlflow
    from mlflow.entities import Metric, Param, RunTag

    client = mlflow.MlflowClient(tracking_uri)
    with store_lock(tracking_uri):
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
    client.set_terminated(run_id, status)
    return run_id
