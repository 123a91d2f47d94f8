"""What the die's image tells the loop beside the networks (issue 12; ours): one detection a tick.

The loop's geometric knowledge: FK's pose history (:mod:`servonet.control.tcp_history`: where the
tool was when a late frame was taken), the yaw from the die's edges (:mod:`servonet.control.image_yaw`:
the turn, and the networks' output turned to the base frame) and, below the hand-over, the die's
lateral offset (:mod:`servonet.control.image_xy`). The die is detected once per frame where both
use the same thresholds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from servonet.control.config import ControlConfig
from servonet.control.image_xy import ImageXY, reference_of
from servonet.control.image_yaw import ImageYaw
from servonet.control.policies import Predictor, describe_predictor
from servonet.control.tcp_history import TcpHistory
from servonet.devices import Frame

__all__ = ["ImageGeometry"]


class ImageGeometry:
    """The image yaw, the image xy and the pose history they read.

    Args:
        cfg: the control settings (``image_yaw``, ``image_xy``, ``arrival_z_mm``).
        finisher: the predictor that drives below the hand-over (the refine policy, else the
            coarse one): its reference view feeds the image xy.

    Raises:
        PolicyError: ``cfg.image_xy`` is on and ``finisher`` has no reference view that serves
            (:class:`~servonet.control.image_xy.ImageXY`).
    """

    def __init__(self, cfg: ControlConfig, finisher: Predictor):
        self.cfg = cfg
        self.image_yaw = ImageYaw(cfg.image_yaw)
        reference = reference_of(finisher) if cfg.image_xy.enabled else None
        self.image_xy = ImageXY(cfg.image_xy, reference, cfg.arrival_z_mm, describe_predictor(finisher))
        self.history = TcpHistory()

    def reset(self) -> None:
        """Forgets the committed yaw, the last image offset and the pose history."""
        for part in (self.image_yaw, self.image_xy, self.history):
            part.reset()

    def observe(self, now_s: float, xyz_mm: np.ndarray, yaw_deg: float) -> None:
        """Records this tick's FK (see :meth:`TcpHistory.observe`)."""
        self.history.observe(now_s, xyz_mm, yaw_deg)

    def read(
        self, v_pred: np.ndarray, frame: Frame, image: np.ndarray, yaw_deg: float, tcp_xyz_mm: np.ndarray
    ) -> tuple[np.ndarray, float | None, np.ndarray | None]:
        """What this frame says.

        Args:
            v_pred: (6,) the network's output for ``image``.
            frame: the camera frame (its capture time).
            image: (H, W, 3) uint8 the image the network saw (corrected or not).
            yaw_deg: the tool's yaw from the working orientation now, deg.
            tcp_xyz_mm: (3,) the TCP's position now, base frame, mm.

        Returns:
            ``(v_base, yaw_rate_deg_s, offset_mm)``: the output turned to the base frame
            (:meth:`ImageYaw.apply`), the yaw rate (None: no turn), the die's xy offset from
            under the TCP (None: the network's drives; :meth:`ImageXY.offset_mm`).
        """
        then = self.history.at(frame.t_s)
        z_mm = float(tcp_xyz_mm[2])
        seen_yaw, blobs = self._detect(image, z_mm)
        v_base, turn = self.image_yaw.apply(v_pred, seen_yaw, yaw_deg, float(then[3]))
        offset = None
        if self.image_xy.applies(z_mm):
            offset = self.image_xy.offset_mm(blobs, then, np.asarray(tcp_xyz_mm)[:2], frame.t_s)
        return v_base, turn, offset

    def _detect(self, image: np.ndarray, z_mm: float) -> tuple[Any, list[Any]]:
        """The die for the image yaw (None where off or not found) and every blob for the image xy.

        One detection where both use the same thresholds (the image xy: its reference view's;
        the yaw's die is the largest blob).
        """
        from servonet.vision import detect_blobs, detect_die  # lazy: OpenCV loads at the first detection

        yaw_cfg = self.cfg.image_yaw.detect if self.cfg.image_yaw.enabled else None
        reference = self.image_xy.reference
        xy_cfg = reference.detect if reference is not None and self.image_xy.applies(z_mm) else None
        blobs = detect_blobs(image, xy_cfg) if xy_cfg is not None else []
        if yaw_cfg is None:
            return None, blobs
        if xy_cfg == yaw_cfg:
            return (blobs[0] if blobs else None), blobs
        return detect_die(image, yaw_cfg), blobs
