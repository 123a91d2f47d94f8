"""The compared controllers of ``servonet-evaluate`` (``conf/baseline/*.yaml``, under ``baselines.<name>``).

Each baseline is one row of the report: a kind (the two networks, the coarse one alone, the
IBVS peer), its own policies and control overrides where it has them (issue 12: heads and laws
side by side in one evaluation), and the IBVS peer's settings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING

from servonet.errors import ConfigError
from servonet.heads import HEADS
from servonet.validation import check_choice
from servonet.vision.config import DieDetectConfig

__all__ = ["BASELINE_KINDS", "BaselineConfig", "IBVSConfig", "PolicyPathsConfig"]

BASELINE_KINDS = ("two_network", "coarse_only", "ibvs")


@dataclass
class IBVSConfig(DieDetectConfig):
    """Classical image-based visual servoing peer (OpenCV die detection, :class:`DieDetectConfig`'s thresholds).

    Features: centroid ``(x, y)`` in normalized image coordinates and the area
    feature ``a_n = Z* sqrt(a*/a)`` (mm), whose interaction matrix for a
    translating camera over a plane parallel to the image is
    ``[[-1/Z, 0, x/Z], [0, -1/Z, y/Z], [0, 0, -1]]`` with ``Z = a_n``.

    Attributes:
        teach_step_mm: TCP displacement of the teach/calibration moves, mm.
        gain_zero: adaptive gain λ(0) at zero error, 1/s.
        gain_inf: adaptive gain λ(∞) at large error, 1/s.
        gain_slope: λ'(0), slope of the gain at zero error.
        move_timeout_s: limit of each teach move, s.
    """

    teach_step_mm: float = 3.0
    gain_zero: float = 4.0
    gain_inf: float = 0.5
    gain_slope: float = 30.0
    move_timeout_s: float = 30.0


@dataclass
class PolicyPathsConfig:
    """Exported policies (folders or ``models:/name@alias``).

    Attributes:
        coarse: the coarse policy.
        refine: the refine policy (needed by ``two_network``).
    """

    coarse: str | None = None
    refine: str | None = None


@dataclass
class BaselineConfig:
    """One controller compared in the same world.

    Attributes:
        kind: ``two_network`` (coarse above h, refine below), ``coarse_only``
            (the coarse network all the way), or ``ibvs`` (classical peer).
        label: name in the report's tables and plots.
        episodes: run only the first this many placements of each scenario
            (null: all), so a slow peer can share the same world on fewer episodes.
        ibvs: settings of the ``ibvs`` kind (its detector and move timeout also serve the mount calibration).
        calibrate_mount: network kinds: run the mount calibration
            (:func:`servonet.evaluation.mount_calibration.calibrate_mount`) on each episode's rig, in
            its world, before servoing, and shift every frame by the correction; the policy that
            ends the approach (refine, else coarse) must carry a ``reference_view``. ``ibvs``: its
            teach step (its own calibration) sees the episode's mount, else the nominal cell.
        policy: network kinds: this baseline's own policies (e.g. a pair with the offset head
            beside the root ``policy``'s direction pair); a role left null drives the root
            ``policy``'s (so ``policy.refine`` alone swaps only the refine network).
        control: overrides merged into the control config for this baseline's episodes (e.g.
            ``{direction_law: fk_height}`` for one two-network row while IBVS keeps the gains);
            a scenario's own ``control`` overrides are merged after them (the scenario's condition
            holds for every baseline).
        head: network kinds: the output head (``direction`` | ``offset``) every network it drives
            must have, checked when the policies load (null: any), so a row named for a head cannot
            silently drive the root's other pair.
    """

    kind: str = MISSING
    label: str = ""
    episodes: int | None = None
    ibvs: IBVSConfig = field(default_factory=IBVSConfig)
    calibrate_mount: bool = False
    policy: PolicyPathsConfig = field(default_factory=PolicyPathsConfig)
    control: dict[str, Any] = field(default_factory=dict)
    head: str | None = None

    def __post_init__(self) -> None:
        if self.head is not None:
            check_choice(self, "head", HEADS)
        if self.kind == "ibvs" and (self.policy.coarse or self.policy.refine):
            raise ConfigError(f"BaselineConfig.policy={self.policy} is set, but the ibvs kind drives no policy")
