"""Typed settings of the workspace checks (``conf/workspace/default.yaml``) and of ``servonet-workspace``.

Registered by :func:`register` (called from :func:`servonet.schemas.register_all`):

* ``workspace/default_schema`` — :class:`WorkspaceConfig`, the group every app
  that moves the arm composes (``- workspace: default``): the table plane and
  clearance (the one source of the TCP's lowest height, also used by the safety
  supervisor's floor), the joint margin, the singularity threshold and the
  approach sampling step;
* ``workspace_schema`` — root of ``conf/workspace.yaml`` (:class:`WorkspaceAppConfig`).

Ranges are validated in ``__post_init__`` (a :class:`~servonet.errors.ConfigError`
naming the field, the value and the interval).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.errors import ConfigError
from servonet.kinematics import MECA500
from servonet.paths import PathsConfig
from servonet.validation import check_length, check_range

__all__ = [
    "ReachMapConfig",
    "SingularityConfig",
    "TablePlaneConfig",
    "WorkspaceAppConfig",
    "WorkspaceConfig",
    "register",
]


@dataclass
class TablePlaneConfig:
    """The table the TCP must never reach.

    Attributes:
        z_mm: height of the table plane in the base frame, mm (the simulated
            table top is at z = 0).
        clearance_mm: the TCP never goes below ``z_mm + clearance_mm``, whatever
            the arrival height says, mm (the fingertips reach 2 mm below the TCP).
    """

    z_mm: float = 0.0
    clearance_mm: float = 5.0

    def __post_init__(self) -> None:
        check_range(self, "z_mm", -500.0, 500.0)
        check_range(self, "clearance_mm", 0.0, 100.0)


@dataclass
class SingularityConfig:
    """How close to a singularity a pose the arm is sent to may be.

    Attributes:
        max_condition_number: largest condition number of the unit-consistent
            Jacobian (linear rows / ``length_scale_mm``) at a start, hover or
            arrival pose. 100 at orientation [0, 90, 0] is |J5| of about 7 deg
            (the wrist is singular at J5 = 0; kappa = 26 at the base pose).
        length_scale_mm: characteristic length L of the unit-consistent Jacobian, mm.
    """

    max_condition_number: float = 100.0
    length_scale_mm: float = 100.0

    def __post_init__(self) -> None:
        check_range(self, "max_condition_number", 1.0, None, lo_open=True)
        check_range(self, "length_scale_mm", 0.0, None, lo_open=True)


@dataclass
class WorkspaceConfig:
    """The workspace every target is checked against before anything moves.

    Attributes:
        table: the table plane and the TCP's clearance above it.
        joint_margin_deg: every joint of every checked pose stays this far inside
            its range, deg (the arm's own ranges, never widened).
        singularity: the conditioning threshold of start, hover and arrival poses.
        approach_step_mm: the straight line from a start to an arrival pose is
            checked every this many mm, with IK seeded along it, mm.
        seed_joints_deg: (6,) joints the IK of a first pose is seeded with, deg
            (home, where the arm is after homing).
    """

    table: TablePlaneConfig = field(default_factory=TablePlaneConfig)
    joint_margin_deg: float = 1.0
    singularity: SingularityConfig = field(default_factory=SingularityConfig)
    approach_step_mm: float = 5.0
    seed_joints_deg: list[float] = field(default_factory=lambda: [0.0] * 6)

    def __post_init__(self) -> None:
        check_range(self, "joint_margin_deg", 0.0, 20.0)
        check_range(self, "approach_step_mm", 0.0, 50.0, lo_open=True)
        check_length(self, "seed_joints_deg", 6)
        for j, (q, (lo, hi)) in enumerate(zip(self.seed_joints_deg, MECA500.joint_limits_deg, strict=True)):
            if not lo <= float(q) <= hi:
                raise ConfigError(
                    f"WorkspaceConfig.seed_joints_deg[{j}]={q!r} (J{j + 1}) is out of range: "
                    f"must be in [{lo:g}, {hi:g}]"
                )


@dataclass
class ReachMapConfig:
    """The table grid ``servonet-workspace`` maps.

    Attributes:
        x_mm: ``[lo, hi]`` along base x, mm.
        y_mm: ``[lo, hi]`` along base y, mm.
        step_mm: sample pitch, mm (the rectangle's edges are known to one step).
        approach: also check the approach from the grid's base pose at every
            sample (slower: one line per sample); the grid cells are always
            checked with their approach.
    """

    x_mm: list[float] = field(default_factory=lambda: [195.0, 315.0])
    y_mm: list[float] = field(default_factory=lambda: [-120.0, 120.0])
    step_mm: float = 2.0
    approach: bool = False

    def __post_init__(self) -> None:
        for name in ("x_mm", "y_mm"):
            check_length(self, name, 2)
            lo, hi = (float(v) for v in getattr(self, name))
            if not lo < hi:
                raise ConfigError(f"ReachMapConfig.{name}={list(getattr(self, name))}: must be [lo, hi] with lo < hi")
        check_range(self, "step_mm", 0.1, 50.0)


@dataclass
class WorkspaceAppConfig:
    """Root of ``servonet-workspace``.

    Attributes:
        workspace: the checks (group ``workspace``).
        grid: the grid whose cells are drawn and checked (group ``grid``): its
            ``z_arrival_mm`` is the arrival height mapped, its ``base_pose`` the
            approach start and orientation.
        sampling: the evaluation's sampling (group ``sampling``): its ``region``
            is drawn and checked.
        map: the table grid that is mapped.
        out: output folder (``reachable_region.png``, ``workspace.json``).
        paths: where servonet writes (``conf/paths``).
    """

    workspace: WorkspaceConfig = MISSING
    grid: Any = MISSING
    sampling: Any = MISSING
    map: ReachMapConfig = field(default_factory=ReachMapConfig)
    out: str = MISSING
    paths: PathsConfig = MISSING


def register(cs: ConfigStore) -> None:
    """Stores ``workspace/default_schema`` and ``workspace_schema``."""
    cs.store(group="workspace", name="default_schema", node=WorkspaceConfig)
    cs.store(name="workspace_schema", node=WorkspaceAppConfig)
