"""Classical image-based visual servoing peer (IBVS), used as a policy.

The die is found with OpenCV (HSV threshold: bright, unsaturated pixels;
largest blob, holes filled) and described by three features: the blob
centroid ``(u, v)`` in px and the depth-like area feature
``a_n = Z* sqrt(a*/a)`` (mm), which equals the die's depth for a planar blob
parallel to the image. With the tool orientation fixed and a TCP translation
``v = (vx, vy, vz)`` (base frame, mm/s), the features move as

    d(u, v)/dt = B(Z) (vx, vy) - (p - c) vz / Z,   d a_n/dt = vz,   B(Z) = B* Z*/Z,

where ``p - c`` is the centroid's offset from the image centre and ``B*`` is
the 2x2 image Jacobian at the goal. ``B*``, ``Z*`` and the goal features
``s*`` come from a teach step on the rig (:meth:`IBVSPolicy.teach`): the die is
placed under the TCP at z_a, the goal view is recorded, and three small moves
(+x, +y, +z) measure ``B*`` and ``Z*`` — no camera model is assumed, so the
same teach works on the real arm. The law ``v = -λ(‖e‖) L⁻¹ e`` (adaptive gain
as in ViSP) makes every feature error decay together; :meth:`predict` returns
it as a 6-vector like the networks' output, fed through the same control chain.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from servonet.errors import PolicyError
from servonet.evaluation.baselines import IBVSConfig
from servonet.vision.config import DieDetectConfig
from servonet.vision.die import DieFeatures, detect_die

if TYPE_CHECKING:
    from servonet.rig import Rig

__all__ = ["DieFeatures", "IBVSPolicy", "adaptive_gain", "detect_die", "die_view_at", "teach_poses"]


def adaptive_gain(error_norm: float, cfg: IBVSConfig) -> float:
    """ViSP's adaptive gain: ``λ(0) = gain_zero``, ``λ(∞) = gain_inf``, slope ``gain_slope`` at 0, 1/s."""
    span = cfg.gain_zero - cfg.gain_inf
    if span <= 0:
        return cfg.gain_zero
    return span * float(np.exp(-cfg.gain_slope * error_norm / span)) + cfg.gain_inf


def die_view_at(
    rig: Rig, pose: np.ndarray, cfg: DieDetectConfig, settle_s: float, timeout_s: float, what: str
) -> DieFeatures:
    """MoveLin to ``pose``, wait ``settle_s``, read a frame and find the die in it.

    Args:
        rig: an open :class:`servonet.rig.Rig`.
        pose: (6,) TCP pose, mm/deg.
        cfg: the detector's thresholds.
        settle_s: time waited after the move before reading a frame, s.
        timeout_s: limit of the move, s.
        what: the view's name in the error message.

    Raises:
        PolicyError: the die is not seen.
    """
    rig.robot.move_lin(pose)
    rig.robot.wait_idle(timeout_s)
    rig.clock.sleep(settle_s)
    f = detect_die(rig.camera.read().image, cfg)
    if f is None:
        raise PolicyError(
            f"{what}: no die seen at {np.asarray(pose)[:3].tolist()}; "
            "check the detector thresholds (baselines.<name>.ibvs.value_min / saturation_max)"
        )
    return f


def teach_poses(goal_pose: np.ndarray, step_mm: float) -> list[np.ndarray]:
    """The poses :meth:`IBVSPolicy.teach` moves to (MoveLin from the goal), mm and deg.

    The goal plus ``step_mm`` along base x, y and z.
    """
    out = []
    for axis in range(3):
        pose = np.asarray(goal_pose, dtype=float).copy()
        pose[axis] += step_mm
        out.append(pose)
    return out


class IBVSPolicy:
    """IBVS as a policy: ``predict(image) -> (6,)`` base-frame direction.

    Args:
        cfg: settings.
        goal: features at the goal (die under the TCP at z_a).
        image_jacobian_goal: (2, 2) ``B*`` = d(u, v)/d(x, y) at the goal, px/mm.
        depth_goal_mm: ``Z*``, depth of the die at the goal, mm.
        size_hw: image ``(H, W)``, px.
    """

    role = "ibvs"

    def __init__(
        self,
        cfg: IBVSConfig,
        goal: DieFeatures,
        image_jacobian_goal: np.ndarray,
        depth_goal_mm: float,
        size_hw: tuple[int, int],
    ):
        b = np.asarray(image_jacobian_goal, dtype=float)
        if b.shape != (2, 2) or not np.all(np.isfinite(b)) or abs(np.linalg.det(b)) < 1e-9:
            raise PolicyError(
                f"IBVS image Jacobian must be a regular 2x2 matrix, got {b.tolist()}; redo the teach step"
            )
        if not (np.isfinite(depth_goal_mm) and depth_goal_mm > 0):
            raise PolicyError(f"IBVS goal depth must be > 0 mm, got {depth_goal_mm}; redo the teach step")
        self.cfg = cfg
        self.goal = goal
        self.b_goal = b
        self.depth_goal_mm = float(depth_goal_mm)
        self.centre_px = np.array([size_hw[1] / 2.0, size_hw[0] / 2.0])
        self.width_px = float(size_hw[1])

    def twist_mm_s(self, feats: DieFeatures) -> np.ndarray:
        """(3,) base-frame TCP velocity of the IBVS law for these features, mm/s."""
        depth = self.depth_goal_mm * np.sqrt(self.goal.area_px / feats.area_px)
        p = np.array([feats.u_px, feats.v_px])
        e_uv = p - np.array([self.goal.u_px, self.goal.v_px])
        e_z = depth - self.depth_goal_mm
        lam = adaptive_gain(float(np.linalg.norm([*(e_uv / self.width_px), e_z / self.depth_goal_mm])), self.cfg)
        vz = -lam * e_z
        b = self.b_goal * self.depth_goal_mm / depth
        vxy = np.linalg.solve(b, -lam * e_uv + (p - self.centre_px) * vz / depth)
        return np.array([vxy[0], vxy[1], vz])

    def predict(self, image_rgb: np.ndarray) -> np.ndarray:
        """(6,) ``[v / ||v||, 0, 0, 0]``, the unit direction of the IBVS law; zeros when no die is seen.

        Like the networks' labels: the control chain renormalizes and applies its
        gains, so only the law's direction reaches the arm (the adaptive gain
        scales all components alike; :meth:`twist_mm_s` has the magnitude).
        """
        feats = detect_die(image_rgb, self.cfg)
        out = np.zeros(6)
        if feats is None:
            return out
        v = self.twist_mm_s(feats)
        n = float(np.linalg.norm(v))
        if n > 0.0:
            out[:3] = v / n
        return out

    @classmethod
    def teach(cls, rig: Rig, cfg: IBVSConfig, goal_pose: np.ndarray, settle_s: float) -> IBVSPolicy:
        """Records the goal view and measures ``B*`` and ``Z*`` on the rig.

        Moves the TCP to ``goal_pose``, places the die under it (sim: at the
        TCP's xy; real arm: operator prompt), reads the goal view, then moves
        by ``teach_step_mm`` along +x, +y and +z and back, reading a view after
        each move. Leaves the die in place and the arm at the goal pose.

        Args:
            rig: an open :class:`servonet.rig.Rig`.
            cfg: settings.
            goal_pose: (6,) TCP pose at z_a above the taught die position, mm/deg.
            settle_s: time waited after each move before reading a frame, s.

        Raises:
            PolicyError: the die is not seen in one of the teach views.
        """
        goal_pose = np.asarray(goal_pose, dtype=float)

        def view_at(pose: np.ndarray, what: str) -> DieFeatures:
            return die_view_at(rig, pose, cfg, settle_s, cfg.move_timeout_s, f"IBVS teach: the {what} view")

        rig.robot.move_pose(goal_pose)
        rig.robot.wait_idle(cfg.move_timeout_s)
        rig.place_target(float(goal_pose[0]), float(goal_pose[1]), 0.0)
        goal = view_at(goal_pose, "goal")
        d = cfg.teach_step_mm
        step_x, step_y, up = teach_poses(goal_pose, d)
        cols = []
        for axis, step in ((0, step_x), (1, step_y)):
            f = view_at(step, f"+{'xy'[axis]}")
            cols.append([(f.u_px - goal.u_px) / d, (f.v_px - goal.v_px) / d])
        f_up = view_at(up, "+z")
        ratio = np.sqrt(goal.area_px / f_up.area_px)
        if ratio <= 1.0:
            raise PolicyError(
                f"IBVS teach: the die did not shrink when the TCP rose {d} mm (area {goal.area_px} -> {f_up.area_px})"
            )
        view_at(goal_pose, "goal (return)")
        size_hw = rig.camera.size_hw
        return cls(cfg, goal, np.array(cols).T, d / (ratio - 1.0), size_hw)
