"""SimCamera: the endoscope view rendered at the current simulated time."""

from __future__ import annotations

import cv2
import numpy as np

from servonet.devices import Frame
from servonet.sim.clock import SimClock
from servonet.sim.config import SimCameraConfig
from servonet.sim.world import SimWorld

__all__ = ["SimCamera"]


class SimCamera:
    """Implements :class:`servonet.devices.Camera` on a :class:`SimWorld`.

    ``read()`` renders once per simulated instant: reads at the same
    ``clock.now()`` return the cached frame (same index). Sensor noise
    (Gaussian, std in grey levels) and blur (Gaussian, sigma in px) come from
    ``conf/camera/sim.yaml`` and are seeded.

    Args:
        cfg: camera config.
        world: the world to render.
        clock: the simulated clock (frame timestamps).
    """

    def __init__(self, cfg: SimCameraConfig, world: SimWorld, clock: SimClock):
        self.cfg = cfg
        self.world = world
        self.clock = clock
        self._rng = np.random.default_rng(cfg.seed)
        self._last: Frame | None = None
        self._index = -1

    @property
    def size_hw(self) -> tuple[int, int]:
        """(height, width) in px."""
        e = self.world.cfg.endoscope
        return (e.height_px, e.width_px)

    def read(self) -> Frame:
        """The endoscope frame at the current simulated time (RGB uint8 HxWx3)."""
        with self.world.lock:
            t = self.clock.now()
            if self._last is not None and self._last.t_s == t:
                return self._last
            image = self.world.render_endoscope()
        image = self._sensor(image)
        self._index += 1
        self._last = Frame(image=image, t_s=t, index=self._index)
        return self._last

    def _sensor(self, image: np.ndarray) -> np.ndarray:
        c = self.cfg
        if c.blur_sigma_px > 0:
            image = cv2.GaussianBlur(image, (0, 0), c.blur_sigma_px)
        if c.noise_std > 0:
            noisy = image.astype(np.float32) + self._rng.normal(0.0, c.noise_std, image.shape)
            image = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
        return image

    def close(self) -> None:
        """Nothing to release (the world owns the renderer); safe to call twice."""
        self._last = None
