"""``models:/`` URIs of registered policies: resolved against a given store and downloaded.

:func:`fetch_policy` resolves ``models:/name@alias`` (or ``models:/name/3``) in
the store at a tracking URI and downloads the model folder through MLflow, so
:meth:`servonet.deploy.Policy.load` takes a registry URI where it takes a folder.
"""

from __future__ import annotations

import hashlib
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from servonet.errors import ConfigError, PolicyError
from servonet.tracking import require_store

__all__ = ["MODELS_PREFIX", "RegisteredPolicy", "fetch_policy", "mlflow_store"]

MODELS_PREFIX = "models:/"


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


@contextmanager
def mlflow_store(tracking_uri: str) -> Iterator[Any]:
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


def _parse(uri: str) -> tuple[str, str | None, str | None]:
    """``models:/name@alias`` -> (name, alias, None); ``models:/name/3`` -> (name, None, "3")."""
    rest = uri[len(MODELS_PREFIX) :]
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
    with mlflow_store(tracking_uri) as mlflow:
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
    model_id = mv.model_id or (mv.source[len(MODELS_PREFIX) :] if str(mv.source).startswith(MODELS_PREFIX) else None)
    return local, RegisteredPolicy(name, int(mv.version), f"models:/{name}/{mv.version}", mv.run_id, model_id, alias)
