"""What ``servonet-servo`` does: load policies, open the rig, run one episode, record it.

The controller (:mod:`servonet.control`) runs the episode and writes its
per-step record; this application adds what lies around it: the exported
policies, the rig, scripted events, the videos and the MLflow run.
"""

from __future__ import annotations

import json
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from servonet.apps.video import VideoRecorder
from servonet.config_utils import validate_config
from servonet.control.config import ControlConfig
from servonet.control.episode import EpisodeResult, run_episode
from servonet.control.loop import PolicyPair
from servonet.control.record import write_record
from servonet.errors import ConfigError, Interrupted, PolicyError
from servonet.evaluation.events import EventsConfig, ScriptedEvents

__all__ = ["claim_record_folder", "log_to_mlflow", "servo"]


def _policy_info(policy) -> dict:
    training = policy.meta.get("training", {})
    return {
        "source": str(policy.folder),
        "input_hw": list(policy.input_hw),
        "run_id": training.get("run_id"),
        "dataset_hash": training.get("dataset_hash"),
    }


def log_to_mlflow(cfg: DictConfig, result: EpisodeResult, out: Path, status: str = "FINISHED") -> str:
    """Logs params (flattened config), numeric summary metrics and the record folder; returns the run id.

    Args:
        status: the MLflow run status (``FINISHED``, ``KILLED`` after Ctrl-C, ``FAILED`` after an error).
    """
    import mlflow

    from servonet.tracking import experiment_id
    from servonet.training.mlflow_logging import flatten_config

    uri = cfg.record.tracking_uri
    client = mlflow.MlflowClient(uri)
    exp_id = experiment_id(client, cfg.record.experiment, uri)
    run = client.create_run(exp_id, tags={"servonet.kind": "servo", "stop_reason": result.summary["stop_reason"]})
    rid = run.info.run_id
    params = {k: v[:500] for k, v in flatten_config(cfg).items()}
    items = list(params.items())
    for i in range(0, len(items), 100):
        client.log_batch(rid, params=[mlflow.entities.Param(k, v) for k, v in items[i : i + 100]])
    metrics = {k: float(v) for k, v in result.summary.items() if isinstance(v, (int, float)) and v is not None}
    client.log_batch(rid, metrics=[mlflow.entities.Metric(k, v, 0, 0) for k, v in metrics.items()])
    client.log_artifacts(rid, str(out))
    client.set_terminated(rid, status)
    return rid


def claim_record_folder(out: Path) -> None:
    """Refuses an ``out`` that already holds anything: a record is never overwritten.

    Raises:
        ConfigError: ``out`` exists and is not an empty folder (nothing was written).
    """
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        held = sorted(p.name for p in out.iterdir())[:4] if out.is_dir() else ["a file"]
        raise ConfigError(
            f"out={out} already holds {', '.join(held)}: a servo record is never overwritten and nothing was "
            "written. Give a new out= (the default is a fresh timestamped folder) or remove that one"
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
        Interrupted: Ctrl-C, once the arm is stopped and the record written.
        ServonetError: whatever else stopped the run, once the arm is stopped and the record written.
    """
    from servonet.deploy.policy import Policy
    from servonet.rig import open_rig

    out = Path(cfg.out)
    claim_record_folder(out)
    validate_config(cfg)
    control: ControlConfig = OmegaConf.to_object(cfg.control)
    events_cfg: EventsConfig = OmegaConf.to_object(cfg.events)
    threads = control.ort_threads
    coarse = Policy.load(cfg.policy.coarse, threads=threads)
    refine = Policy.load(cfg.policy.refine, threads=threads) if cfg.policy.refine else None
    for slot, pol in (("coarse", coarse), ("refine", refine)):
        if pol is not None and pol.role != slot:
            raise PolicyError(
                f"policy.{slot}={cfg.policy[slot]} is a {pol.role} policy (policy.json role); "
                f"pass it as policy.{pol.role}= or re-export it with role={slot}"
            )
    policies = PolicyPair(coarse, refine)
    events = ScriptedEvents(events_cfg, control.admittance.sensor_to_ee)
    failure: BaseException | None = None
    with open_rig(cfg) as rig:
        recorder = None
        if cfg.record.video or cfg.record.scene_video:
            recorder = VideoRecorder(
                out,
                fps=1.0 / control.dt_s,
                endoscope=cfg.record.video,
                scene=cfg.record.scene_video,
                every=cfg.record.video_every,
            )
        try:
            result = run_episode(
                rig,
                policies,
                control,
                start_pose=None if cfg.start is None else list(cfg.start),
                die=None if cfg.die is None else tuple(cfg.die),
                on_tick=events,
                recorder=recorder,
                start_timeout_s=cfg.start_timeout_s,
            )
        except BaseException as exc:  # the arm is stopped; keep the record of what happened, then re-raise
            if getattr(exc, "episode", None) is None:
                raise
            failure, result = exc, exc.episode
        finally:
            if recorder is not None:
                recorder.close()
    result.summary["policies"] = {"coarse": _policy_info(coarse)} | (
        {"refine": _policy_info(refine)} if refine is not None else {}
    )
    result.summary["events"] = events.log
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
        flush=True,
    )
    if isinstance(failure, KeyboardInterrupt):
        raise Interrupted(f"stopped by Ctrl-C after {s['steps']} steps; the arm was stopped, record in {out}")
    if failure is not None:
        raise failure
    return result
