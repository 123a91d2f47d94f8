"""Helpers on config nodes: a node as its typed schema.

Every stage reads its Hydra node through :func:`as_schema`, so a node that
came from YAML, a plain dict (tests, notebooks) or an already built dataclass
is validated the same way: unknown keys, wrong types and the schemas' own
``__post_init__`` range checks fail here, before anything moves.
"""

from __future__ import annotations

from typing import Any, TypeVar, cast

from omegaconf import OmegaConf

from servonet.errors import ConfigError

__all__ = ["as_schema"]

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
