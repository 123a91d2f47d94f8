"""Helpers on config nodes: typed schemas, whole-config validation, flat keys.

Every stage reads its Hydra node through :func:`as_schema`, so a node that
came from YAML, a plain dict (tests, notebooks) or an already built dataclass
is validated the same way: unknown keys, wrong types and the schemas' own
``__post_init__`` range checks fail here, before anything moves.
:func:`flatten` is the one flattener of nested mappings (MLflow params and metrics).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeVar, cast

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue, OmegaConfBaseException

from servonet.errors import ConfigError

__all__ = ["as_schema", "flatten", "flatten_config", "validate_config"]

T = TypeVar("T")


def as_schema(node: Any, schema: type[T]) -> T:
    """A config node (dataclass, dict or DictConfig) as a validated ``schema`` instance.

    A DictConfig's interpolations are resolved where the node sits (``${paths.root_dir}``
    points outside it), before it is merged into the schema; a DictConfig already typed
    as ``schema`` (a node Hydra composed against it) is built directly, running the same
    ``__post_init__`` checks.

    Raises:
        ConfigError: a key is unknown or a value has the wrong type.
    """
    if isinstance(node, schema):
        return node
    try:
        if isinstance(node, DictConfig) and OmegaConf.get_type(node) is schema:
            # composed against this schema already (keys and types checked): build it, ~30x faster than a merge
            return cast(T, OmegaConf.to_object(node))
        if isinstance(node, DictConfig):  # resolve ${paths.root_dir} & co. against the whole config first
            node = OmegaConf.to_container(node, resolve=True)
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
        return cast(T, OmegaConf.to_object(merged))
    except ConfigError:  # a schema's own range check: already names the field and the range
        raise
    except Exception as exc:  # omegaconf raises several error types
        raise ConfigError(f"config for {schema.__name__} is invalid: {exc}") from exc


def validate_config(cfg: Any, keys: tuple[str, ...] | None = None) -> None:
    """Builds every typed schema in a composed config, so each ``__post_init__`` range check runs.

    Call it before anything moves: a value out of range then fails with nothing started.

    Args:
        cfg: a composed config (DictConfig); anything else (dicts, dataclasses) is left alone.
        keys: only these top-level nodes (those present); None: the whole config.

    Raises:
        ConfigError: a value out of range (naming ``Schema.field``), a mandatory value left
            unset (naming its key) or a value that does not convert.
    """
    if not isinstance(cfg, DictConfig):
        return
    nodes = [cfg] if keys is None else [cfg[k] for k in keys if isinstance(cfg.get(k), DictConfig)]
    try:
        for node in nodes:
            OmegaConf.to_object(node)
    except ConfigError:
        raise
    except MissingMandatoryValue as exc:
        raise ConfigError(f"{exc.full_key} is not set: give {exc.full_key}=... on the command line") from None
    except OmegaConfBaseException as exc:
        raise ConfigError(f"config key {exc.full_key or '?'}: {str(exc).splitlines()[0]}") from None


def flatten(node: Mapping[str, Any], sep: str = ".") -> dict[str, Any]:
    """``{"a": {"b": 1}, "c": [1, 2]}`` -> ``{"a.b": 1, "c": [1, 2]}`` (lists and empty mappings kept whole)."""
    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping) and value:
            for key, child in value.items():
                walk(f"{prefix}{sep}{key}" if prefix else str(key), child)
        else:
            flat[prefix] = value

    walk("", node)
    return flat


def flatten_config(cfg: DictConfig | Mapping[str, Any]) -> dict[str, str]:
    """Resolved config as ``{"model.dense_units": "500", ...}`` (values as text, ``hydra`` left out)."""
    if isinstance(cfg, DictConfig):
        container = cast(dict[str, Any], OmegaConf.to_container(cfg, resolve=True))
    else:
        container = {str(k): v for k, v in cfg.items()}
    container.pop("hydra", None)
    return {key: str(value) for key, value in flatten(container).items()}
