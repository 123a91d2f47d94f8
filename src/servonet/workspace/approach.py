"""Whether the straight line from a start pose to an arrival pose is usable.

The line is sampled every ``approach_step_mm`` (endpoints included) and solved
as the controller does: IK seeded with the previous sample's joints, so the
branch the arm is in is followed. Every sample must keep the joint margin; a
jump of the solution between samples (a branch change the arm cannot make on
a line) fails the line too, unless it happens at a singularity.

Singularity crossings are reported, not refused: on the descent from
[255, 0, 300] the wrist passes J5 = 0 near z = 252.5 on purpose (the thesis's
§6.3.3 scenario), the servo loop's damped inverse passes it and the safety
supervisor slows or stops motion toward it when the plain inverse is used.
Start, hover and arrival poses themselves must be away from singularities
(:func:`servonet.workspace.reach.pose_reach`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from servonet.errors import ReachabilityError
from servonet.kinematics import MECA500, ArmModel
from servonet.workspace.config import WorkspaceConfig
from servonet.workspace.reach import PoseReach, fmt_point, pose_reach

__all__ = ["ApproachReach", "Crossing", "approach_reach", "line_samples"]

_JUMP_DEG = 45.0  # a larger joint change between two samples is a branch change, deg


@dataclass(frozen=True)
class Crossing:
    """A singularity on the line (the sample with the largest condition number, or where J5 changes sign).

    Attributes:
        pose: (6,) the sample, mm and deg.
        kappa: its condition number (unit-consistent Jacobian).
        q5_deg: J5 there, deg.
    """

    pose: np.ndarray
    kappa: float
    q5_deg: float

    def describe(self) -> str:
        """One line for logs and reports."""
        return (
            f"crosses a singularity near {fmt_point(self.pose)} (condition number {self.kappa:.0f}, "
            f"J5 = {self.q5_deg:.1f} deg; the wrist is singular at J5 = 0): the servo loop's damped inverse "
            "passes it, the safety supervisor slows or stops motion toward it"
        )


@dataclass(frozen=True)
class ApproachReach:
    """The verdict on one start -> arrival line.

    Attributes:
        start, arrival: (6,) the endpoints, mm and deg.
        ok: every sample usable and no branch change.
        failed: the first unusable sample (None when ok).
        message: why not, "" when ok.
        worst: the usable sample nearest a joint range end.
        crossings: singularities the line passes (reported, not refused).
        q_deg: (n, 6) joints along the line up to the first failure, deg.
    """

    start: np.ndarray
    arrival: np.ndarray
    ok: bool
    failed: PoseReach | None = None
    message: str = ""
    worst: PoseReach | None = None
    crossings: list[Crossing] = field(default_factory=list)
    q_deg: np.ndarray | None = None

    def error(self, label: str) -> ReachabilityError:
        """The refusal as an error naming the line, the sample, the joint and its range."""
        f = self.failed
        where = fmt_point(f.pose) if f is not None else fmt_point(self.arrival)
        return ReachabilityError(
            f"{label}: the approach {fmt_point(self.start)} -> {fmt_point(self.arrival)} at {where} {self.message}",
            point=f"{label} approach at {where}",
            joint=None if f is None else f.joint,
            value_deg=None if f is None else f.value_deg,
            range_deg=None if f is None else f.range_deg,
        )


def line_samples(start: np.ndarray, arrival: np.ndarray, step_mm: float) -> np.ndarray:
    """(n, 6) poses on the straight line, endpoints included, at most ``step_mm`` apart (position and orientation
    interpolated linearly; the working orientation is constant)."""
    a, b = np.asarray(start, dtype=float), np.asarray(arrival, dtype=float)
    n = max(1, math.ceil(np.linalg.norm(b[:3] - a[:3]) / step_mm))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a + t * (b - a)


def _crossings(samples: list[PoseReach], max_kappa: float) -> list[Crossing]:
    out: list[Crossing] = []
    run: list[PoseReach] = []
    for prev, cur in zip([None, *samples[:-1]], samples):
        flips = prev is not None and np.sign(prev.q_deg[4]) != np.sign(cur.q_deg[4])
        if cur.kappa > max_kappa or flips:
            run.append(cur)
            continue
        if run:
            best = max(run, key=lambda s: s.kappa)
            out.append(Crossing(best.pose, best.kappa, float(best.q_deg[4])))
            run = []
    if run:
        best = max(run, key=lambda s: s.kappa)
        out.append(Crossing(best.pose, best.kappa, float(best.q_deg[4])))
    return out


def approach_reach(
    start: np.ndarray,
    arrival: np.ndarray,
    cfg: WorkspaceConfig,
    arm: ArmModel = MECA500,
    seed_deg: np.ndarray | None = None,
) -> ApproachReach:
    """Checks the straight line from ``start`` to ``arrival`` (both ``[x, y, z, a, b, g]``, mm and deg).

    Args:
        start, arrival: endpoint poses.
        cfg: margin, step, singularity threshold.
        arm: the arm model.
        seed_deg: (6,) IK seed of the start, deg (default ``cfg.seed_joints_deg``).

    Returns:
        The verdict: the first failing sample, the sample nearest a range end,
        the singularity crossings.
    """
    seed = np.asarray(cfg.seed_joints_deg if seed_deg is None else seed_deg, dtype=float)
    max_kappa = cfg.singularity.max_condition_number
    done: list[PoseReach] = []
    for pose in line_samples(start, arrival, cfg.approach_step_mm):
        r = pose_reach(pose, cfg, arm, seed, check_singularity=False)
        if not r.ok:
            return _result(start, arrival, done, max_kappa, r, r.message)
        jump = np.abs(r.q_deg - seed)
        singular = done and (r.kappa > max_kappa or done[-1].kappa > max_kappa)
        if done and jump.max() > _JUMP_DEG and not singular:
            j = int(np.argmax(jump))
            msg = (
                f"needs a branch change: J{j + 1} jumps {jump[j]:.1f} deg (from {seed[j]:.1f} to {r.q_deg[j]:.1f}) "
                f"between samples {cfg.approach_step_mm:g} mm apart; the branch the line started in leaves the ranges"
            )
            return _result(start, arrival, done, max_kappa, r, msg)
        done.append(r)
        seed = r.q_deg
    return _result(start, arrival, done, max_kappa, None, "")


def _result(start, arrival, done: list[PoseReach], max_kappa: float, failed: PoseReach | None, msg: str):
    worst = min(done, key=lambda s: s.margin_deg) if done else None
    return ApproachReach(
        np.asarray(start, dtype=float),
        np.asarray(arrival, dtype=float),
        failed is None,
        failed,
        msg,
        worst,
        _crossings(done, max_kappa),
        np.array([s.q_deg for s in done]) if done else None,
    )
