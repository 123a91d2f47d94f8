"""What ``servonet-servo`` does: load policies, open the rig, run one episode, record it.

The controller (:mod:`servonet.control`) runs the episode and writes its
per-step record; this application adds what lies around it: the exported
policies, the rig, scripted events, the videos and the MLflow run.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, cast

import numpy as np
from omegaconf import DictConfig, OmegaConf

from servonet.apps.live import Recorders, ServoProgress, open_view
from servonet.apps.video import VideoRecorder
from servonet.config_utils import validate_config
from servonet.control.config import ControlConfig
from servonet.control.episode import EpisodeResult, run_episode
from servonet.control.policies import PolicyPair, check_heads
from servonet.control.record import write_record
from servonet.control.targets import episode_targets
from servonet.errors import InterruptedRunError, PolicyError
from servonet.evaluation.events import EventsConfig, ScriptedEvents
from servonet.kinematics import MECA500
from servonet.paths import claim_out_folder
from servonet.workspace import WorkspaceConfig, check_targets

__all__ = ["EXIT_NOT_REACHED", "exit_code", "log_to_mlflow", "outcome_line", "servo"]

EXIT_NOT_REACHED = 3
"""``servonet-servo``'s exit code when the run ended without reaching the die (any stop but
``reached`` and ``arrived_unverified``)."""


def exit_code(summary: dict) -> int:
    """0 when the run reached the die (or stopped at z_a on hardware, unverified), else :data:`EXIT_NOT_REACHED`."""
    return 0 if summary.get("stop_reason") in ("reached", "arrived_unverified") else EXIT_NOT_REACHED


def outcome_line(summary: dict) -> str:
    """What the stop reason means, in words."""
    s = summary
    reason, thr = s["stop_reason"], s.get("success_threshold_mm")
    err = s.get("final_error_mm")
    if reason == "reached":
        return f"reached the die: xy error {err:.2f} mm <= {thr:g} mm at z_a"
    if reason == "arrived_off_target":
        far = "no die on the table" if err is None else f"{err:.2f} mm from the die"
        return f"stopped at z_a {far} (success needs <= {thr:g} mm): not reached"
    if reason == "arrived_unverified":
        return "stopped at z_a; xy error unknown (no world measures the die on hardware): check it by eye"
    if reason in ("interrupted", "error"):
        return f"stopped early ({s.get('error', reason)}): not reached"
    return "did not reach z_a: not reached"


def _policy_info(policy: Any) -> dict:
    training = policy.meta.get("training", {})
    return {
        "source": str(policy.folder),
        "input_hw": list(policy.input_hw),
        "run_id": training.get("run_id"),
        "dataset_hash": training.get("dataset_hash"),
        "presence_threshold": policy.presence_threshold,  # measured at export; None: control.presence_threshold
        "registered": policy.registered.as_dict() if policy.registered is not None else None,
    }


def log_to_mlflow(cfg: DictConfig, result: EpisodeResult, out: Path, status: str = "FINISHED") -> str:
    """Logs params (flattened config), numeric summary metrics and the record folder; returns the run id.

    Args:
        cfg: the composed ``conf/servo.yaml`` (logged flattened, as params).
        result: the episode (its numeric summary values become metrics, and the measured
            loop period as ``loop_period_{target,median,p95,max}_ms``).
        out: the record folder (uploaded as the run's artifacts).
        status: the MLflow run status (``FINISHED``, ``KILLED`` after Ctrl-C, ``FAILED`` after an error).
    """
    from servonet.config_utils import flatten_config
    from servonet.tracking import log_run, policy_tags, run_tags

    metrics = {k: float(v) for k, v in result.summary.items() if isinstance(v, (int, float)) and v is not None}
    period = result.summary.get("timing", {}).get("loop_period", {})  # the measured loop period, rig clock
    metrics |= {f"loop_period_{k}": float(v) for k, v in period.items()}
    return log_run(
        cfg.record.tracking_uri,
        cfg.record.experiment,
        params=flatten_config(cfg),
        metrics=metrics,
        artifacts_dir=out,
        tags=run_tags("servo", stop_reason=result.summary["stop_reason"], **policy_tags(result.summary["policies"])),
        status=status,
    )


def servo(cfg: DictConfig) -> EpisodeResult:
    """One recorded run from a composed ``conf/servo.yaml``.

    Writes into ``cfg.out`` (which must not exist yet, or be empty): steps.csv/.parquet,
    summary.json, timing.json, endoscope.mp4, scene.mp4 (sim), plots/, config.yaml; logs
    an MLflow run. A run stopped by Ctrl-C or an error is recorded the same way up to that
    moment (stop reason ``interrupted`` / ``error``), then the error is raised.

    Raises:
        ConfigError: a setting out of range, or ``out`` already holds files (before the arm moves).
        PolicyError: a policy cannot be loaded or does not fit the camera (before the arm moves).
        ReachabilityError: the start pose, the arrival over the die (or a scripted die move) or the
            line between is outside the workspace, or z_a is below the table floor (before the arm moves).
        InterruptedRunError: Ctrl-C, once the arm is stopped and the record written.
        ServonetError: whatever else stopped the run, once the arm is stopped and the record written.
    """
    from servonet.deploy.policy import Policy
    from servonet.rig import open_rig
    from servonet.vision.mount import MountCorrection

    out = Path(cfg.out)
    claim_out_folder(out, "a servo record")
    validate_config(cfg)
    control = cast(ControlConfig, OmegaConf.to_object(cfg.control))
    events_cfg = cast(EventsConfig, OmegaConf.to_object(cfg.events))
    workspace = cast(WorkspaceConfig, OmegaConf.to_object(cfg.workspace))
    dies = ([] if cfg.die is None else [cfg.die[:2]]) + [m.die[:2] for m in events_cfg.die_moves]
    check_targets(episode_targets("", cfg.start, dies, control, workspace), workspace)
    threads = control.ort_threads
    where = {"tracking_uri": cfg.record.tracking_uri, "cache_dir": Path(cfg.paths.cache_dir) / "models"}  # models:/
    coarse = Policy.load(cfg.policy.coarse, threads=threads, **where)
    refine = Policy.load(cfg.policy.refine, threads=threads, **where) if cfg.policy.refine else None
    for slot, pol in (("coarse", coarse), ("refine", refine)):
        if pol is not None and pol.role != slot:
            raise PolicyError(
                f"policy.{slot}={cfg.policy[slot]} is a {pol.role} policy (policy.json role); "
                f"pass it as policy.{pol.role}= or re-export it with role={slot}"
            )
    policies = PolicyPair(coarse, refine)
    check_heads(policies, control)  # before the rig opens
    correction = MountCorrection.load(control.mount_correction) if control.mount_correction else None
    events = ScriptedEvents(events_cfg, control.admittance.sensor_to_ee)
    failure: BaseException | None = None
    with open_rig(cfg) as rig:
        if correction is not None:
            correction.check_camera(rig.camera.size_hw, f"control.mount_correction={control.mount_correction}")
        video = None
        if cfg.record.video or cfg.record.scene_video:
            video = VideoRecorder(
                out,
                fps=1.0 / control.dt_s,
                endoscope=cfg.record.video,
                scene=cfg.record.scene_video,
                every=cfg.record.video_every,
                overlay=cfg.record.overlay,
            )
        view, rrd = open_view(cfg.viewer, out, MECA500.joint_speed_limits_deg_s)
        progress = ServoProgress(cfg.progress_s) if cfg.progress_s else None
        recorder = Recorders(video, view, progress)
        try:
            result = run_episode(
                rig,
                policies,
                control,
                start_pose=None if cfg.start is None else np.asarray(cfg.start, dtype=float),
                die=None if cfg.die is None else tuple(cfg.die),
                on_tick=events,
                recorder=recorder,
                start_timeout_s=cfg.start_timeout_s,
                workspace=workspace,
                image_correction=None if correction is None else correction.apply,
            )
        except BaseException as exc:  # the arm is stopped; keep the record of what happened, then re-raise
            episode: EpisodeResult | None = getattr(exc, "episode", None)
            if episode is None:
                raise
            failure, result = exc, episode
        finally:
            recorder.close()
    result.summary["policies"] = {"coarse": _policy_info(coarse)} | (
        {"refine": _policy_info(refine)} if refine is not None else {}
    )
    result.summary["mount_correction"] = control.mount_correction
    result.summary["events"] = events.log
    result.summary["rerun_recording"] = None if rrd is None else str(rrd)
    out.mkdir(parents=True, exist_ok=True)  # without video or viewer nothing has made it yet
    OmegaConf.save(cfg, out / "config.yaml", resolve=True)
    write_record(result, out, plots=cfg.record.plots)
    if cfg.record.mlflow:
        status = "FINISHED" if failure is None else "KILLED" if isinstance(failure, KeyboardInterrupt) else "FAILED"
        result.summary["mlflow_run_id"] = log_to_mlflow(cfg, result, out, status)
        (out / "summary.json").write_text(json.dumps(result.summary, indent=2, default=float))
    s = result.summary
    err = "n/a" if s.get("final_error_mm") is None else f"{s['final_error_mm']:.2f} mm"
    print(
        f"{s['stop_reason']}: reached={s['reached']} final xy error {err}, {s['steps']} steps, "
        f"{s.get('duration_s', 0.0):.2f} s, max |qdot|/limit {s.get('max_joint_speed_ratio', 0.0):.3f}, "
        f"safety {s.get('safety_events') or 'none'}; record in {out}",
    )
    print(f"  MLflow run {s.get('mlflow_run_id') or '- (record.mlflow=false)'} in {cfg.record.tracking_uri}")
    if rrd is not None:
        print(f"  Rerun recording {rrd} (replay: rerun {rrd})")
    print(f"  {outcome_line(s)}", flush=True)  # the verdict last: what a person reads first
    if isinstance(failure, KeyboardInterrupt):
        raise InterruptedRunError(f"stopped by Ctrl-C after {s['steps']} steps; the arm was stopped, record in {out}")
    if failure is not None:
        raise failure
    return result
