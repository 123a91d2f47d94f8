"""SimCamera: the endoscope view rendered on the rig's clock, through a simulated sensor."""

from __future__ import annotations

from collections import deque

import numpy as np

from servonet.devices import Frame
from servonet.errors import SimError
from servonet.sim.clock import SimClock
from servonet.sim.config import SimCameraConfig
from servonet.sim.exposure import exposed_frame
from servonet.sim.sensor import SensorEffects, apply_sensor
from servonet.sim.variation import LatencyDraw, Variation
from servonet.sim.world import SimWorld, WorldState

__all__ = ["SimCamera"]

_HISTORY_SPARE = 4  # captures kept beyond the latency


class SimCamera:
    """Implements :class:`servonet.devices.Camera` on a :class:`SimWorld`.

    Without latency, ``read()`` renders once per simulated instant: reads at the
    same ``clock.now()`` return the cached frame (same index). With the world's
    latency factor drawn, the camera captures at ``fps`` on the rig's clock
    (from a drawn phase after the draw) and ``read()`` returns the newest
    capture delivered by now, i.e. taken at least ``periods`` camera periods
    earlier: the world (arm and die) as it was then, rendered with
    :meth:`SimWorld.render_endoscope` of that snapshot; ``Frame.t_s`` is the
    capture time. Reads between two deliveries return the same frame.

    With ``cfg.exposure_s`` > 0 the frame integrates the arm's motion over the exposure
    (:func:`servonet.sim.exposure.exposed_frame`) ending at the frame's time.
    The sensor (:func:`servonet.sim.sensor.apply_sensor`) applies the world's
    camera draw (blur, gain, noise, MJPEG) or, without one, ``cfg.noise_std`` and
    ``cfg.blur_sigma_px``. Its noise generator is reseeded from the world's seed
    and ``cfg.seed`` whenever a world is drawn, so a trajectory's frames do not
    depend on what the camera saw before (parallel collection = serial).

    Args:
        cfg: camera config.
        world: the world to render.
        clock: the simulated clock (frame timestamps, capture instants).
    """

    def __init__(self, cfg: SimCameraConfig, world: SimWorld, clock: SimClock):
        self.cfg = cfg
        self.world = world
        self.clock = clock
        self._last: Frame | None = None
        self._last_key: float | None = None  # the read time (no latency) or capture time it shows
        self._index = -1
        self._chain = 0  # capture chain id: a new draw orphans the old chain's pending event
        self._captures: deque[tuple[float, float, WorldState]] = deque()  # (nominal instant, clock time, state)
        with world.lock:
            self._on_variation(world.variation)
            world.add_variation_hook(self._on_variation)

    @property
    def size_hw(self) -> tuple[int, int]:
        """(height, width) in px."""
        e = self.world.cfg.endoscope
        return (e.height_px, e.width_px)

    # ------------------------------------------------------------ variation
    def _on_variation(self, variation: Variation) -> None:
        """A new world: sensor effects, a fresh noise generator, and (re)started captures."""
        c, d = self.cfg, variation.camera
        if d is not None:
            self._effects = SensorEffects(d.blur_sigma_px, d.gain, d.noise_std, d.jpeg_quality)
        else:
            self._effects = SensorEffects(blur_sigma_px=c.blur_sigma_px, noise_std=c.noise_std)
        self._rng = np.random.default_rng([int(variation.seed), int(c.seed)])
        self._latency = variation.latency
        self._chain += 1
        self._captures.clear()
        self._last, self._last_key = None, None
        if self._latency is not None:
            self._schedule(self._chain, self.clock.now() + self._latency.phase_s, 0)

    @property
    def _latency_draw(self) -> LatencyDraw:
        """The frame latency in force (the capture chain runs only while one is)."""
        if self._latency is None:
            raise SimError("the capture chain ran without a latency factor drawn")
        return self._latency

    def _schedule(self, chain: int, t0_s: float, k: int) -> None:
        self.clock.call_at(t0_s + k * self._latency_draw.period_s, lambda: self._capture(chain, t0_s, k))

    def _capture(self, chain: int, t0_s: float, k: int) -> None:
        """Clock event (world lock held): snapshot the world at capture ``k``, schedule the next."""
        if chain != self._chain:
            return
        state = self.world.snapshot(rates=self.cfg.exposure_s > 0)
        self._captures.append((t0_s + k * self._latency_draw.period_s, self.clock.now(), state))
        while len(self._captures) > self._latency_draw.periods + _HISTORY_SPARE:
            self._captures.popleft()
        self._schedule(chain, t0_s, k + 1)

    def _delivered(self, now_s: float) -> tuple[float, WorldState | None]:
        """(capture time, snapshot) of the newest capture delivered by ``now_s``; (now, None) before any."""
        due = now_s - self._latency_draw.periods * self._latency_draw.period_s + 1e-9
        delivered = [c for c in self._captures if c[0] <= due]
        if delivered:
            _, t_s, state = delivered[-1]
            return t_s, state
        if self._captures:  # the draw was too recent for a full delay: the oldest capture
            _, t_s, state = self._captures[0]
            return t_s, state
        return now_s, None

    # ----------------------------------------------------------------- read
    def read(self) -> Frame:
        """The endoscope frame delivered at the current simulated time (RGB uint8 HxWx3)."""
        with self.world.lock:
            now = self.clock.now()
            t_s, state = (now, None) if self._latency is None else self._delivered(now)
            if self._last is not None and self._last_key == t_s:
                return self._last
            if self.cfg.exposure_s > 0:
                image = exposed_frame(self.world, state, self.cfg.exposure_s, self.cfg.exposure_samples)
            else:
                image = self.world.render_endoscope(state)
            effects, rng = self._effects, self._rng
            self._index += 1
            index = self._index
        frame = Frame(image=apply_sensor(image, effects, rng), t_s=t_s, index=index)
        with self.world.lock:
            self._last, self._last_key = frame, t_s
        return frame

    def close(self) -> None:
        """Stops capturing and forgets the cache (the world owns the renderer); safe to call twice."""
        with self.world.lock:
            self.world.remove_variation_hook(self._on_variation)
            self._chain += 1
            self._captures.clear()
            self._last = None
