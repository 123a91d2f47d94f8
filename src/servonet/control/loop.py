"""One tick of the servo loop, free of device I/O.

frame -> network (by TCP z) -> renormalize -> gains -> twist -> DLS on the
unit-consistent Jacobian -> joint rates -> safety -> EMA -> command (deg/s).
A network with the offset head (:mod:`servonet.heads`), or a direction network under
``control.direction_law=fk_height`` (its line's offset from FK's height), replaces renormalize and
gains by the proportional law (:mod:`servonet.control.offset_law`) and skips the EMA: the law is
smooth by itself, and the EMA's lag would make its closed loop second order, decaying faster than
K and overshooting (K = 2/s, α = 0.5 at 50 ms: a 2.4/s slow pole instead of 2/s). The law follows
the head of the network that runs. Rotation: only the yaw about base z is servoed, and only by a
policy trained with rotation (its head's ``yaw``: direction, the sign of its angular z output at
the role's angular gain; offset, the proportional law); the x and y rotations are not in the data:
their outputs are dropped and, for a policy that turns, FK holds the tilt at the working
orientation (:mod:`servonet.control.orientation`); a policy without rotation in its data commands
no rotation at all (its angular outputs are noise). The die's image (:mod:`servonet.control.image_geometry`)
may turn the tool to the die's faces instead (``control.image_yaw``; held as above, every network's
output turned by the tool's yaw) and give the lateral offset below the hand-over (``control.image_xy``).
The admittance branch replaces the network twist while a push is felt; a push ending in the refine range
may be followed by a straight rise (``control.switching.rise_after_push_to_mm``).
:func:`servonet.control.episode.run_episode` feeds it from a rig.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from servonet.control.admittance import AdmittanceBranch
from servonet.control.config import ControlConfig
from servonet.control.image_geometry import ImageGeometry
from servonet.control.joint_rates import twist_to_joint_rates
from servonet.control.offset_law import FK_HEIGHT, direction_offset, offset_twist
from servonet.control.orientation import OrientationHold
from servonet.control.policies import ImageCorrection, as_policy_pair, check_heads
from servonet.control.presence import PresenceLatch
from servonet.control.safety import SafetyStatus, SafetySupervisor, SafetyVerdict, all_finite
from servonet.control.smoothing import EmaFilter
from servonet.control.step import (
    BRANCH_ADMITTANCE,
    BRANCH_ARRIVED,
    BRANCH_CNN,
    BRANCH_NONE,
    BRANCH_RISE,
    BRANCH_STOP,
    StepDecision,
    step_record,
)
from servonet.control.switching import REFINE, RISE, NetworkSwitch
from servonet.control.timing import SectionTimer
from servonet.devices import Frame, Wrench
from servonet.errors import PolicyError
from servonet.heads import OFFSET, head_of
from servonet.kinematics import (
    MECA500,
    ArmModel,
    forward_kinematics,
    geometric_jacobian,
    tcp_velocity,
    unit_consistent_jacobian,
)
from servonet.twist import normalize_twist
from servonet.workspace import WorkspaceConfig, episode_floor

__all__ = ["ServoController", "TickResult"]


@dataclass(frozen=True)
class TickResult:
    """What one tick decided.

    Attributes:
        qdot_deg_s: (6,) command to send, deg/s.
        arrived: TCP z <= z_a (zero command, the episode is done).
        ends_run: a safety rule ended the episode.
        status: safety bits of this tick.
        record: flat per-step row (units in the column names).
    """

    qdot_deg_s: np.ndarray
    arrived: bool
    ends_run: bool
    status: SafetyStatus
    record: dict


class ServoController:
    """The stateful tick: network switch, admittance, hand-back ramp, EMA.

    Args:
        policies: see :func:`servonet.control.policies.as_policy_pair`.
        cfg: the control settings.
        arm: the arm model.
        workspace: the table plane and clearance of the safety floor (default: ``WorkspaceConfig()``).
        image_correction: ``(image, tcp z mm) -> image`` applied to every frame before the network
            sees it (e.g. :meth:`servonet.vision.MountCorrection.apply`); the frame itself, as
            recorded, is untouched. None: the camera's frames as they are.

    Raises:
        PolicyError: a policy's head cannot be driven with ``cfg`` (:func:`check_heads`), or
            ``cfg.image_xy`` is on and the refine policy (the coarse one without it) has no
            reference view that serves (:class:`~servonet.control.image_geometry.ImageGeometry`).
    """

    def __init__(
        self,
        policies: Any,
        cfg: ControlConfig,
        arm: ArmModel = MECA500,
        workspace: WorkspaceConfig | None = None,
        image_correction: ImageCorrection | None = None,
    ):
        self.policies = as_policy_pair(policies)
        self.image_correction = image_correction
        check_heads(self.policies, cfg)
        self.cfg = cfg
        self.arm = arm
        self.switch = NetworkSwitch(cfg.switching)
        self.admittance = AdmittanceBranch(cfg.admittance, cfg.dt_s)
        self.ema = EmaFilter(cfg.ema_alpha)
        self.orientation = OrientationHold(cfg.hold_orientation_gain_per_s)
        self.geometry = ImageGeometry(cfg, self.policies.for_role(REFINE)[1])
        ws = WorkspaceConfig() if workspace is None else workspace
        self.safety = SafetySupervisor(
            cfg.safety,
            cfg.dt_s,
            z_floor_mm=episode_floor(cfg.arrival_z_mm, cfg.safety.z_floor_margin_mm, ws).z_mm,
            length_scale_mm=cfg.length_scale_mm,
            damping=cfg.damping if cfg.dls else 0.0,
            arm=arm,
        )
        self._ramp_steps = max(1, round(cfg.admittance.handback_ramp_s / cfg.dt_s))
        gates, floors = self.policies.presence_gates(cfg.presence_threshold, cfg.presence_from_policy)
        self.presence_latch = PresenceLatch(gates, cfg.presence_release_fraction, floors)
        self.reset()

    @property
    def presence(self) -> dict[str, float]:
        """Role -> the presence gate's start threshold on ``||raw linear output||`` (unitless)."""
        return self.presence_latch.thresholds

    def reset(self) -> None:
        """Forgets all state (rest, coarse/refine undecided, not engaged)."""
        for part in (self.switch, self.admittance, self.ema, self.orientation, self.geometry, self.presence_latch):
            part.reset()
        self.last_twist = np.zeros(6)
        self._handback_from = np.zeros(6)
        self._handback_left = 0
        self._was_engaged = False

    def _gain(self, role: str) -> tuple[float, float]:
        g = self.cfg.gains.refine if role == REFINE else self.cfg.gains.coarse
        return g.linear_mm_s, g.angular_deg_s

    def tick(
        self,
        q_deg: np.ndarray,
        frame: Frame | None,
        wrench: Wrench | None,
        now_s: float,
        timer: SectionTimer | None = None,
    ) -> TickResult:
        """Decides this tick's joint-rate command.

        Args:
            q_deg: (6,) measured joint positions, deg.
            frame: newest camera frame (None: no image this tick).
            wrench: newest sensor-frame wrench (None: no sensor).
            now_s: the rig's clock, s (frame age is ``now_s - frame.t_s``).
            timer: optional section timer (``inference``, ``kinematics``).

        Returns:
            The command and the per-step record.
        """
        timer = timer or SectionTimer(self.cfg.dt_s)
        cfg = self.cfg
        q = np.asarray(q_deg, dtype=float)
        wrench_vec = wrench.as_vector() if wrench is not None else np.full(6, np.nan)
        if not all_finite(q) or (wrench is not None and not all_finite(wrench_vec)):
            self.ema.reset()
            self.last_twist = np.zeros(6)
            verdict = SafetyVerdict(np.zeros(6), SafetyStatus.NONFINITE, True)
            return self._finish(StepDecision(BRANCH_NONE), verdict, q, None, None, wrench_vec)
        with timer.section("kinematics"):
            tcp = forward_kinematics(q, self.arm)
        z_mm = float(tcp[2, 3])
        height = z_mm - cfg.arrival_z_mm  # above z_a, mm (FK)
        self.orientation.observe(tcp[:3, :3])
        yaw = self.orientation.yaw_deg(tcp[:3, :3])
        self.geometry.observe(now_s, tcp[:3, 3], yaw)
        if z_mm <= cfg.arrival_z_mm:
            self.ema.reset()
            self.last_twist = np.zeros(6)
            verdict = SafetyVerdict(np.zeros(6), SafetyStatus.OK, True)
            jac_uc = unit_consistent_jacobian(geometric_jacobian(q, self.arm), cfg.length_scale_mm)
            return self._finish(StepDecision(BRANCH_ARRIVED), verdict, q, tcp, jac_uc, wrench_vec, arrived=True)
        adm_engaged, proportional = False, False
        if wrench is not None:
            adm = self.admittance.update(wrench_vec, tcp[:3, :3], self.last_twist)
            adm_engaged = adm.engaged
            wrench_vec = adm.wrench_base
        if self._was_engaged and not adm_engaged:
            self._handback_from, self._handback_left = self.last_twist.copy(), self._ramp_steps
            self.switch.pushed(z_mm)  # left in the refine range: rise first, where set
        self._was_engaged = adm_engaged
        frame_age = None
        image_offset = None
        v_pred = np.full(6, np.nan)
        network = "none"
        if adm_engaged:
            branch, twist = BRANCH_ADMITTANCE, adm.twist
        elif (role := self.switch.select(z_mm)) == RISE:
            branch, twist = BRANCH_RISE, np.array([0.0, 0.0, cfg.switching.rise_speed_mm_s, 0.0, 0.0, 0.0])
        else:
            branch = BRANCH_CNN
            network, policy = self.policies.for_role(role)
            head = head_of(policy)
            proportional = head.kind == OFFSET
            if frame is None:
                frame_age, twist = float("inf"), np.zeros(6)
            else:
                frame_age = now_s - frame.t_s
                with timer.section("inference"):
                    image = frame.image if self.image_correction is None else self.image_correction(frame.image, z_mm)
                    v_pred = np.asarray(policy.predict(image), dtype=float).reshape(-1)
                if v_pred.shape != (6,):
                    raise PolicyError(f"the {network} policy returned shape {v_pred.shape}, expected (6,)")
                v_base, turn, image_offset = self.geometry.read(v_pred, frame, image, yaw, tcp[:3, 3])
                finite = np.nan_to_num(v_base)
                if proportional:
                    offset = v_base if image_offset is None else np.r_[image_offset, -height, v_base[3:]]  # FK: z
                    twist = offset_twist(offset, height, cfg.offset, yaw=head.yaw, dt_s=cfg.dt_s)
                elif not self.presence_latch.allows(network, float(np.linalg.norm(finite[:3]))):
                    twist = np.zeros(6)  # no target in view: hold still (ch. 7; control.presence)
                else:
                    lin, ang = self._gain(network)
                    yaw_only = np.array([0.0, 0.0, finite[5] if head.yaw else 0.0])  # x, y turns: not in the data
                    twist = normalize_twist(np.concatenate([finite[:3], yaw_only]), cfg.eta_linear, cfg.eta_angular)
                    twist = twist * np.array([lin] * 3 + [ang] * 3)
                    if cfg.direction_law == FK_HEIGHT:
                        along = (
                            direction_offset(finite[:3], height, cfg.direction_min_descent)
                            if image_offset is None
                            else np.r_[image_offset, -height]
                        )
                        if along is not None:  # the offset law on the line's offset left; the yaw as above
                            law = offset_twist(np.r_[along, 0, 0, 0], height, cfg.offset, dt_s=cfg.dt_s)
                            twist, proportional = np.r_[law[:3], twist[3:]], True
                if turn is not None and np.any(twist[:3]):  # turns only while it moves (no target: still)
                    twist[5] = turn
                if head.yaw or cfg.image_yaw.enabled:  # held while turning only (docstring of control.orientation)
                    twist = self.orientation.correct(twist, tcp[:3, :3])
        if branch != BRANCH_ADMITTANCE and self._handback_left > 0:
            s = 1.0 - (self._handback_left - 1) / self._ramp_steps
            twist = (1.0 - s) * self._handback_from + s * twist
            self._handback_left -= 1
        with timer.section("kinematics"):
            qdot_raw, jac_uc = twist_to_joint_rates(q, twist, cfg, self.arm)
            inferred = v_pred if branch == BRANCH_CNN and frame is not None else None
            verdict = self.safety.check(q, qdot_raw, z_mm, frame_age, inputs=(inferred,), jac_uc=jac_uc)
            if verdict.halted:
                self.ema.reset()
                qdot_cmd = np.zeros(6)
            elif proportional:  # the offset law is not smoothed (module docstring)
                self.ema.reset()
                qdot_cmd = verdict.qdot_deg_s
            else:
                qdot_cmd = self.ema.update(verdict.qdot_deg_s)
            self.last_twist = tcp_velocity(q, qdot_cmd, self.arm)
        decision = StepDecision(branch, network, v_pred, twist, qdot_raw, qdot_cmd, frame_age, image_offset)
        return self._finish(decision, verdict, q, tcp, jac_uc, wrench_vec)

    def stop_record(self, q_deg: np.ndarray) -> dict:
        """The step-table row of the zero command sent when a run ends, at joints ``q_deg`` (deg, (6,)).

        Runs that end between ticks (time limit, step limit, Ctrl-C, an error) get it as their
        last row, so a record always ends on the stop that was actually sent.
        """
        q = np.asarray(q_deg, dtype=float)
        tcp = jac_uc = None
        if all_finite(q):
            tcp = forward_kinematics(q, self.arm)
            jac_uc = unit_consistent_jacobian(geometric_jacobian(q, self.arm), self.cfg.length_scale_mm)
        verdict = SafetyVerdict(np.zeros(6), SafetyStatus.OK, True)
        return step_record(StepDecision(BRANCH_STOP), verdict, q, tcp, jac_uc, np.full(6, np.nan), self.arm)

    def _finish(
        self,
        decision: StepDecision,
        verdict: SafetyVerdict,
        q: np.ndarray,
        tcp: np.ndarray | None,
        jac_uc: np.ndarray | None,
        wrench_vec: np.ndarray,
        arrived: bool = False,
    ) -> TickResult:
        rec = step_record(decision, verdict, q, tcp, jac_uc, wrench_vec, self.arm)
        qdot_cmd = np.asarray(decision.qdot_cmd_deg_s, float)
        return TickResult(qdot_cmd, arrived, verdict.ends_run, verdict.status, rec)
