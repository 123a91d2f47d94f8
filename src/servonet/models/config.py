"""Typed Hydra schema of the CNN (``conf/model/*.yaml``).

Registered by :func:`register` as ``model/schema``; every ``conf/model`` option
lists it first in its defaults, so a mistyped key fails at composition.
"""

from __future__ import annotations

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.errors import ConfigError
from servonet.heads import HEADS, OFFSET
from servonet.validation import check_choice, check_range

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
        head: what the 6 outputs regress (:mod:`servonet.heads`): ``direction`` (the thesis's
            normalized twist, driven at constant gains) or ``offset`` (the remaining offset to
            the arrival pose, driven by the proportional law of ``control.offset``).
        offset_scale_mm: offset head: the linear outputs are offset_mm / this, mm (~ the
            largest offsets of the data: 100 for the coarse grid's ~175 mm descent, 25 for refine).
        offset_scale_deg: offset head: the angular outputs are rotation_deg / this, deg.
        offset_near_mm: offset head: each frame's squared error is weighted by
            ``(c / (|dz| + c))²`` with ``c`` this and ``dz`` its label's height left to the
            arrival, mm, so the last millimetres (whose offsets are a tiny part of a plain MSE)
            count as much as the far frames: a relative error. null: the plain MSE.
    """

    conv_filters: list[int] = MISSING
    kernel_size: int = 3
    dense_units: int = MISSING
    dropout: float = 0.0
    head: str = "direction"
    offset_scale_mm: float = 100.0
    offset_scale_deg: float = 10.0
    offset_near_mm: float | None = None

    def __post_init__(self) -> None:
        check_choice(self, "head", HEADS)
        check_range(self, "offset_scale_mm", 0.0, lo_open=True)
        check_range(self, "offset_scale_deg", 0.0, lo_open=True)
        check_range(self, "offset_near_mm", 0.0, lo_open=True, allow_none=True)
        if self.offset_near_mm is not None and self.head != OFFSET:
            raise ConfigError(
                f"ModelConfig.offset_near_mm={self.offset_near_mm} weighs the offset head's loss; head={self.head!r}"
            )


def register(cs: ConfigStore) -> None:
    """Stores the model schema in Hydra's ConfigStore."""
    cs.store(group="model", name="schema", node=ModelConfig)
