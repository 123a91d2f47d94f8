"""Runs the evaluation: scenarios × baselines × placements, each episode on its own rig.

Every baseline runs the same placements of every scenario (coarse-only,
two-network, IBVS side by side); the episodes are those of
:class:`~servonet.evaluation.plan.EpisodePlan`, run in this process or in
parallel (:mod:`servonet.evaluation.parallel`). Rows of
:func:`~servonet.evaluation.metrics.episode_metrics` go to
:func:`~servonet.evaluation.report.write_report` and an MLflow run.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pandas as pd
from omegaconf import DictConfig
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from servonet.evaluation.mlflow_run import log_evaluation
from servonet.evaluation.parallel import check_workers, run_episodes
from servonet.evaluation.placements import write_placements
from servonet.evaluation.plan import EpisodePlan, check_plan
from servonet.evaluation.report import write_report
from servonet.paths import claim_out_folder
from servonet.progress import open_progress

__all__ = ["evaluate"]


@contextmanager
def _progress(enabled: bool, total: int) -> Iterator[tuple[Any, Any]]:
    """A rich bar on a terminal, a line every few seconds when piped (:func:`servonet.progress.open_progress`)."""
    progress = open_progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("success {task.fields[ok]}/{task.completed}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        enabled=enabled,
    )
    with progress:
        yield progress, progress.add_task("evaluate", total=total, ok=0)


def evaluate(cfg: DictConfig, command: str = "") -> dict:
    """Runs every selected scenario × baseline × placement; writes the report into ``cfg.out``.

    ``cfg.out`` must not exist yet, or be empty: a report is never overwritten.

    Episodes run in this process (``workers=1``), in ``workers`` local processes, or on a
    Ray cluster (``ray.address``) (:func:`servonet.evaluation.parallel.run_episodes`): the
    same rows in the same order either way.

    Args:
        cfg: the composed ``evaluate`` config.
        command: the command line, recorded in the report.

    Returns:
        The report dict (as in ``report.json``).

    Raises:
        ConfigError: a setting the rig cannot run, or ``out`` already holds files (nothing written).
        ReachabilityError, PolicyError: a placement or a policy refused before any motion (nothing written).
    """
    episodes = EpisodePlan(cfg)
    check_workers(cfg)
    out = claim_out_folder(cfg.out, "an evaluation report")
    scenarios, plan, policies = episodes.scenarios, episodes.placements, episodes.policies
    baselines = list(episodes.baselines.items())
    check_plan(cfg, scenarios, plan, baselines)
    episodes.load_policies()
    heights = episodes.calibration_heights_mm()  # the policies' reference heights
    if heights is not None:  # the mount calibration's views, before anything moves
        check_plan(cfg, scenarios, {n: [] for n in plan}, baselines, heights)
    # written once every check passed: a refused plan leaves no folder that would block its rerun
    out.mkdir(parents=True, exist_ok=True)
    for n, pls in plan.items():
        write_placements(out / f"placements_{n}.csv", pls)
    tasks = episodes.tasks()
    with _progress(bool(cfg.progress), len(tasks)) as (progress, task):
        ok = 0

        def done(row: dict) -> None:
            nonlocal ok
            ok += int(row["success"])
            progress.update(task, advance=1, ok=ok, description=f"{row['scenario']} · {row['baseline']}")

        rows = run_episodes(cfg, episodes, tasks, done)
    frame = pd.DataFrame(rows)
    extra = {
        "command": command,
        "success_threshold_mm": float(cfg.control.success_threshold_mm),
        "policies": policies.sources(),
        "baseline_control": {label: b.control for label, b in baselines if b.control},
        "policies_loaded": policies.info(),
        "scenarios": {n: s.description for n, s in scenarios.items()},
        "placements": cfg.placements or [f"placements_{n}.csv" for n in scenarios],
        "seed": int(cfg.seed),
    }
    report = write_report(frame, out, float(cfg.control.success_threshold_mm), extra)
    if cfg.mlflow.enabled:
        log_evaluation(cfg, report, out)
    return report
