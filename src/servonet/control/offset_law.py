"""The offset head's proportional law (issue 12) and its settings (``control.offset``).

``v = K * (offset - aim)`` with ``aim = [0, 0, aim_below_mm]`` below the arrival pose (the
vertical offset predicted, or from FK: ``z_source``), never slower than ``min_linear_mm_s``, and
``ω = [0, 0, K_ang * yaw]`` for a policy trained with rotation (its head's ``yaw``; the x and y
rotations are not in the data and stay at the working orientation; without rotation in the data
ω = 0), each speed capped (direction kept): the cap far away, then exponential convergence with
rate K, as IBVS; the loop's DLS and safety supervisor follow as for every twist. A prediction that
places the arrival much nearer than FK says it is (a blank table predicts ~0 anywhere) holds the arm still.

:func:`direction_offset` gives a direction network the same law (``control.direction_law=fk_height``):
its unit output is the collection's MoveLin line toward the hover pose, and FK knows how far above
z_a the TCP is, so the remaining offset along that line is ``u * height / -u_z``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from servonet.devices import TCP_ANGULAR_SPEED_LIMIT_DEG_S, TCP_SPEED_LIMIT_MM_S
from servonet.twist import clip_twist
from servonet.validation import check_choice, check_range

__all__ = ["DIRECTION_LAWS", "FK_HEIGHT", "OffsetLawConfig", "Z_SOURCES", "direction_offset", "offset_twist"]

Z_SOURCES = ("fk", "network")
FK_HEIGHT = "fk_height"  # control.direction_law: a direction network driven by this law (direction_offset)
DIRECTION_LAWS = ("gains", FK_HEIGHT)


@dataclass
class OffsetLawConfig:
    """The offset head's proportional law (issue 12; ours, not the thesis's).

    ``v = gain_per_s * (offset - aim_below_mm * z)`` and ``ω = [0, 0, angular_gain_per_s * yaw]``
    (policies trained with rotation; ω = 0 otherwise), capped at ``max_linear_mm_s`` and
    ``max_angular_deg_s`` and held above ``min_linear_mm_s`` (direction kept):
    the cap when far, exponential slowing with rate K when near, then the floor's constant
    speed for the last ``min_linear_mm_s / K`` mm; the safety supervisor's
    joint limits hold as for every twist. It drives the policies whose ``policy.json``
    head is ``offset``; a direction policy keeps ``gains`` (the thesis law).

    Attributes:
        gain_per_s: K, 1/s: the remaining linear offset decays as exp(-K t) below the cap.
        angular_gain_per_s: K_ang for the yaw about base z, 1/s, for a policy trained with
            rotation (head ``yaw``): the remaining yaw decays as exp(-K_ang t) below the cap.
            3/s (ours) so a 45° turn ends before the descent does (~1.2 s at the 30 deg/s cap,
            then 10° decaying at 3/s: 0.06° left 1.7 s later). A policy without rotation in its
            data never turns (its angular outputs are noise); 0 holds the yaw for every policy.
        max_linear_mm_s: TCP speed cap, mm/s (the schedule's far end).
        max_angular_deg_s: TCP angular speed cap, deg/s (the yaw rate far from the arrival yaw).
        min_linear_mm_s: TCP speed floor, mm/s (0: none, the pure exponential): a linear twist
            slower than this is scaled up to it, direction kept, so the last ``floor / K`` mm run
            at a constant speed like the thesis law. The pure exponential's lateral speed
            shrinks with the distance left, so the lateral error the network still sees near
            z_a is corrected ever more slowly; at the floor it is corrected at the floor's speed
            times the direction's lateral part up to z_a. Below ``max_linear_mm_s``.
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
    angular_gain_per_s: float = 3.0
    max_linear_mm_s: float = 80.0
    max_angular_deg_s: float = 30.0
    min_linear_mm_s: float = 0.0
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
        check_range(self, "min_linear_mm_s", 0.0, self.max_linear_mm_s)
        check_range(self, "aim_below_mm", 0.0, lo_open=True)
        check_range(self, "presence_fraction", 0.0, 1.0)
        check_range(self, "presence_above_mm", 0.0)


def offset_twist(
    offset: np.ndarray, height_mm: float, cfg: OffsetLawConfig, yaw: bool = False, dt_s: float | None = None
) -> np.ndarray:
    """The commanded twist for a predicted offset.

    The floor never carries the TCP past its aim within one loop period (``dt_s``): a twist the
    floor lifts is held to ``|aim| / dt_s``. Near z_a the aim is mostly the lateral offset left,
    and at the floor's speed one period would overshoot it (at 20 mm/s and 30 Hz: 0.67 mm, where
    0.05 mm were left; the proportional part alone, ``K dt < 1``, never does).

    Args:
        offset: (6,) predicted offset to the arrival pose, base frame ``[mm, deg]``
            (linear offset, rotation vector).
        height_mm: the TCP's height above z_a from FK, mm (the presence gate; the vertical
            offset with ``z_source=fk``).
        cfg: the law's settings.
        yaw: the policy was trained with rotation: servo the z rotation (else ω = 0).
        dt_s: the loop period, s (None: the floor is not held to it).

    Returns:
        (6,) twist ``[mm/s, deg/s]``; zeros when the presence gate holds the arm.
    """
    off = np.nan_to_num(np.asarray(offset, dtype=float))
    if cfg.presence_fraction > 0 and height_mm > cfg.presence_above_mm and -off[2] < cfg.presence_fraction * height_mm:
        return np.zeros(6)  # the image does not show the target this far below: no target, no motion
    dz = -height_mm if cfg.z_source == "fk" else off[2]
    aim = np.array([off[0], off[1], dz - cfg.aim_below_mm])
    omega = np.array([0.0, 0.0, cfg.angular_gain_per_s * off[5] if yaw else 0.0])
    twist = np.concatenate([cfg.gain_per_s * aim, omega])
    speed = float(np.linalg.norm(twist[:3]))
    if 0.0 < speed < cfg.min_linear_mm_s:
        floor = cfg.min_linear_mm_s
        if dt_s is not None:
            floor = min(floor, float(np.linalg.norm(aim)) / dt_s)
        twist[:3] *= max(floor, speed) / speed
    return clip_twist(twist, cfg.max_linear_mm_s, cfg.max_angular_deg_s)


def direction_offset(direction: np.ndarray, height_mm: float, min_descent: float) -> np.ndarray | None:
    """The remaining offset along a direction network's line, from FK's height above z_a.

    A direction label is the unit linear velocity of the MoveLin toward the hover pose, so the
    TCP lies on that line ``height_mm / -u_z`` mm before it (``u`` the unit direction).

    Args:
        direction: (3,) the network's linear output (any norm > 0), base frame.
        height_mm: the TCP's height above z_a from FK, mm.
        min_descent: the least downward component ``-u_z`` of the unit direction this applies to
            (a line that hardly descends says little about the distance left).

    Returns:
        (3,) offset to the arrival pose, mm (its z is ``-height_mm``), or None when the direction
        descends less than ``min_descent`` (then the caller keeps the constant-speed law).
    """
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if not np.isfinite(norm) or norm == 0.0:
        return None
    u = d / norm
    if -u[2] < min_descent:
        return None
    return u * (max(height_mm, 0.0) / -u[2])
