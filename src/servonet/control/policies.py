"""What the loop drives with: predictors and the coarse/refine pair.

Anything with ``predict(image) -> (6,)`` is a predictor: an exported policy
(:class:`servonet.deploy.Policy`), the IBVS peer, a script in a test. A
predictor may carry its own "no target, no motion" gate as a
``presence_threshold`` attribute (float, or None: none measured), and with it the
largest norm it gave on a blank table, ``presence_blank_max``. A predictor
with a ``head`` (:class:`servonet.heads.HeadSpec`) of kind ``offset`` predicts the
offset to the arrival pose and is driven by the proportional law; any other is a
direction predictor. The two heads may be paired (each network drives with its own
law); :func:`check_heads` refuses a head the control settings cannot drive.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from servonet.control.offset_law import FK_HEIGHT
from servonet.control.switching import COARSE, REFINE
from servonet.errors import ConfigError, PolicyError
from servonet.heads import OFFSET, head_of

__all__ = ["ImageCorrection", "PolicyPair", "Predictor", "as_policy_pair", "check_heads", "describe_predictor"]

ImageCorrection = Callable[[np.ndarray, float], np.ndarray]
"""``(image (H, W, 3) uint8, TCP z mm) -> image`` the predictors see (the mount correction)."""

_Z_TOLERANCE_MM = 1e-3


class Predictor(Protocol):
    """Anything that maps a camera frame to a raw 6-vector (a policy, a script, IBVS)."""

    def predict(self, image: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 RGB -> (6,) raw twist direction, or the offset ``[mm, deg]`` (offset head)."""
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

    def presence_gates(self, fallback: float, from_policy: bool) -> tuple[dict[str, float], dict[str, float]]:
        """Role -> the gate on ``||raw linear output||``, and role -> the floor of its release.

        The predictor's own gate (``presence_threshold``) where it has one and ``from_policy``, its
        release floored at its ``presence_blank_max`` (the largest norm it gave on its blank training
        frames; 0 without one); else ``fallback`` and no floor (0). Both feed
        :class:`~servonet.control.presence.PresenceLatch`.
        """
        gates, floors = {}, {}
        for role, p in ((COARSE, self.coarse), (REFINE, self.refine)):
            own = getattr(p, "presence_threshold", None) if from_policy else None
            blank = getattr(p, "presence_blank_max", None) if own is not None else None
            gates[role] = fallback if own is None else float(own)
            floors[role] = 0.0 if blank is None else float(blank)
        return gates, floors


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


def describe_predictor(predictor: Predictor) -> str:
    """The predictor's files (``<folder>/policy.json + model.onnx``), or its repr, for error messages."""
    where = getattr(predictor, "folder", None)
    return f"{where}/policy.json + model.onnx" if where is not None else repr(predictor)


def check_heads(pair: PolicyPair, control: Any) -> None:
    """Refuses a policy whose head the loop cannot drive with ``control``, before anything moves.

    A policy trained with rotation turns the yaw itself: refused under ``control.image_yaw``.
    ``control.image_xy`` feeds a proportional law: a direction policy under ``direction_law=gains``
    (its constant speed, no offset to replace) is refused under it.

    An offset policy servoes to the arrival height of its training data (policy.json
    ``head.arrival_z_mm``): under another ``control.arrival_z_mm`` its law converges above
    the arrival rule (never arriving) or stops short of its own target.

    Args:
        pair: the policies.
        control: the :class:`~servonet.control.config.ControlConfig`.

    Raises:
        PolicyError: naming the policy's files and both heights, or the two yaw sources.
    """
    for role, predictor in (("coarse", pair.coarse), ("refine", pair.refine)):
        head = head_of(predictor)
        if predictor is not None and head.yaw and control.image_yaw.enabled:
            raise PolicyError(
                f"the {role} policy ({describe_predictor(predictor)}) was trained with rotation and turns the yaw "
                "itself, but control.image_yaw.enabled servoes the yaw from the die's image: set "
                "control.image_yaw.enabled=false or drive with policies collected without rotation"
            )
        constant_speed = head.kind != OFFSET and control.direction_law != FK_HEIGHT
        if predictor is not None and constant_speed and control.image_xy.enabled:
            raise PolicyError(
                f"the {role} policy ({describe_predictor(predictor)}) is a direction policy driven at constant gains "
                "(control.direction_law=gains), but control.image_xy feeds the proportional law: set "
                "control.direction_law=fk_height or control.image_xy.enabled=false"
            )
        if predictor is None or head.kind != OFFSET or head.arrival_z_mm is None:
            continue
        if abs(head.arrival_z_mm - control.arrival_z_mm) > _Z_TOLERANCE_MM:
            raise PolicyError(
                f"the {role} policy ({describe_predictor(predictor)}) has an offset head that servoes to "
                f"z_a = {head.arrival_z_mm:g} mm "
                f"(its training data's grid.z_arrival_mm), but control.arrival_z_mm = {control.arrival_z_mm:g}: "
                f"its proportional law cannot end at the arrival rule; set control.arrival_z_mm="
                f"{head.arrival_z_mm:g} or retrain on data collected at z_a = {control.arrival_z_mm:g} mm"
            )
