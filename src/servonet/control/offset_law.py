"""The offset head's proportional law (issue 12) and its settings (``control.offset``).

``v = K * (offset - aim)`` with ``aim = [0, 0, aim_below_mm]`` below the arrival pose (the
vertical offset predicted, or from FK: ``z_source``) and
``ω = K_ang * rotation`` (0 by default: the data hold no rotation), each speed capped
(direction kept): the cap far away, then exponential convergence with rate K, as IBVS;
the loop's DLS and safety supervisor follow as for every twist. A prediction that places the arrival much nearer than FK
says it is (a blank table predicts ~0 anywhere) holds the arm still.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from servonet.devices import TCP_ANGULAR_SPEED_LIMIT_DEG_S, TCP_SPEED_LIMIT_MM_S
from servonet.twist import clip_twist
from servonet.validation import check_choice, check_range

__all__ = ["OffsetLawConfig", "Z_SOURCES", "offset_twist"]

Z_SOURCES = ("fk", "network")


@dataclass
class OffsetLawConfig:
    """The offset head's proportional law (issue 12; ours, not the thesis's).

    ``v = gain_per_s * (offset - aim_below_mm * z)`` and ``ω = angular_gain_per_s * rotation``,
    capped at ``max_linear_mm_s`` and ``max_angular_deg_s`` (direction kept):
    the cap when far, exponential slowing with rate K when near; the safety supervisor's
    joint limits hold as for every twist. It drives the policies whose ``policy.json``
    head is ``offset``; a direction policy keeps ``gains`` (the thesis law).

    Attributes:
        gain_per_s: K, 1/s: the remaining linear offset decays as exp(-K t) below the cap.
        angular_gain_per_s: K for the rotation part, 1/s. 0 (default) holds the orientation:
            the grid scans keep the base pose's orientation, so every angular label is ~0 and the
            network's angular outputs are noise (a few 0.1 deg), which K = 2/s would turn into a
            slow tool rotation that shifts the image; the yaw part of issue 12 will set it.
        max_linear_mm_s: TCP speed cap, mm/s (the schedule's far end).
        max_angular_deg_s: TCP angular speed cap, deg/s.
        aim_below_mm: the law aims this far below the arrival pose, mm, so the TCP crosses
            z_a (the arrival rule) in finite time: an exponential never reaches its target.
            From d mm above z_a, below the cap, arrival takes ln((d + aim) / aim) / K s; the
            lateral offset left then is its start value times aim / (d + aim). Above the
            safety floor's margin (``safety.z_floor_margin_mm``), or the floor halts the arm.
        presence_fraction: no target, no motion: zero twist while the predicted descent
            (-dz) is below this fraction of the TCP's height above z_a (from FK): a blank
            table's offset is ~0 wherever the arm is, a die in view says how far down it is.
            0 disables the gate.
        presence_above_mm: the gate applies only higher than this above z_a, mm (near the
            arrival the height is too small to tell noise from a miss).
        z_source: where the law's vertical offset comes from: ``network`` (default) the
            predicted dz, the law as the head predicts it; ``fk`` the TCP's height above z_a
            from FK (exact: z_a is known), the network's dz then only tells presence. Measured
            on 20 nominal placements (README): no better (success 70 % either way, median final
            error 0.92 vs 0.80 mm, p95 1.57 vs 2.38 mm, 3.8 vs 3.4 s): the refine net's lateral
            offsets, not its dz, limit the precision.
    """

    gain_per_s: float = 2.0
    angular_gain_per_s: float = 0.0
    max_linear_mm_s: float = 80.0
    max_angular_deg_s: float = 10.0
    aim_below_mm: float = 0.5
    presence_fraction: float = 0.5
    presence_above_mm: float = 5.0
    z_source: str = "network"

    def __post_init__(self) -> None:
        check_choice(self, "z_source", Z_SOURCES)
        check_range(self, "gain_per_s", 0.0, 20.0, lo_open=True)  # K*dt well below 1 at the loop's rates
        check_range(self, "angular_gain_per_s", 0.0, 20.0)
        check_range(self, "max_linear_mm_s", 0.0, TCP_SPEED_LIMIT_MM_S, lo_open=True)
        check_range(self, "max_angular_deg_s", 0.0, TCP_ANGULAR_SPEED_LIMIT_DEG_S)
        check_range(self, "aim_below_mm", 0.0, lo_open=True)
        check_range(self, "presence_fraction", 0.0, 1.0)
        check_range(self, "presence_above_mm", 0.0)


def offset_twist(offset: np.ndarray, height_mm: float, cfg: OffsetLawConfig) -> np.ndarray:
    """The commanded twist for a predicted offset.

    Args:
        offset: (6,) predicted offset to the arrival pose, base frame ``[mm, deg]``
            (linear offset, rotation vector).
        height_mm: the TCP's height above z_a from FK, mm (the presence gate; the vertical
            offset with ``z_source=fk``).
        cfg: the law's settings.

    Returns:
        (6,) twist ``[mm/s, deg/s]``; zeros when the presence gate holds the arm.
    """
    off = np.nan_to_num(np.asarray(offset, dtype=float))
    if cfg.presence_fraction > 0 and height_mm > cfg.presence_above_mm and -off[2] < cfg.presence_fraction * height_mm:
        return np.zeros(6)  # the image does not show the target this far below: no target, no motion
    dz = -height_mm if cfg.z_source == "fk" else off[2]
    aim = np.array([off[0], off[1], dz - cfg.aim_below_mm])
    twist = np.concatenate([cfg.gain_per_s * aim, cfg.angular_gain_per_s * off[3:]])
    return clip_twist(twist, cfg.max_linear_mm_s, cfg.max_angular_deg_s)
