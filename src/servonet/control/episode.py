"""``run_episode``: the servo loop on a rig, from start pose to arrival.

Used by ``servonet-servo`` and by evaluation. Each tick, on the rig's clock
(simulated in sim, wall on hardware): read joints, the newest frame and the
wrench (section ``capture``); :class:`ServoController.tick` (``inference``,
``kinematics``); ``move_joints_vel`` (``command``); then sleep to the next
tick deadline. A robot that refuses a velocity command ends the run with a
stop (``COMMAND_FAILED``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from servonet.control.config import ControlConfig
from servonet.control.loop import ServoController
from servonet.control.policies import PolicyPair, as_policy_pair
from servonet.control.safety import SafetyStatus
from servonet.control.step import BRANCH_ADMITTANCE
from servonet.control.targets import episode_targets
from servonet.control.timing import SectionTimer
from servonet.devices import Camera
from servonet.errors import ServonetError
from servonet.kinematics import MECA500, ArmModel, forward_kinematics, matrix_to_pose
from servonet.workspace import WorkspaceConfig, check_targets

__all__ = ["ARRIVED", "STOP_REASONS", "EpisodeResult", "arrival_outcome", "run_episode", "summarize"]

STOP_REASONS = (
    "reached",
    "arrived_off_target",
    "arrived_unverified",
    "safety",
    "command_failed",
    "max_steps",
    "time_limit",
)
"""Why an episode ended (``summary["stop_reason"]``). Stopping at z_a is ``reached`` only
under the success rule (TCP-die xy error <= ``ControlConfig.success_threshold_mm``);
farther from the die (or over no die) it is ``arrived_off_target``; without a world to
measure the die (hardware) it is ``arrived_unverified``: the error is unknown."""

ARRIVED = "arrived"
"""The stop reason :func:`run_episode` hands :func:`summarize` when the loop stopped at z_a."""

OnTick = Callable[[float, Any, dict], None]
"""``on_tick(t_s, rig, record)``: called after each tick's command (events, recorders)."""


@dataclass
class EpisodeResult:
    """One episode.

    Attributes:
        steps: per-step table (one row per tick; columns named with units).
        summary: ``reached``, ``final_error_mm``, ``steps``, ``duration_s``,
            ``max_joint_speed_ratio``, ``safety_events``, ... (see :func:`summarize`).
        timing: per-section p50/p99/max in ms and overruns (compute > dt,
            :meth:`SectionTimer.report`), plus ``late_ticks``: ticks whose
            deadline had passed on the rig's clock (skipped to keep the cadence).
    """

    steps: pd.DataFrame
    summary: dict
    timing: dict = field(default_factory=dict)


def _target_xy(rig: Any) -> np.ndarray | None:
    world = getattr(rig, "world", None)
    return None if world is None else world.die_xy_mm()


def arrival_outcome(error_mm: float | None, measured: bool, success_threshold_mm: float) -> str:
    """The stop reason of an episode that stopped at z_a (the success rule).

    Args:
        error_mm: final TCP-die xy distance, mm (None: no die in the world).
        measured: whether a world measures the die (False on hardware).
        success_threshold_mm: the success radius, mm.
    """
    if not measured:
        return "arrived_unverified"
    if error_mm is None or not error_mm <= success_threshold_mm:
        return "arrived_off_target"
    return "reached"


def summarize(
    steps: pd.DataFrame,
    stop_reason: str,
    target_xy: np.ndarray | None,
    t0_s: float,
    *,
    success_threshold_mm: float,
    measured: bool = True,
) -> dict:
    """Summary of a per-step table.

    Args:
        steps: the per-step table of :func:`run_episode`.
        stop_reason: one of :data:`STOP_REASONS`, or :data:`ARRIVED` (the loop
            stopped at z_a), which the success rule turns into ``reached``,
            ``arrived_off_target`` or ``arrived_unverified``.
        target_xy: die centre (x, y) mm at the end (sim), or None.
        t0_s: rig time of the first tick, s.
        success_threshold_mm: the success radius (``ControlConfig.success_threshold_mm``), mm.
        measured: whether a world measures the die (False on hardware: the error is unknown).

    Returns:
        JSON-able dict: ``reached`` (True only under the success rule, None when
        unverified), ``stop_reason``, ``final_error_mm`` (TCP-die
        xy, None without a world), ``success_threshold_mm``, ``final_tcp_pose``, ``steps``,
        ``duration_s``, ``time_to_target_s`` (None unless reached),
        ``max_joint_speed_ratio`` (commanded |qdot|/limit), ``max_raw_joint_speed_ratio``
        (before safety), ``min_manipulability``, ``max_kappa``, ``path_length_mm``,
        ``safety_events`` (ticks per rule), ``admittance_steps``, ``network_steps``.
    """
    if steps.empty:
        return {"reached": False, "stop_reason": stop_reason, "steps": 0}
    xyz = steps[["tcp_x_mm", "tcp_y_mm", "tcp_z_mm"]].to_numpy()
    error_mm = None if target_xy is None else float(np.linalg.norm(xyz[-1, :2] - target_xy))
    if stop_reason == ARRIVED:
        stop_reason = arrival_outcome(error_mm, measured, success_threshold_mm)
    last = steps.iloc[-1]
    final_pose = [
        float(last[c]) for c in ("tcp_x_mm", "tcp_y_mm", "tcp_z_mm", "tcp_alpha_deg", "tcp_beta_deg", "tcp_gamma_deg")
    ]
    reached = None if stop_reason == "arrived_unverified" else stop_reason == "reached"
    duration = float(last["t_s"] - t0_s)
    events = {}
    for flag in SafetyStatus:
        if flag:
            n = int(((steps["safety_status"].to_numpy() & int(flag)) != 0).sum())
            if n:
                events[flag.name] = n
    finite_raw = steps["speed_ratio_raw"].replace([np.inf], np.nan)
    return {
        "reached": reached,
        "stop_reason": stop_reason,
        "final_error_mm": error_mm,
        "success_threshold_mm": float(success_threshold_mm),
        "target_xy_mm": None if target_xy is None else [float(v) for v in target_xy],
        "final_tcp_pose": final_pose,
        "steps": len(steps),
        "duration_s": duration,
        "time_to_target_s": duration if reached else None,
        "max_joint_speed_ratio": float(steps["speed_ratio_cmd"].max()),
        "max_raw_joint_speed_ratio": float(finite_raw.max()) if finite_raw.notna().any() else None,
        "raw_nonfinite_steps": int(np.isinf(steps["speed_ratio_raw"]).sum()),
        "min_manipulability": float(steps["manipulability"].min()),
        "max_kappa": float(steps["kappa"].replace([np.inf], np.nan).max()),
        "path_length_mm": float(np.linalg.norm(np.diff(xyz, axis=0), axis=1).sum()),
        "safety_events": events,
        "admittance_steps": int((steps["branch"] == BRANCH_ADMITTANCE).sum()),
        "network_steps": {k: int(v) for k, v in steps["network"].value_counts().items() if k != "none"},
    }


def _check_policies(policies: PolicyPair, camera: Camera) -> None:
    """Validates every policy that can check itself against the camera's frames."""
    for policy in policies.all():
        check = getattr(policy, "check_camera", None)
        if check is not None:
            check(camera.size_hw)


def run_episode(
    rig: Any,
    policies: Any,
    cfg: ControlConfig,
    *,
    start_pose: np.ndarray | None = None,
    die: tuple[float, float, float] | None = None,
    on_tick: OnTick | list[OnTick] | None = None,
    recorder: Any | None = None,
    max_steps: int | None = None,
    max_duration_s: float | None = None,
    start_timeout_s: float = 60.0,
    arm: ArmModel = MECA500,
    workspace: WorkspaceConfig | None = None,
) -> EpisodeResult:
    """Servos from ``start_pose`` until the TCP reaches z_a (or a limit/safety stop).

    Args:
        rig: an open :class:`servonet.rig.Rig` (robot, camera, force_sensor, clock, world).
        policies: coarse and optional refine predictors (a PolicyPair, a mapping
            ``{"coarse", "refine"}``, an object with ``.coarse``/``.refine``, or
            one predictor); anything with ``predict(image) -> (6,)``.
        cfg: the control settings.
        start_pose: TCP pose ``[x, y, z, a, b, g]`` (mm, deg) to MovePose to
            first; None starts where the arm is.
        die: ``(x_mm, y_mm, yaw_deg)`` placed with ``rig.place_target`` first.
        on_tick: hook(s) ``(t_s, rig, record)`` after each command (scripted
            events); a hook may add keys to ``record``.
        recorder: object with ``add(frame, rig, record)`` called each tick with
            the frame the tick used (``servonet-servo`` passes its video recorder);
            the caller closes it.
        max_steps: overrides ``cfg.max_steps``.
        max_duration_s: overrides ``cfg.max_duration_s`` (rig clock, s).
        start_timeout_s: how long the move to the start pose may take, s.
        arm: the arm model.
        workspace: table plane, margins and singularity threshold the start, the
            arrival over the die and the line between are checked against before
            anything moves (default ``WorkspaceConfig()``); also the safety floor.

    Returns:
        The per-step table, the summary and the timing report.

    Raises:
        PolicyError: a policy does not match the camera (before the arm moves).
        ReachabilityError: the start, the arrival or the line between is outside
            the workspace, or z_a is below the table floor (before the arm moves).
    """
    pair = as_policy_pair(policies)
    hooks = [] if on_tick is None else (list(on_tick) if isinstance(on_tick, (list, tuple)) else [on_tick])
    max_steps = cfg.max_steps if max_steps is None else max_steps
    max_duration_s = cfg.max_duration_s if max_duration_s is None else max_duration_s
    robot, camera, sensor, clock = rig.robot, rig.camera, rig.force_sensor, rig.clock
    _check_policies(pair, camera)
    ws = WorkspaceConfig() if workspace is None else workspace
    q_now = robot.joints_deg()
    target = die[:2] if die is not None else _target_xy(rig)
    current = matrix_to_pose(forward_kinematics(q_now, arm))
    targets = episode_targets("", start_pose, [] if target is None else [target], cfg, ws, current_pose=current)
    check_targets(targets, ws, arm, seed_deg=q_now)
    if die is not None:
        rig.place_target(*die)
    if start_pose is not None:
        robot.move_pose(np.asarray(start_pose, dtype=float))
        robot.wait_idle(start_timeout_s)
    robot.set_vel_timeout(cfg.vel_timeout_periods * cfg.dt_s)
    if sensor is not None:
        sensor.tare()
    controller = ServoController(pair, cfg, arm, ws)
    timer = SectionTimer(cfg.dt_s)
    rows: list[dict] = []
    stop_reason = "max_steps"
    t0 = clock.now()
    deadline = t0
    late_ticks = 0
    try:
        for k in range(max_steps):
            now = clock.now()
            with timer.section("capture"):
                q = robot.joints_deg()
                frame = camera.read()
                wrench = sensor.read() if sensor is not None else None
            out = controller.tick(q, frame, wrench, now, timer)
            rec = out.record
            with timer.section("command"):
                try:
                    robot.move_joints_vel(out.qdot_deg_s)
                    failed = False
                except ServonetError as exc:
                    failed, rec["error"] = True, str(exc)
            if failed:
                rec["safety_status"] = int(out.status | SafetyStatus.COMMAND_FAILED)
                rec["safety"] = SafetyStatus(rec["safety_status"]).names()
                rec.update({f"qdot_cmd{j}": 0.0 for j in range(1, 7)}, speed_ratio_cmd=0.0)
            rec = {
                "step": k,
                "t_s": now,
                "frame_index": -1 if frame is None else frame.index,
                **rec,
                **timer.end_tick(),
            }
            rows.append(rec)
            if recorder is not None:
                recorder.add(frame, rig, rec)
            for hook in hooks:
                hook(now, rig, rec)
            if failed:
                stop_reason = "command_failed"
                break
            if out.arrived:
                stop_reason = ARRIVED
                break
            if out.ends_run:
                stop_reason = "safety"
                robot.stop()  # zero velocity was sent; also clear anything queued
                break
            if now - t0 >= max_duration_s:
                stop_reason = "time_limit"
                break
            if k == max_steps - 1:
                break  # stop_reason stays "max_steps"; no sleep after the last tick
            deadline += cfg.dt_s
            late = clock.now() - deadline
            if late > 0:  # real time only (a simulated clock never runs while we compute)
                late_ticks += 1
                deadline += np.ceil(late / cfg.dt_s) * cfg.dt_s  # skip missed ticks, keep the cadence
            clock.sleep(deadline - clock.now())
    finally:
        try:
            robot.move_joints_vel(np.zeros(6))
        except ServonetError:
            robot.stop()
    steps = pd.DataFrame(rows)
    summary = summarize(
        steps,
        stop_reason,
        _target_xy(rig),
        t0,
        success_threshold_mm=cfg.success_threshold_mm,
        measured=getattr(rig, "world", None) is not None,
    )
    timing = timer.report() | {"late_ticks": late_ticks}
    summary["timing"] = {s: timing[s] for s in ("inference", "total")} | {"overruns": timing["overruns"]}
    return EpisodeResult(steps, summary, timing)
