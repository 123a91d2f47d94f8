"""Whether the straight line from a start pose to an arrival pose is usable.

The line is sampled every ``approach_step_mm`` (endpoints included) and solved
as the controller does: IK seeded with the previous sample's joints, so the
branch the arm is in is followed. Every sample must keep the joint margin; a
jump of the solution between samples (a branch change the arm cannot make on
a line) fails the line too.

Singularity crossings are reported, not refused: on the descent from
[255, 0, 300] the wrist passes J5 = 0 near z = 252.5 on purpose (the thesis's
§6.3.3 scenario), the servo loop's damped inverse passes it and the safety
supervisor slows or stops motion toward it when the plain inverse is used.
Where the line passes a singular zone (condition number above
``singularity.max_condition_number``), the wrist may leave it in either
branch: inside the zone any branch keeping the margin will do, and after it
the line must be continuous in the branch its arrival needs (followed back
from the arrival). Passing beside J5 = 0 swings J4 by nearly 180 deg in the
branch the line came in with; that branch would run J4 into its +-170 deg
range, the other one is where the arm arrives.
Start, hover and arrival poses themselves must be away from singularities
(:func:`servonet.workspace.reach.pose_reach`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from servonet.errors import ReachabilityError
from servonet.kinematics import (
    MECA500,
    ArmModel,
    euler_xyz_to_matrix,
    matrix_to_euler_xyz,
    rotation_vector_deg,
    slerp_rotation,
)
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
    """(n, 6) poses on the straight line, endpoints included, at most ``step_mm`` apart.

    Position is interpolated linearly; the orientation as the MoveLin turns it (the slerp of
    :func:`servonet.kinematics.slerp_rotation`, a turn about base z stays one), with samples at
    most ``step_mm`` degrees apart too. Equal orientations are copied (the working orientation).
    """
    a, b = np.asarray(start, dtype=float), np.asarray(arrival, dtype=float)
    r0, r1 = euler_xyz_to_matrix(a[3:]), euler_xyz_to_matrix(b[3:])
    turn_deg = float(np.linalg.norm(rotation_vector_deg(r0.T @ r1)))
    n = max(1, math.ceil(max(float(np.linalg.norm(b[:3] - a[:3])), turn_deg) / step_mm))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    out = a + t * (b - a)
    if np.array_equal(a[3:], b[3:]):
        return out
    for i, s in enumerate(t[:, 0]):
        out[i, 3:] = matrix_to_euler_xyz(slerp_rotation(r0, r1, float(s)))
    out[0, 3:], out[-1, 3:] = a[3:], b[3:]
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
        start: the line's first pose.
        arrival: the line's last pose.
        cfg: margin, step, singularity threshold.
        arm: the arm model.
        seed_deg: (6,) IK seed of the start, deg (default ``cfg.seed_joints_deg``).

    Returns:
        The verdict: the first failing sample, the sample nearest a range end,
        the singularity crossings.
    """
    seed = np.asarray(cfg.seed_joints_deg if seed_deg is None else seed_deg, dtype=float)
    max_kappa = cfg.singularity.max_condition_number
    samples = line_samples(start, arrival, cfg.approach_step_mm)
    before, fail, msg = _follow(samples, seed, cfg, arm, stop_when_singular=True)
    if fail is not None:
        return _result(start, arrival, before, [], fail, msg)
    if before[-1].kappa <= max_kappa:
        return _result(start, arrival, before, [], None, "")
    # A singular zone: the wrist may pass it in either branch; any branch keeping the margin will do inside it.
    i0 = len(before) - 1
    zone = [before.pop()]
    narrowed = replace(arm, joint_limits_deg=arm.joint_limits_deg + np.array([[1.0, -1.0]]) * cfg.joint_margin_deg)
    unmargined = replace(cfg, joint_margin_deg=0.0)
    for pose in samples[i0 + 1 :]:
        r = pose_reach(pose, unmargined, narrowed, zone[-1].q, check_singularity=False)
        if not r.ok:
            real = pose_reach(pose, cfg, arm, zone[-1].q, check_singularity=False)
            return _result(start, arrival, before + zone, [], real, real.message or r.message)
        if r.kappa <= max_kappa:
            break
        zone.append(r)
    # After it, the arm is in the branch its arrival needs: follow the line back from the arrival to the zone.
    tail = samples[i0 + len(zone) :][::-1]
    after, fail, msg = _follow(tail, seed, cfg, arm, stop_when_singular=False)
    return _result(start, arrival, before + zone + after[::-1], [zone], fail, msg)


def _follow(
    poses: np.ndarray, seed: np.ndarray, cfg: WorkspaceConfig, arm: ArmModel, stop_when_singular: bool
) -> tuple[list[PoseReach], PoseReach | None, str]:
    """IK along ``poses``, each sample seeded with the previous one.

    Stops at the first unusable sample or branch change (or after the first singular sample).
    Returns ``(usable samples, failing sample or None, why)``.
    """
    done: list[PoseReach] = []
    for pose in poses:
        r = pose_reach(pose, cfg, arm, seed, check_singularity=False)
        if not r.ok:
            return done, r, r.message
        jump = np.abs(r.q - seed)
        if done and jump.max() > _JUMP_DEG:
            j = int(np.argmax(jump))
            why = (
                f"needs a branch change: J{j + 1} jumps {jump[j]:.1f} deg (from {seed[j]:.1f} to {r.q[j]:.1f}) "
                f"between samples {cfg.approach_step_mm:g} mm apart; the branch the line started in leaves the ranges"
            )
            lo, hi = arm.joint_limits_deg[j]
            jumped = replace(
                r,
                ok=False,
                kind="branch_change",
                message=why,
                joint=j + 1,
                value_deg=float(r.q[j]),
                range_deg=(float(lo), float(hi)),
            )
            return done, jumped, why
        done.append(r)
        seed = r.q
        if stop_when_singular and r.kappa > cfg.singularity.max_condition_number:
            break
    return done, None, ""


def _result(
    start: np.ndarray,
    arrival: np.ndarray,
    done: list[PoseReach],
    zones: list[list[PoseReach]],
    failed: PoseReach | None,
    msg: str,
) -> ApproachReach:
    worst = min(done, key=lambda s: s.margin_deg) if done else None
    crossings = []
    for zone in zones:
        best = max(zone, key=lambda s: s.kappa)
        crossings.append(Crossing(best.pose, best.kappa, float(best.q[4])))
    return ApproachReach(
        np.asarray(start, dtype=float),
        np.asarray(arrival, dtype=float),
        failed is None,
        failed,
        msg,
        worst,
        crossings,
        np.array([s.q for s in done]) if done else None,
    )
