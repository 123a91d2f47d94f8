"""The yaw servoed from the die's image (issue 12; ours): geometric knowledge in the loop.

The die's top face is a square, so its edges in the frame say how far the fingers are turned
from its faces, modulo 90°: the blob's edge angle (:func:`servonet.vision.detect_die`,
``angle_deg``) minus the angle it has with the fingers parallel (``goal_angle_deg``), folded into
[-45, 45), is the tool's yaw past the nearest aligned yaw (the endoscope looks down the tool's
axis, so a turn about base z turns the image by the same angle). The first measurement
commits to that aligned yaw; later ones update it to their nearest equivalent (modulo 90°) of
the committed one, so a die near 45° does not flip the turn from tick to tick; a frame without
the die, with its outline cut by the border, or smaller than ``min_area_px`` (a blob a few pixels
across reads tens of degrees of noise) keeps the commitment, and the committed yaw stays within
``45 + hysteresis_deg`` of the working orientation (past it: the equivalent nearest the working yaw),
the range the episode's preflight checked. The rate is ``ω_z = K (ψ_target − ψ)``, capped: the yaw
error decays as exp(−K t).

While the tool turns, the networks (trained at the working yaw: their data never turned) see
the scene turned about the image centre; their linear output is in the working yaw's frame, so
the loop turns it by the tool's yaw to the base frame (:func:`to_base_frame`). The same holds for
IBVS, whose image Jacobian was taught at the working yaw. A frame is some camera periods old when
it arrives (a USB endoscope: 1-3 at 30 fps), so both use the yaw the tool had when the frame was
taken (FK's yaw of the ticks before, interpolated at the frame's time:
:class:`~servonet.control.tcp_history.TcpHistory`), not the yaw now.
Turning each frame back instead (a warp by −ψ about the centre: on the sim the view at the working
yaw within 0.1 px, the corners lost) did no better in the varied world (vary_all, the first 50
placements: 92 %, against 94 % for the output's turn then and 92 % with this module's blob rule),
and turning only in the refine range, fast, much worse (44 %; README).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from servonet.devices import TCP_ANGULAR_SPEED_LIMIT_DEG_S
from servonet.kinematics import fold_yaw_deg
from servonet.validation import check_range
from servonet.vision.config import DieDetectConfig

if TYPE_CHECKING:
    from servonet.vision.die import DieFeatures

__all__ = ["ImageYaw", "ImageYawConfig", "to_base_frame"]

_DIE_SYMMETRY_DEG = 90.0


@dataclass
class ImageYawConfig:
    """``control.image_yaw``: the yaw servoed from the die's edges in the frame.

    Attributes:
        enabled: servo the yaw about base z from the image (false: the policies' own yaw, if any).
            Refused with a policy trained with rotation (it turns by itself).
        gain_per_s: K, 1/s: the yaw error decays as exp(−K t) below the cap.
        max_deg_s: yaw rate cap, deg/s. A turn about base z at the working orientation is a wrist
            motion (the flange axis is horizontal): from the §6.3.2 start poses J4 runs at up to
            ~4.6-4.8x the yaw rate (0.71 of its limit at 45 deg/s, 0.92 at 60, over 200 placements).
        goal_angle_deg: the die's edge angle in the frame (``angle_deg``) with the fingers parallel
            to its faces, deg in [-45, 45): 0 for an endoscope whose image axes are the tool's.
        min_area_px: the smallest die blob whose angle counts, px² (the die is ~2200 px² from the
            highest start, z = 195 mm): in the varied world a 36–200 px² blob read −36° to +27° from frame to
            frame, and snapping each reading to the nearest equivalent walked the commitment to 118°.
        hysteresis_deg: how far past ±45° from the working orientation the committed yaw may stay
            (a die near 45° keeps one side), deg; the preflight checks the arrival turned by at most 45°.
        detect: the die detector's thresholds (``conf/detect/die.yaml``).
    """

    enabled: bool = False
    gain_per_s: float = 4.0
    max_deg_s: float = 45.0
    goal_angle_deg: float = 0.0
    min_area_px: float = 400.0
    hysteresis_deg: float = 5.0
    detect: DieDetectConfig = field(default_factory=DieDetectConfig)

    def __post_init__(self) -> None:
        check_range(self, "gain_per_s", 0.0, 10.0, lo_open=True)  # K dt <= 0.5 at 50 ms
        check_range(self, "max_deg_s", 0.0, TCP_ANGULAR_SPEED_LIMIT_DEG_S, lo_open=True)
        check_range(self, "goal_angle_deg", -45.0, 45.0)
        check_range(self, "min_area_px", 0.0)
        check_range(self, "hysteresis_deg", 0.0, 20.0)


def to_base_frame(linear: np.ndarray, yaw_deg: float) -> np.ndarray:
    """(3,) a linear output in the working yaw's frame turned by the tool's yaw ``yaw_deg`` about base z."""
    c, s = np.cos(np.deg2rad(yaw_deg)), np.sin(np.deg2rad(yaw_deg))
    v = np.asarray(linear, dtype=float)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


class ImageYaw:
    """The committed aligned yaw and the rate toward it.

    Args:
        cfg: the settings.
    """

    def __init__(self, cfg: ImageYawConfig):
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        """Forgets the committed yaw (the next measurement commits)."""
        self.target_deg: float | None = None

    def usable(self, seen: DieFeatures | None) -> bool:
        """Whether a detection's edge angle counts: seen, not cut by the border, ``min_area_px`` or more."""
        return seen is not None and not seen.on_border and seen.area_px >= self.cfg.min_area_px

    def apply(
        self, v_pred: np.ndarray, seen: DieFeatures | None, yaw_deg: float, seen_at_deg: float
    ) -> tuple[np.ndarray, float | None]:
        """``(v_pred, None)`` when off; else its linear part in the base frame and this tick's yaw rate.

        Args:
            v_pred: (6,) a network's output (its linear part in the working yaw's frame, as the tool was
                when the frame was taken).
            seen: the die in the image the network saw (:func:`servonet.vision.detect_die` at
                ``cfg.detect``), None: not found.
            yaw_deg: the tool's yaw from the working orientation now (FK), deg.
            seen_at_deg: the tool's yaw when the frame was taken, deg
                (:class:`~servonet.control.tcp_history.TcpHistory`).

        Returns:
            ``(v, rate_deg_s)``: ``v`` with ``to_base_frame`` applied at the frame's yaw, and
            :meth:`rate_deg_s` of the die's edge angle (None when not :meth:`usable`).
        """
        if not self.cfg.enabled:
            return v_pred, None
        v = np.r_[to_base_frame(v_pred[:3], seen_at_deg), v_pred[3:]]
        angle = seen.angle_deg if seen is not None and self.usable(seen) else None
        return v, self.rate_deg_s(angle, yaw_deg, seen_at_deg)

    def rate_deg_s(self, angle_deg: float | None, yaw_deg: float, seen_at_deg: float | None = None) -> float:
        """The yaw rate about base z this tick, deg/s.

        Args:
            angle_deg: the die's edge angle in this frame (``DieFeatures.angle_deg``), deg;
                None: no usable outline (not seen, or cut by the border).
            yaw_deg: the tool's yaw from the working orientation now (FK), deg.
            seen_at_deg: the tool's yaw when the frame was taken, deg (None: ``yaw_deg``).

        Returns:
            ``K (ψ_target − ψ)`` capped at ``max_deg_s``; 0 before the first measurement.
        """
        if angle_deg is not None:
            past = float(fold_yaw_deg(angle_deg - self.cfg.goal_angle_deg, _DIE_SYMMETRY_DEG))
            aligned = (yaw_deg if seen_at_deg is None else seen_at_deg) - past
            if self.target_deg is not None:  # the equivalent nearest the committed one
                aligned += _DIE_SYMMETRY_DEG * round((self.target_deg - aligned) / _DIE_SYMMETRY_DEG)
            if abs(aligned) > _DIE_SYMMETRY_DEG / 2 + self.cfg.hysteresis_deg:  # out of the checked range
                aligned = float(fold_yaw_deg(aligned, _DIE_SYMMETRY_DEG))
            self.target_deg = aligned
        if self.target_deg is None:
            return 0.0
        rate = self.cfg.gain_per_s * (self.target_deg - yaw_deg)
        return float(np.clip(rate, -self.cfg.max_deg_s, self.cfg.max_deg_s))
