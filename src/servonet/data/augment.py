"""Photometric and small geometric augmentation of one training image (thesis ch. 7).

Labels are left unchanged by :func:`augment_image`: its perturbations are small enough not
to change which way the arm should move. :func:`augment_sample` may also turn the sample as
if the tool had turned about base z by ψ (``rotate_deg``, issue 12): the endoscope looks down
the tool's axis, so the view turns about the image centre, and the label's x, y part turns
by −ψ (the network answers in the frame of the tool as it was, which the loop turns back by
the tool's yaw: :func:`servonet.control.image_yaw.to_base_frame`). Exact but for the corners
the turn brings in (edges replicated); on the sim a render with the tool turned by 20° and
the working render turned by the same are within 2.3 grey levels (mean, the central 32 × 40
of 48 × 64 px), 14.4 unturned.

The work is done in numpy/OpenCV on the one small image: torch's intra-op
threads make per-item tensor ops on a 3 x 48 x 64 image 10-50x slower on a
busy CPU (measured 10-26 ms an item with two threads under load, against
~0.1 ms here), which made augmented training CPU-bound on the augmentation.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import torch

from servonet.data.config import AugmentConfig
from servonet.data.distractors import paste_distractors
from servonet.data.frame_view import FrameViews
from servonet.errors import DatasetError

__all__ = ["augment_image", "augment_sample", "check_turnable", "turn_label"]


def augment_image(
    image: torch.Tensor,
    cfg: AugmentConfig,
    generator: torch.Generator | None = None,
    *,
    views: FrameViews | None = None,
    row: int = 0,
    turn_deg: float = 0.0,
) -> torch.Tensor:
    """Randomly perturbed copy of one image.

    Args:
        image: (3, H, W) float32 in [0, 1].
        cfg: ranges (see :class:`AugmentConfig`); ``enabled`` is not consulted here.
        generator: torch RNG (None = torch's global one, seeded per DataLoader worker);
            one integer is drawn from it per image and seeds the image's draws.
        views: every row's camera and die; needed when ``cfg.distractors.enabled``.
        row: the image's row in ``views``.
        turn_deg: the view turned as by a tool yaw of this much about base z, deg, after the
            distractors (0: not turned; :func:`augment_sample` draws it).

    Returns:
        (3, H, W) float32 in [0, 1]: first, where ``cfg.distractors.enabled``, objects drawn
        off the die (:func:`servonet.data.distractors.paste_distractors`); the turn; then
        contrast ``c ~ U(1±contrast)`` about the
        mean, brightness offset ``b ~ U(±brightness)``, per-channel gains
        ``U(1±colour_jitter)``, a Gaussian blur of sigma ``U(0, blur_sigma_px)``
        (none below 0.1 px), an integer shift of at most ``shift_px`` in each
        axis (edges replicated), Gaussian noise of std ``noise_std``, then clamped.
    """
    rng = np.random.default_rng(int(torch.randint(0, 2**31 - 1, (), generator=generator)))
    out = np.ascontiguousarray(image.numpy().transpose(1, 2, 0), dtype=np.float32)  # (H, W, 3)

    if cfg.distractors.enabled:
        if views is None:
            raise ValueError("augment.distractors is enabled: give the frames' views (servonet.data.frame_view)")
        out, _ = paste_distractors(out, views, row, cfg.distractors, rng)
    if turn_deg != 0.0:
        h, w = out.shape[:2]
        turn = cv2.getRotationMatrix2D(((w - 1) / 2.0, (h - 1) / 2.0), -float(turn_deg), 1.0)  # image v points down
        out = np.asarray(cv2.warpAffine(out, turn, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE))

    def uniform(half_width: float, size: int | None = None) -> Any:
        return rng.uniform(-half_width, half_width, size)

    if cfg.contrast > 0:
        mean = out.mean()
        out = (out - mean) * np.float32(1.0 + uniform(cfg.contrast)) + mean
    if cfg.brightness > 0:
        out = out + np.float32(uniform(cfg.brightness))
    if cfg.colour_jitter > 0:
        out = out * (1.0 + uniform(cfg.colour_jitter, 3)).astype(np.float32)
    if cfg.blur_sigma_px > 0:
        sigma = float(rng.uniform(0.0, cfg.blur_sigma_px))
        if sigma >= 0.1:
            out = np.asarray(cv2.GaussianBlur(out, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE), np.float32)
    if cfg.shift_px > 0:
        s = int(cfg.shift_px)
        dy, dx = (int(v) for v in rng.integers(-s, s + 1, 2))
        h, w = out.shape[:2]
        padded = np.pad(out, ((s, s), (s, s), (0, 0)), mode="edge")
        out = padded[s + dy : s + dy + h, s + dx : s + dx + w]
    if cfg.noise_std > 0:
        out = out + rng.standard_normal(out.shape, dtype=np.float32) * np.float32(cfg.noise_std)
    out = np.clip(out, 0.0, 1.0)
    return torch.from_numpy(np.ascontiguousarray(out.transpose(2, 0, 1), dtype=np.float32))


def turn_label(label: np.ndarray, turn_deg: float) -> np.ndarray:
    """(6,) a label's x, y parts (linear and angular) turned by ``-turn_deg`` about base z; z parts kept.

    The label a tool turned by ``turn_deg`` would need: its frame is the working yaw's turned by it.
    """
    c, s = np.cos(np.deg2rad(turn_deg)), np.sin(np.deg2rad(turn_deg))
    out = np.array(label, dtype=np.float32, copy=True)
    for i in (0, 3):
        x, y = float(label[i]), float(label[i + 1])
        out[i], out[i + 1] = c * x + s * y, -s * x + c * y
    return out


def check_turnable(cfg: AugmentConfig, yaw: bool, paths: Any) -> None:
    """Refuses ``rotate_deg`` for data collected with rotation (``yaw``): its yaw labels would not turn.

    Raises:
        DatasetError: naming ``paths`` and the setting.
    """
    if yaw and cfg.enabled and cfg.rotate_deg > 0:
        raise DatasetError(
            f"data.paths={paths} were collected with rotation, and data.augment.rotate_deg={cfg.rotate_deg:g} "
            "would turn the views but not their yaw labels: set rotate_deg=0"
        )


def augment_sample(
    image: torch.Tensor,
    label: np.ndarray,
    cfg: AugmentConfig,
    generator: torch.Generator | None = None,
    *,
    views: FrameViews | None = None,
    row: int = 0,
) -> tuple[torch.Tensor, np.ndarray]:
    """One training sample augmented: :func:`augment_image`, turned by ``ψ ~ U(±rotate_deg)`` with its label.

    Args:
        image: (3, H, W) float32 in [0, 1].
        label: (6,) the head's target (:mod:`servonet.heads`), base frame.
        cfg: ranges; ``rotate_deg`` 0 draws no turn (the samples of before, bit for bit).
        generator: torch RNG, as for :func:`augment_image` (one more integer per sample when turning).
        views: as for :func:`augment_image`.
        row: as for :func:`augment_image`.

    Returns:
        ``(image, label)``: the label turned by :func:`turn_label` where the image was.
    """
    turn = 0.0
    if cfg.rotate_deg > 0:
        draw = int(torch.randint(0, 2**31 - 1, (), generator=generator))
        turn = float(np.random.default_rng(draw).uniform(-cfg.rotate_deg, cfg.rotate_deg))
    out = augment_image(image, cfg, generator, views=views, row=row, turn_deg=turn)
    return out, (turn_label(label, turn) if turn else label)
