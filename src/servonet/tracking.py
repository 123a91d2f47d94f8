"""Where MLflow keeps things: the one place that creates servonet's experiments.

With the default ``sqlite:///runs/mlflow.db`` tracking URI, MLflow would put
artifacts under ``./mlruns`` of whatever folder a command ran in; every
experiment servonet creates puts them next to the database instead
(``runs/mlartifacts``), so nothing needs a server and nothing lands in the tree.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # mlflow is imported where it is used: importing servonet.tracking stays cheap
    from mlflow import MlflowClient

__all__ = ["DEFAULT_TRACKING_URI", "default_artifact_location", "experiment_id"]

DEFAULT_TRACKING_URI = "sqlite:///runs/mlflow.db"
_SQLITE_PREFIX = "sqlite:///"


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
