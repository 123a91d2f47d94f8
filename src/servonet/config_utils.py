"""Helpers on config nodes: a node as its typed schema, a nested config as flat keys.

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

from servonet.errors import ConfigError

__all__ = ["as_schema", "flatten", "flatten_config"]

T = TypeVar("T")


def as_schema(node: Any, schema: type[T]) -> T:
    """A config node (dataclass, dict or DictConfig) as a validated ``schema`` instance.

    Raises:
        ConfigError: a key is unknown or a value has the wrong type.
    """
    if isinstance(node, schema):
        return node
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
        return cast(T, OmegaConf.to_object(merged))
    except Exception as exc:  # omegaconf raises several error types
        raise ConfigError(f"config for {schema.__name__} is invalid: {exc}") from exc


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
