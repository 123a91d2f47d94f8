"""The lateral offset from the die's image below the hand-over (issue 12; ours): geometric knowledge in the loop.

Below the hand-over the die fills much of the frame and where its image sits says where it is,
far better than a network's direction does there (the refine net's lateral output near z_a limits
the precision: README). The refine policy's reference view (:mod:`servonet.vision.reference`, measured on its
training data at export, camera-model-free) gives per TCP height z the die's image with the TCP over
it, ``p0(z)``, and how it moves per mm of offset, ``J(z)``; a die seen at ``p`` in a frame taken at
TCP height z then lies ``J(z)^-1 (p - p0(z))`` mm from under the TCP (base xy at the working yaw;
turned by the tool's yaw then, as the networks' output is, :func:`~servonet.control.image_yaw.to_base_frame`:
the image turns about ``p0``, the tool axis). The frame is some periods old (a USB endoscope: 1-3 at
30 fps): the offset now is that minus the TCP's move since (:class:`~servonet.control.tcp_history.TcpHistory`).
Below ``below_mm`` above z_a the proportional law (the offset head's, or ``fk_height``'s) drives on
this lateral offset instead of the network's and on FK's height above z_a (the offset head's own dz
ran ahead of the image's lateral: vary_all, 200 placements, 67.5 % with it, 97.0 % with FK's
here; FK's over the whole descent, 95.5 %, held two nominal ones at the top); above it and
without a die that counts, the networks drive and gate presence as before.

A blob in the frame (:func:`servonet.vision.detect_blobs`) counts only where it can be the die:
not cut by the border, square (it fills ``min_fill`` of its minimum-area rectangle, whose sides
are within ``min_aspect`` of each other, and is no rounder than ``max_circularity``: a bright
cylinder's disc reads ~0.9, a box is oblong), its area within ``area_ratio`` of the reference's
at that height, the offset it implies within ``max_offset_mm``; of those, the one nearest under
the TCP drives. A frame in which none
counts keeps the last one that did, for up to ``hold_s`` after it was taken (the die does not
move: that offset minus the TCP's move since); past it the network's offset drives, as without
this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from servonet.control.image_yaw import to_base_frame
from servonet.errors import ConfigError, PolicyError
from servonet.validation import check_each_in_range, check_range

if TYPE_CHECKING:
    from servonet.vision.die import DieFeatures
    from servonet.vision.reference import ReferenceView

__all__ = ["ImageXY", "ImageXYConfig", "reference_of"]

_HEIGHT_SLACK_MM = 1.0  # the reference heights are band centres (reference_view.band_mm)
_EXTRAPOLATE_MM = 10.0  # how far above the reference's top height its view is extrapolated


@dataclass
class ImageXYConfig:
    """``control.image_xy``: the lateral offset from the die's image below the hand-over.

    Attributes:
        enabled: drive the proportional law on the image's lateral offset below ``below_mm``
            (needs the refine policy's reference view with its Jacobian: ``servonet-export``
            keeps it; a direction network only under ``direction_law=fk_height``).
        below_mm: the height above z_a under which it applies, mm (22: from the hand-over at
            h = 40 on). The reference view (its heights: ``reference_view.heights_above_arrival_mm``,
            0, 8, 16) must start at z_a and reach within 10 mm of it; above its top height the
            view is extrapolated (the die's 1/sqrt(area) linearly in z, J with sqrt(area), p0 the top's).
        max_offset_mm: a blob implying a larger lateral offset does not count, mm.
        min_fill: a blob filling less of its minimum-area rectangle does not count (the die's
            top face ~0.99 under the TCP, 0.80-0.87 ~10 mm off where the LED ring's fall-off darkens
            its far side; a merged or ragged blob less).
        min_aspect: a blob whose rectangle's short side is under this fraction of its long one
            does not count (the die 0.96-1 off the border on the sim's renders; in the varied
            world a white box beside the die read 0.84).
        max_circularity: a rounder blob does not count (``4π area / perimeter²``: a disc ~0.9, the
            die 0.41-0.79 on the sim's renders, a square at most 0.785).
        area_ratio: ``[low, high]``: a blob whose area over the reference's at that height lies
            outside does not count (the die's ~1/depth² size: a distractor, one merged with the
            die, or the die half out of view). In the varied world a die 5 % larger and nearer,
            blurred and over-exposed, read up to 1.36x near z_a; ~10 mm off, the LED ring's fall-off
            darkening its far side, 0.87x on the sim; a white box beside the die 0.64-0.75x.
        hold_s: how long after its frame was taken the last detection that counted keeps driving
            when the newer ones do not, s (0: not at all).
    """

    enabled: bool = False
    below_mm: float = 22.0
    max_offset_mm: float = 16.0
    min_fill: float = 0.7
    min_aspect: float = 0.9
    max_circularity: float = 0.85
    area_ratio: list[float] = field(default_factory=lambda: [0.8, 1.5])
    hold_s: float = 0.3

    def __post_init__(self) -> None:
        check_range(self, "below_mm", 0.0, 200.0, lo_open=True)
        check_range(self, "max_offset_mm", 0.0, 50.0, lo_open=True)
        check_each_in_range(self, "area_ratio", 0.0, 10.0, lo_open=True)
        if len(self.area_ratio) != 2 or not self.area_ratio[0] < 1.0 < self.area_ratio[1]:
            raise ConfigError(f"ImageXYConfig.area_ratio={self.area_ratio}: give [low, high] with low < 1 < high")
        check_range(self, "min_fill", 0.0, 1.0)
        check_range(self, "min_aspect", 0.0, 1.0)
        check_range(self, "max_circularity", 0.0, 1.0, lo_open=True)
        check_range(self, "hold_s", 0.0, 2.0)


class ImageXY:
    """The die's lateral offset from under the TCP, from a frame.

    Args:
        cfg: the settings.
        reference: the refine policy's reference view (None when off).
        arrival_z_mm: z_a, mm.
        where: the policy's files, for the error message.

    Raises:
        PolicyError: on, and the reference view is missing, has no (or a singular) Jacobian, or
            does not reach from z_a to ``below_mm`` above it.
    """

    def __init__(self, cfg: ImageXYConfig, reference: ReferenceView | None, arrival_z_mm: float, where: str):
        self.cfg = cfg
        self.reference = reference
        self.arrival_z_mm = float(arrival_z_mm)
        self.reset()
        if not cfg.enabled:
            return
        if reference is None or reference.jacobian_px_mm is None:
            raise PolicyError(
                f"control.image_xy needs the policy's reference view with its image Jacobian ({where}): "
                "re-export the policy with this servonet-export (reference_view.enabled=true), "
                "or set control.image_xy.enabled=false"
            )
        lo, hi = min(reference.heights_mm), max(reference.heights_mm)
        top = self.arrival_z_mm + cfg.below_mm
        if lo > self.arrival_z_mm + _HEIGHT_SLACK_MM or hi < top - _HEIGHT_SLACK_MM - _EXTRAPOLATE_MM:
            raise PolicyError(
                f"control.image_xy.below_mm={cfg.below_mm:g} needs the reference view from z = "
                f"{self.arrival_z_mm:g} to within {_EXTRAPOLATE_MM:g} mm of {top:g} mm, but {where} has it at "
                f"z = {list(reference.heights_mm)}: lower below_mm or re-export with "
                "reference_view.heights_above_arrival_mm reaching it"
            )
        self._z = np.asarray(reference.heights_mm, dtype=float)
        self._p0 = reference.uv_px()
        self._inv_sqrt_area = 1.0 / np.sqrt(np.asarray(reference.area_px, dtype=float))
        self._jac = np.asarray(reference.jacobian_px_mm, dtype=float)
        dets = np.linalg.det(self._jac)
        if not np.all(np.isfinite(dets)) or np.min(np.abs(dets)) < 1e-6:
            raise PolicyError(
                f"the reference view of {where} has a singular image Jacobian {self._jac.tolist()} px/mm: "
                "re-export the policy (its data must show the die off the TCP at the reference heights)"
            )

    def reset(self) -> None:
        """Forgets the last detection that counted."""
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None  # (frame time s, offset then, TCP xy then)

    def applies(self, z_mm: float) -> bool:
        """On, and the TCP (z, mm) is within ``below_mm`` of z_a."""
        return self.cfg.enabled and z_mm - self.arrival_z_mm <= self.cfg.below_mm

    def _at(self, z_mm: float) -> tuple[np.ndarray, np.ndarray, float]:
        """``p0`` (2,) px, ``J`` (2, 2) px/mm and the die's area px² at TCP height ``z_mm``.

        Between the reference's heights: interpolated, the die's 1/sqrt(area) linearly in z (its
        linear size goes as 1/depth), ``p0`` and ``J`` linearly (J's 1/depth: within ~1.5 % between
        heights 8 mm apart). Above the top height: 1/sqrt(area) on the line through the top two,
        J the top's scaled with sqrt(area), p0 the top's (the die under the TCP moves < 0.2 px
        over the reference's 16 mm).
        """

        def lerp(values: np.ndarray) -> np.ndarray:
            flat = values.reshape(len(self._z), -1)
            return np.array([np.interp(z_mm, self._z, flat[:, k]) for k in range(flat.shape[1])])

        top = self._z[-1]
        if z_mm <= top:
            area = 1.0 / float(lerp(self._inv_sqrt_area[:, None])[0]) ** 2
            return lerp(self._p0), lerp(self._jac).reshape(2, 2), area
        slope = (self._inv_sqrt_area[-1] - self._inv_sqrt_area[-2]) / (top - self._z[-2])
        inv_sqrt = float(self._inv_sqrt_area[-1] + slope * (z_mm - top))
        return self._p0[-1], self._jac[-1] * (self._inv_sqrt_area[-1] / inv_sqrt), 1.0 / inv_sqrt**2

    def offset_mm(
        self, blobs: list[DieFeatures], then: np.ndarray, now_xy_mm: np.ndarray, frame_t_s: float
    ) -> np.ndarray | None:
        """(2,) the die's base-frame xy offset from under the TCP now, mm; None when no blob counts.

        Args:
            blobs: the blobs in the frame (:func:`servonet.vision.detect_blobs` at the reference's
                thresholds, on the image the networks saw).
            then: (4,) the TCP's ``(x, y, z, yaw)`` (mm, deg) when the frame was taken.
            now_xy_mm: (2,) the TCP's base xy now, mm.
            frame_t_s: the frame's capture time on the rig's clock, s (the hold's age).
        """
        found = [off for off in (self._measure(b, then) for b in blobs) if off is not None]
        at_frame = min(found, key=lambda off: float(np.linalg.norm(off))) if found else None
        if at_frame is not None:
            self._last = (float(frame_t_s), at_frame, np.asarray(then[:2], dtype=float))
        elif self._last is None or frame_t_s - self._last[0] > self.cfg.hold_s:
            return None
        _, offset, tcp_then = self._last
        return offset - (np.asarray(now_xy_mm, dtype=float)[:2] - tcp_then)

    def _measure(self, seen: DieFeatures, then: np.ndarray) -> np.ndarray | None:
        """(2,) the blob's base-frame offset from under the TCP when the frame was taken, mm; None: not the die."""
        cfg = self.cfg
        if seen.on_border or seen.fill < cfg.min_fill or seen.aspect < cfg.min_aspect:
            return None
        if seen.circularity > cfg.max_circularity:
            return None
        p0, jac, area = self._at(float(then[2]))
        low, high = cfg.area_ratio
        if not low <= seen.area_px / area <= high:
            return None
        working = np.linalg.solve(jac, np.array([seen.u_px, seen.v_px]) - p0)
        at_frame = to_base_frame(np.r_[working, 0.0], float(then[3]))[:2]
        if float(np.linalg.norm(at_frame)) > self.cfg.max_offset_mm:
            return None
        return at_frame


def reference_of(predictor: Any) -> ReferenceView | None:
    """The predictor's reference view (``reference_view()``), None when it has none to give."""
    get = getattr(predictor, "reference_view", None)
    if get is None:
        return None
    try:
        return get()
    except PolicyError:
        return None
