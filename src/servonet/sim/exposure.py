"""Exposure blur of the simulated endoscope: the frame integrates the motion over the exposure.

A sensor collects light for ``exposure_s`` before the frame is read, so a camera moving
at v smears every edge over ``v * exposure_s`` (times the image's px/mm) along the motion.
The frame is the mean of ``samples`` renders at the midpoints of ``samples`` equal slices
of ``[t - exposure_s, t]`` (``t``: the frame's time, the end of the exposure; the midpoint
rule, so the smear's second moment is the continuous one's), the arm at
``q(t - τ) = q(t) - q̇(t) τ`` (its joint rates are constant over a few ms at the loop's
commands; the die is still). An arm at rest renders once: the frame is the one
without exposure, bit for bit.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from servonet.sim.world import SimWorld, WorldState

__all__ = ["exposed_frame"]

_REST_DEG_S = 1e-9


def exposed_frame(world: SimWorld, state: WorldState | None, exposure_s: float, samples: int) -> np.ndarray:
    """RGB uint8 (H, W, 3) endoscope frame exposed over ``exposure_s`` ending at ``state`` (None: now).

    Args:
        world: the world (the caller holds its lock).
        state: the instant the exposure ends (a snapshot with rates), or None for now.
        exposure_s: exposure time, s (> 0).
        samples: renders averaged (>= 2).
    """
    end = world.snapshot(rates=True) if state is None or state.qdot_deg_s is None else state
    assert end.qdot_deg_s is not None  # snapshot(rates=True) sets them
    qdot_rad_s = np.deg2rad(end.qdot_deg_s)
    if np.all(np.abs(end.qdot_deg_s) <= _REST_DEG_S):
        return world.render_endoscope(end)
    acc: np.ndarray | None = None
    for tau_s in exposure_s * (np.arange(samples) + 0.5) / samples:
        image = world.render_endoscope(replace(end, qpos=end.qpos - qdot_rad_s * tau_s)).astype(np.float32)
        acc = image if acc is None else acc + image
    assert acc is not None  # samples >= 2
    return np.clip(np.rint(acc / samples), 0, 255).astype(np.uint8)
