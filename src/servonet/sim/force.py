"""SimForceSensor: scripted wrench profiles in the sensor frame, noise, bias, tare."""

from __future__ import annotations

from typing import Any

import numpy as np

from servonet.devices import Wrench
from servonet.errors import ConfigError
from servonet.sim.clock import SimClock
from servonet.sim.config import SimForceSensorConfig, WrenchSegment

__all__ = ["SimForceSensor", "segment_wrench"]


def segment_wrench(seg: WrenchSegment, t_s: float) -> np.ndarray:
    """(6,) wrench [N, N*m] of one segment at time t: trapezoid in time with ``ramp_s`` edges."""
    if not seg.t_start_s <= t_s <= seg.t_end_s:
        return np.zeros(6)
    gain = 1.0
    if seg.ramp_s > 0:
        gain = min(1.0, (t_s - seg.t_start_s) / seg.ramp_s, (seg.t_end_s - t_s) / seg.ramp_s)
    return gain * np.concatenate([np.asarray(seg.force_n, float), np.asarray(seg.torque_nm, float)])


class SimForceSensor:
    """Implements :class:`servonet.devices.ForceSensor` on the simulated clock.

    The reading is ``sum(segments at t) + bias + noise - tare_offset``.

    Args:
        cfg: ``conf/force_sensor/sim.yaml``.
        clock: the simulated clock (segment times are on it).
    """

    def __init__(self, cfg: SimForceSensorConfig, clock: SimClock):
        self.cfg = cfg
        self.clock = clock
        self._rng = np.random.default_rng(cfg.seed)
        self._segments: list[WrenchSegment] = []
        segments: list[Any] = list(cfg.segments)  # DictConfig nodes when cfg comes from Hydra
        for i, seg in enumerate(segments):
            self.add_segment(
                WrenchSegment(**dict(seg)) if not isinstance(seg, WrenchSegment) else seg,
                where=f"force_sensor.segments[{i}]",
            )
        self._bias = np.concatenate([np.asarray(cfg.bias_force_n, float), np.asarray(cfg.bias_torque_nm, float)])
        self._offset = np.zeros(6)

    def add_segment(self, seg: WrenchSegment, where: str = "segment") -> None:
        """Adds a scripted wrench (e.g. a push during an episode), times on the sim clock."""
        if seg.t_end_s < seg.t_start_s or seg.ramp_s < 0:
            raise ConfigError(f"{where}: need t_end_s >= t_start_s and ramp_s >= 0, got {seg}")
        if len(seg.force_n) != 3 or len(seg.torque_nm) != 3:
            raise ConfigError(f"{where}: force_n and torque_nm need 3 values each, got {seg}")
        self._segments.append(seg)

    def raw_wrench(self, t_s: float) -> np.ndarray:
        """Noise-free untared (6,) wrench at time t: profile + bias [N, N*m]."""
        total = self._bias.copy()
        for seg in self._segments:
            total += segment_wrench(seg, t_s)
        return total

    def read(self) -> Wrench:
        """The newest tared wrench (sensor frame) at the current simulated time."""
        t = self.clock.now()
        w = self.raw_wrench(t) - self._offset
        c = self.cfg
        if c.noise_force_n > 0:
            w[:3] += self._rng.normal(0.0, c.noise_force_n, 3)
        if c.noise_torque_nm > 0:
            w[3:] += self._rng.normal(0.0, c.noise_torque_nm, 3)
        return Wrench(force_n=w[:3], torque_nm=w[3:], t_s=t)

    def tare(self) -> None:
        """Takes the current noise-free reading as zero."""
        self._offset = self.raw_wrench(self.clock.now())

    def close(self) -> None:
        """Nothing to release; safe to call twice."""
