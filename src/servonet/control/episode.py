"""``run_episode``: the servo loop on a rig, from start pose to arrival.

Used by ``servonet-servo`` and by evaluation. Each tick, on the rig's clock
(simulated in sim, wall on hardware): read joints, the newest frame and the
wrench (section ``capture``); :class:`ServoController.tick` (``inference``,
``kinematics``); ``move_joints_vel`` (``command``); then sleep to the next
tick deadline. A robot that refuses a velocity command ends the run with a
stop (``COMMAND_FAILED``).

However the run ends, zero velocity is sent and is the table's last row (a
``stop`` row is added when the last tick still commanded motion: time or step
limit, Ctrl-C, an error). Ctrl-C or any exception (a dead camera stream, a
robot error, a bug) is re-raised after that, carrying the partial
:class:`EpisodeResult` as ``exc.episode`` (stop reason ``interrupted`` or
``error``, with ``summary["error"]``), so the caller can write the record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from servonet.control.config import ControlConfig
from servonet.control.loop import ServoController
from servonet.control.policies import ImageCorrection, PolicyPair, as_policy_pair
from servonet.control.safety import SafetyStatus
from servonet.control.summary import ARRIVED, summarize
from servonet.control.targets import episode_targets
from servonet.control.timing import SectionTimer, period_stats
from servonet.devices import Camera
from servonet.errors import ServonetError
from servonet.heads import head_of
from servonet.kinematics import MECA500, ArmModel, forward_kinematics, matrix_to_pose
from servonet.workspace import WorkspaceConfig, check_targets

__all__ = ["EpisodeResult", "run_episode"]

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


def _planned_die_yaw(rig: Any, die: tuple[float, float, float] | None) -> float | None:
    """The yaw the die will lie at, deg: the placement's plus the drawn die yaw (sim), or the one on the table."""
    if die is None:
        return _target_yaw_deg(rig)
    drawn = getattr(getattr(rig, "world", None), "drawn_die_yaw_deg", None)
    return float(die[2]) + (0.0 if drawn is None else float(drawn()))


def _target_yaw_deg(rig: Any) -> float | None:
    """The die's yaw as it lies (sim), deg; None on hardware or without a die."""
    read = getattr(getattr(rig, "world", None), "die_yaw_deg", None)
    return None if read is None else read()


def _target_xy(rig: Any) -> np.ndarray | None:
    world = getattr(rig, "world", None)
    return None if world is None else world.die_xy_mm()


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
    image_correction: ImageCorrection | None = None,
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
        image_correction: applied to each frame before the policies see it (the mount
            correction); the recorder gets the camera's frame.

    Returns:
        The per-step table, the summary and the timing report.

    Raises:
        PolicyError: a policy does not match the camera (before the arm moves).
        BaseException: whatever stopped the run early (KeyboardInterrupt, a ServonetError,
            ...), after the stop, with the partial result as its ``episode`` attribute.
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
    turns = cfg.image_yaw.enabled or any(head_of(p).yaw for p in pair.all())
    lying = _planned_die_yaw(rig, die) if turns else None
    targets = episode_targets(
        "", start_pose, [] if target is None else [target], cfg, ws, current_pose=current, die_yaw_deg=lying
    )
    check_targets(targets, ws, arm, seed_deg=q_now)
    controller = ServoController(pair, cfg, arm, ws, image_correction)
    timer = SectionTimer(cfg.dt_s)
    rows: list[dict] = []
    stop_reason = "max_steps"
    failure: BaseException | None = None
    t0 = clock.now()
    late_ticks = 0
    tick_times: list[float] = []  # each tick's start on the rig's clock: the measured loop period
    try:
        if die is not None:
            rig.place_target(*die)
        if start_pose is not None:
            robot.move_pose(np.asarray(start_pose, dtype=float))
            robot.wait_idle(start_timeout_s)
        robot.set_vel_timeout(cfg.vel_timeout_periods * cfg.dt_s)
        if sensor is not None:
            sensor.tare()
        t0 = clock.now()
        deadline = t0
        for k in range(max_steps):
            now = clock.now()
            tick_times.append(now)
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
    except BaseException as exc:  # Ctrl-C, a dead stream, any error: stop, record, then re-raise
        failure = exc
        stop_reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else "error"
        raise
    finally:
        try:
            robot.move_joints_vel(np.zeros(6))
        except ServonetError:
            robot.stop()
        _record_stop(rows, robot, controller, clock)
        steps = pd.DataFrame(rows)
        summary = summarize(
            steps,
            stop_reason,
            _target_xy(rig),
            t0,
            success_threshold_mm=cfg.success_threshold_mm,
            measured=getattr(rig, "world", None) is not None,
            target_yaw_deg=_target_yaw_deg(rig),
            success_yaw_threshold_deg=cfg.success_yaw_threshold_deg,
        )
        if failure is not None:
            summary["error"] = f"{type(failure).__name__}: {failure}" if str(failure) else type(failure).__name__
        timing = timer.report() | {"late_ticks": late_ticks, "loop_period": period_stats(tick_times, cfg.dt_s)}
        summary["timing"] = {s: timing[s] for s in ("inference", "total", "loop_period")} | {
            "overruns": timing["overruns"]
        }
        result = EpisodeResult(steps, summary, timing)
        if failure is not None:
            failure.episode = result  # type: ignore[attr-defined]  # the caller records it, then re-raises
    return result


def _record_stop(rows: list[dict], robot: Any, controller: ServoController, clock: Any) -> None:
    """Appends the zero command that ended the run when the last row still holds a non-zero one."""
    if not rows or not any(rows[-1].get(f"qdot_cmd{j}", 0.0) for j in range(1, 7)):
        return
    try:
        q = robot.joints_deg()
    except ServonetError:  # the link is gone: the stop was sent at the last measured joints
        q = np.array([rows[-1][f"q{j}"] for j in range(1, 7)], dtype=float)
    rows.append({"step": rows[-1]["step"] + 1, "t_s": clock.now(), "frame_index": -1, **controller.stop_record(q)})
