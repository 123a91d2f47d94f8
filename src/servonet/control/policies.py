"""What the loop drives with: predictors and the coarse/refine pair.

Anything with ``predict(image) -> (6,)`` is a predictor: an exported policy
(:class:`servonet.deploy.Policy`), the IBVS peer, a script in a test. A
predictor may carry its own "no target, no motion" gate as a
``presence_threshold`` attribute (float, or None: none measured).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from servonet.control.switching import COARSE, REFINE
from servonet.errors import ConfigError

__all__ = ["ImageCorrection", "PolicyPair", "Predictor", "as_policy_pair"]

ImageCorrection = Callable[[np.ndarray, float], np.ndarray]
"""``(image (H, W, 3) uint8, TCP z mm) -> image`` the predictors see (the mount correction)."""


class Predictor(Protocol):
    """Anything that maps a camera frame to a raw 6-vector (a policy, a script, IBVS)."""

    def predict(self, image: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 RGB -> (6,) raw twist direction."""
        ...


@dataclass(frozen=True)
class PolicyPair:
    """The coarse network and the optional refine network (None: coarse throughout)."""

    coarse: Predictor
    refine: Predictor | None = None

    def for_role(self, role: str) -> tuple[str, Predictor]:
        """``(role actually used, predictor)`` for the role the switch chose."""
        if role == REFINE and self.refine is not None:
            return REFINE, self.refine
        return COARSE, self.coarse

    def all(self) -> list[Predictor]:
        """The predictors present."""
        return [p for p in (self.coarse, self.refine) if p is not None]

    def presence_thresholds(self, fallback: float, from_policy: bool) -> dict[str, float]:
        """Role -> the gate on ``||raw linear output||``.

        The predictor's own (``presence_threshold``) where it has one and ``from_policy``, else ``fallback``.
        """
        out = {}
        for role, p in ((COARSE, self.coarse), (REFINE, self.refine)):
            own = getattr(p, "presence_threshold", None) if from_policy else None
            out[role] = fallback if own is None else float(own)
        return out


def as_policy_pair(policies: Any) -> PolicyPair:
    """The policies as a :class:`PolicyPair`.

    Accepts a PolicyPair, a mapping ``{"coarse", "refine"}``, an object with
    ``.coarse``/``.refine`` attributes, or a single predictor (coarse only).
    """
    if isinstance(policies, PolicyPair):
        return policies
    if isinstance(policies, Mapping):
        if "coarse" not in policies:
            raise ConfigError(f"policies must have a 'coarse' entry, got keys {list(policies)}")
        return PolicyPair(policies["coarse"], policies.get("refine"))
    if hasattr(policies, "coarse"):
        return PolicyPair(policies.coarse, getattr(policies, "refine", None))
    if hasattr(policies, "predict"):
        return PolicyPair(policies)
    raise ConfigError(f"cannot use {type(policies).__name__} as policies: give coarse (and refine) predictors")
