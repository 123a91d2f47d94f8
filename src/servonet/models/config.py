"""Typed Hydra schema of the CNN (``conf/model/*.yaml``).

Registered by :func:`register` as ``model/schema``; every ``conf/model`` option
lists it first in its defaults, so a mistyped key fails at composition.
"""

from __future__ import annotations

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

__all__ = ["ModelConfig", "register"]


@dataclass
class ModelConfig:
    """Architecture of :class:`servonet.models.VelocityCNN` (thesis §4.2.4, §6.1–6.2).

    The input size is not part of it: it is ``data.image_hw``, the one source of
    the network's input size.

    Attributes:
        conv_filters: output channels of each conv block (conv + ReLU + 2×2 max-pool).
        kernel_size: square convolution kernel side, px (padding "same").
        dense_units: width of the hidden fully connected ReLU layer.
        dropout: dropout probability in the head, in [0, 1).
    """

    conv_filters: list[int] = MISSING
    kernel_size: int = 3
    dense_units: int = MISSING
    dropout: float = 0.0


def register(cs: ConfigStore) -> None:
    """Stores the model schema in Hydra's ConfigStore."""
    cs.store(group="model", name="schema", node=ModelConfig)
