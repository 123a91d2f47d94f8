"""Distractors drawn onto a training frame, kept off the die (issue 11's clutter).

The varied world puts up to two objects on the table per trajectory, so a dataset holds
a few hundred distinct scenes with clutter; a policy trained on them still follows a
yellow or green object 25-55 mm from the die. This augmentation draws new objects
onto every augmented frame, as the endoscope would see them: each is a box or a
cylinder standing on the table (z = 0) at a distance from the die drawn as the varied
world draws it (centre to centre, at least the die's circumradius + clearance + its own
radius), projected through the frame's own camera (:mod:`servonet.data.frame_view`):
its side (the hull of its projected bottom and top faces) in a darker shade, then its
top face, in a colour of the clutter palette times a random shade, antialiased by
drawing at ``supersample`` x the size and area-averaging.

The die stays uncovered, in the image and not only on the table: an object whose drawn
pixels come within ``keep_out_px`` of the die's image (the projected hull of its
circumscribed cylinder, 5 % larger than its nominal edge) is drawn again elsewhere, and
after ``tries`` draws left out. On a blank frame (no die) objects go anywhere near the
trajectory's die position. Labels are unchanged: the die, the only thing they depend on,
is untouched.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from servonet.data.distractor_config import DistractorConfig
from servonet.data.frame_view import FrameViews, project_points

__all__ = ["die_mask", "paste_distractors"]

_SEGMENTS = 24  # polygon sides of a cylinder's faces
_SUBPIXEL_BITS = 4  # cv2.fillPoly fixed-point precision
_DIE_SCALE = 1.05  # largest die size scale of the varied world (conf/world/varied.yaml)


def _draw(rng: np.random.Generator, interval: list[float]) -> float:
    """Uniform in ``[low, high]``."""
    return float(rng.uniform(float(interval[0]), float(interval[1])))


def _ring(centre_xy: np.ndarray, radius: float, z: float) -> np.ndarray:
    angles = np.linspace(0.0, 2.0 * math.pi, _SEGMENTS, endpoint=False)
    return np.column_stack([centre_xy[0] + radius * np.cos(angles), centre_xy[1] + radius * np.sin(angles),
                            np.full(_SEGMENTS, z)])  # fmt: skip


def _fill(mask: np.ndarray, uv: np.ndarray, ss: int) -> None:
    """Fills the convex hull of image points ``uv`` (px at the network size) into ``mask`` (ss x size)."""
    pts = ((uv + 0.5) * ss - 0.5) * (1 << _SUBPIXEL_BITS)
    hull = cv2.convexHull(np.round(pts).astype(np.int32).reshape(-1, 1, 2))
    cv2.fillPoly(mask, [hull], 255, lineType=cv2.LINE_8, shift=_SUBPIXEL_BITS)


def die_mask(views: FrameViews, k: int, image_hw: tuple[int, int], margin_px: float, ss: int = 1) -> np.ndarray:
    """Where row ``k``'s die may appear: (H*ss, W*ss) uint8, 255 inside, ``margin_px`` (network px) added.

    The hull of the projected circumscribed cylinder (radius ``size/sqrt 2``, height ``size``, both x 1.05).
    """
    intr = views.scaled_intrinsics(k, image_hw)
    size = float(views.die_size_mm[k]) * _DIE_SCALE
    ring = np.concatenate([_ring(views.die_mm[k, :2], size / math.sqrt(2.0), z) for z in (0.0, size)])
    uv, depth = project_points(ring, views.cam_rot[k], views.cam_pos_mm[k], intr)
    mask = np.zeros((image_hw[0] * ss, image_hw[1] * ss), np.uint8)
    if np.all(depth > 0):
        _fill(mask, uv, ss)
    grow = math.ceil(margin_px * ss)
    if grow > 0:
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1))
        return np.asarray(cv2.dilate(mask, disc), np.uint8)
    return mask


def _object_faces(cfg: DistractorConfig, rng: np.random.Generator, centre_xy: np.ndarray, radius: float) -> tuple:
    """Bottom and top outlines (M, 3) mm of one box or cylinder at ``centre_xy``."""
    height = _draw(rng, cfg.height_mm)
    if str(cfg.shapes[int(rng.integers(len(cfg.shapes)))]) == "cylinder":
        return _ring(centre_xy, radius, 0.0), _ring(centre_xy, radius, height)
    yaw = float(rng.uniform(0.0, 2.0 * math.pi))
    half = np.array([radius, radius * _draw(rng, cfg.aspect)])
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float) * half
    c, s = math.cos(yaw), math.sin(yaw)
    xy = corners @ np.array([[c, s], [-s, c]]) + centre_xy
    return np.column_stack([xy, np.zeros(4)]), np.column_stack([xy, np.full(4, height)])


def paste_distractors(
    image: np.ndarray,
    views: FrameViews,
    k: int,
    cfg: DistractorConfig,
    rng: np.random.Generator,
) -> tuple[np.ndarray, int]:
    """Row ``k``'s frame with distractors drawn on it.

    Args:
        image: (H, W, 3) float32 RGB in [0, 1] at the network size; not modified.
        views: the camera and die of every row (:func:`servonet.data.frame_view.frame_views`).
        k: the frame's row in ``views``.
        cfg: what to draw (:class:`~servonet.data.config.DistractorConfig`).
        rng: the frame's random generator.

    Returns:
        ``(image, n)``: (H, W, 3) float32 copy, and ``n`` the objects placed (in view or not;
        0 when ``probability`` declined the frame or no draw cleared the die).
    """
    out = np.array(image, dtype=np.float32, copy=True)
    if rng.uniform() >= cfg.probability:
        return out, 0
    hw = (int(image.shape[0]), int(image.shape[1]))
    ss = int(cfg.supersample)
    intr = views.scaled_intrinsics(k, hw)
    blank = bool(views.blank[k])
    keep_out = np.zeros((hw[0] * ss, hw[1] * ss), np.uint8) if blank else die_mask(views, k, hw, cfg.keep_out_px, ss)
    die_xy = views.die_mm[k, :2]
    nearest = float(views.die_size_mm[k]) * _DIE_SCALE / math.sqrt(2.0) + cfg.clearance_mm
    placed: list[tuple[np.ndarray, float]] = []
    count = int(rng.integers(cfg.count[0], cfg.count[1] + 1))
    for _ in range(count):
        radius = _draw(rng, cfg.radius_mm)
        for _ in range(cfg.tries):
            distance = max(_draw(rng, cfg.distance_mm), nearest + radius)
            angle = float(rng.uniform(0.0, 2.0 * math.pi))
            centre = die_xy + distance * np.array([math.cos(angle), math.sin(angle)])
            if any(np.hypot(*(centre - c)) <= radius + r + cfg.clearance_mm for c, r in placed):
                continue
            bottom, top = _object_faces(cfg, rng, centre, radius)
            uv_b, d_b = project_points(bottom, views.cam_rot[k], views.cam_pos_mm[k], intr)
            uv_t, d_t = project_points(top, views.cam_rot[k], views.cam_pos_mm[k], intr)
            if np.any(d_b <= 0) or np.any(d_t <= 0):
                continue
            body, face = np.zeros_like(keep_out), np.zeros_like(keep_out)
            _fill(body, np.concatenate([uv_b, uv_t]), ss)
            _fill(face, uv_t, ss)
            body |= face  # the face's own raster can stick out of the hull's (cv2 rounds each polygon itself)
            if np.any(body & keep_out):
                continue
            colour = np.asarray(cfg.colours[int(rng.integers(len(cfg.colours)))], np.float32)
            shade = _draw(rng, cfg.shade)
            side = shade * _draw(rng, cfg.side_shade)
            for mask, gain in ((body, side), (face, shade)):
                alpha = cv2.resize(mask.astype(np.float32) / 255.0, (hw[1], hw[0]), interpolation=cv2.INTER_AREA)
                alpha = alpha[..., None]
                out = out * (1.0 - alpha) + np.clip(colour * gain, 0.0, 1.0) * alpha
            placed.append((centre, radius))
            break
    return np.asarray(out, np.float32), len(placed)
