"""The evaluation's MLflow run: the key settings, the report's numbers as flat metrics, the output folder.

Metric names: ``success_rate``, ``final_error_mm_p95``, ... for the whole run,
``<baseline>/...`` per baseline and ``<baseline>/<scenario>/...`` per group,
logged through :func:`servonet.tracking.log_run` into ``cfg.mlflow``'s store.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from servonet.config_utils import flatten
from servonet.tracking import log_run, policy_tags, run_tags

__all__ = ["flat_metrics", "log_evaluation"]

_AGGREGATES = ("success_rate", "reached_rate", "max_joint_speed_ratio", "min_manipulability", "safety_events")
_ERROR_STATS = ("final_error_mm", "final_yaw_error_deg", "handover_error_mm")


def _numbers(agg: Mapping[str, Any]) -> dict[str, Any]:
    """The metrics of one aggregate (``final_error_mm_p95``, ...); None where not defined."""
    row = {k: agg.get(k) for k in _AGGREGATES}
    return row | {f"{name}_{stat}": v for name in _ERROR_STATS for stat, v in (agg.get(name) or {}).items()}


def flat_metrics(report: Mapping[str, Any]) -> dict[str, float]:
    """The report's numbers as MLflow metrics: overall, ``<baseline>/...``, ``<baseline>/<scenario>/...``."""
    nested = _numbers(report) | {b: _numbers(agg) for b, agg in report["by_baseline"].items()}
    for g in report["groups"]:
        nested[g["baseline"]][g["scenario"]] = _numbers(g)
    return {k: float(v) for k, v in flatten(nested, sep="/").items() if v is not None}


def log_evaluation(cfg: DictConfig, report: Mapping[str, Any], out: Path) -> str:
    """Logs the run (key settings as params, :func:`flat_metrics`, the output folder); returns its id.

    The id is also written to ``out/mlflow_run_id.txt``.
    """
    params = {
        "episodes": cfg.episodes,
        "seed": cfg.seed,
        "placements": cfg.placements or "drawn",
        "baselines": ",".join(cfg.baselines),
        "scenarios": ",".join(cfg.scenarios),
        "policy.coarse": cfg.policy.coarse,
        "policy.refine": cfg.policy.refine,
        "control.success_threshold_mm": cfg.control.success_threshold_mm,
        "control.gains.coarse.linear_mm_s": cfg.control.gains.coarse.linear_mm_s,
        "control.gains.refine.linear_mm_s": cfg.control.gains.refine.linear_mm_s,
        "control.dls": cfg.control.dls,
        **{f"policy.{slot}": path for slot, path in report.get("policies", {}).items() if "." in slot},
        **{
            f"baselines.{label}.control": json.dumps(c, sort_keys=True)
            for label, c in report.get("baseline_control", {}).items()
        },
    }
    run_id = log_run(
        cfg.mlflow.tracking_uri,
        cfg.mlflow.experiment,
        params=params,
        metrics=flat_metrics(report),
        artifacts_dir=out,
        tags=run_tags("evaluate", **policy_tags(report["policies_loaded"])),
        run_name=cfg.mlflow.run_name or None,
    )
    (out / "mlflow_run_id.txt").write_text(run_id + "\n")
    return run_id
