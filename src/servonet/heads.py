"""The network's output heads (issue 12): what the 6 outputs mean, in training, export and control.

* ``direction`` — the thesis's label: the normalized GetRtCartVel twist (unit linear and
  angular directions); the loop renormalizes it and applies constant gains.
* ``offset`` — the remaining offset from the frame's TCP pose to the trajectory's
  arrival (hover) pose, base frame: ``[dx, dy, dz]`` mm and the rotation vector
  ``[rx, ry, rz]`` deg that turns the TCP orientation into the arrival orientation. The
  network regresses it divided by ``offset_scale_mm`` / ``offset_scale_deg`` (outputs of
  order 1, as the direction head's); the loop multiplies back and runs a proportional law.

:class:`HeadSpec` is the one description, written into the checkpoint (``model``
hyper-parameters), the policy (``policy.json`` ``head``) and read back by the runtime.
A policy.json without ``head`` predates issue 12 and is a direction head.

``yaw`` (either head): the training data was collected with rotation (``grid.yaw_range_deg`` >
0), so the angular z output is the turn about base z to the fingers-parallel arrival (direction:
its sign; offset: the remaining yaw, deg) and the loop servoes it. Without it the angular outputs
are noise (every angular label ~0) and the loop holds the orientation. The x and y rotations are
never in the data: the loop holds them whatever the head.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from servonet.errors import ExportError, PolicyError

__all__ = ["HEADS", "DIRECTION", "OFFSET", "HEAD_KEYS", "HeadSpec", "split_model", "head_of"]

DIRECTION = "direction"
OFFSET = "offset"
HEADS = (DIRECTION, OFFSET)
HEAD_KEYS = ("head", "offset_scale_mm", "offset_scale_deg", "offset_near_mm")
"""The model config keys that describe the head (its outputs and their loss), not the architecture."""


@dataclass(frozen=True)
class HeadSpec:
    """One output head.

    Attributes:
        kind: ``direction`` | ``offset``.
        offset_scale_mm: offset head: network output = offset_mm / this (linear part), mm.
        offset_scale_deg: offset head: network output = rotation_deg / this (angular part), deg.
        arrival_z_mm: offset head: the arrival height z_a of the training data (the z the
            offset points to), mm; None until known (before export) and for the direction head.
        yaw: the training data turned the tool about base z (module docstring); False until
            known (before export) and for data without rotation.
    """

    kind: str = DIRECTION
    offset_scale_mm: float = 100.0
    offset_scale_deg: float = 10.0
    arrival_z_mm: float | None = None
    yaw: bool = False

    @property
    def scales(self) -> np.ndarray:
        """(6,) physical units per network output unit (ones for the direction head)."""
        if self.kind == DIRECTION:
            return np.ones(6)
        return np.array([self.offset_scale_mm] * 3 + [self.offset_scale_deg] * 3)

    def to_physical(self, raw: np.ndarray) -> np.ndarray:
        """(..., 6) network outputs -> the head's quantity (direction: unchanged; offset: mm, deg)."""
        return np.asarray(raw, dtype=float) * self.scales

    def to_target(self, physical: np.ndarray) -> np.ndarray:
        """(..., 6) labels in the head's units -> network targets (the inverse of :meth:`to_physical`)."""
        return np.asarray(physical, dtype=float) / self.scales

    @property
    def output_meaning(self) -> str:
        """What the graph's output is (policy.json ``output``)."""
        if self.kind == DIRECTION:
            return "raw (6,) [v1..v3 linear, v4..v6 angular direction]; the controller renormalizes"
        return "(6,) offset to the arrival pose, base frame: [mm, deg] / head.offset_scale_[mm|deg]"

    def exported(self, arrival_z_mm: float | None, run_dir: Path, yaw: bool = False) -> HeadSpec:
        """The head as a policy records it.

        The offset head with its training data's z_a; either head with whether its data turned
        the tool (``yaw``).

        Raises:
            ExportError: an offset head whose training record (``run_dir/metrics.json``) has no z_a.
        """
        if self.kind == DIRECTION:
            return replace(self, yaw=bool(yaw))
        if arrival_z_mm is None:
            raise ExportError(f"{run_dir / 'metrics.json'}: an offset head without arrival_z_mm; retrain it")
        return replace(self, arrival_z_mm=float(arrival_z_mm), yaw=bool(yaw))

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (policy.json ``head``)."""
        return asdict(self)

    @classmethod
    def from_policy_meta(cls, meta: Mapping[str, Any], where: str) -> HeadSpec:
        """The head a policy.json records (absent: a direction policy from before issue 12).

        Raises:
            PolicyError: naming ``where`` (the policy.json), when the entry is malformed: an
                unknown kind, or an offset head without positive scales and its arrival height.
        """
        entry = meta.get("head")
        if entry is None:
            return cls()
        if not isinstance(entry, Mapping) or entry.get("kind") not in HEADS:
            raise PolicyError(f"{where}: head={entry!r}; this runtime reads a head kind in {list(HEADS)}; re-export")
        yaw = entry.get("yaw", False)
        if not isinstance(yaw, bool):
            raise PolicyError(f"{where}: head yaw={yaw!r}; must be true or false; re-export")
        if entry["kind"] == DIRECTION:
            return cls(yaw=yaw)
        try:
            scale_mm, scale_deg = float(entry["offset_scale_mm"]), float(entry["offset_scale_deg"])
            arrival_z_mm = float(entry["arrival_z_mm"])
        except (KeyError, TypeError, ValueError):
            raise PolicyError(
                f"{where}: offset head {dict(entry)} lacks offset_scale_mm, offset_scale_deg or arrival_z_mm; re-export"
            ) from None
        if not (scale_mm > 0 and scale_deg > 0 and np.isfinite(arrival_z_mm)):
            raise PolicyError(f"{where}: offset head {dict(entry)}: scales must be > 0 and arrival_z_mm finite")
        return cls(OFFSET, scale_mm, scale_deg, arrival_z_mm, yaw)


def split_model(model: Mapping[str, Any]) -> tuple[dict[str, Any], HeadSpec]:
    """A model config / checkpoint ``model`` dict -> (the CNN's architecture kwargs, its head).

    Checkpoints from before issue 12 carry no head keys: a direction head.
    """
    arch = {k: v for k, v in model.items() if k not in HEAD_KEYS}
    defaults = HeadSpec()
    head = HeadSpec(
        str(model.get("head", defaults.kind)),
        float(model.get("offset_scale_mm", defaults.offset_scale_mm)),
        float(model.get("offset_scale_deg", defaults.offset_scale_deg)),
    )
    return arch, head


def head_of(predictor: Any) -> HeadSpec:
    """The head of anything the loop drives with: a policy's ``head``, else direction (IBVS, scripts)."""
    head = getattr(predictor, "head", None)
    return head if isinstance(head, HeadSpec) else HeadSpec()
