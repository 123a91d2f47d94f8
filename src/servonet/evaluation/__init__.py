"""Closed-loop evaluation: placements, scenarios, baselines (incl. IBVS), metrics, report.

Public API::

    from servonet.evaluation import evaluate

    report = evaluate(cfg)  # cfg = composed conf/evaluate.yaml
    report["success_rate"], report["final_error_mm"]["p95"]
"""

from servonet.evaluation.config import (
    BASELINE_KINDS,
    BaselineConfig,
    DieMoveConfig,
    EvaluateConfig,
    IBVSConfig,
    RegionConfig,
    SamplingConfig,
    ScenarioConfig,
)
from servonet.evaluation.events import DieMoveEvent, EventsConfig, PushEvent, ScriptedEvents
from servonet.evaluation.ibvs import DieFeatures, IBVSPolicy, adaptive_gain, detect_die
from servonet.evaluation.metrics import aggregate, episode_metrics, error_stats
from servonet.evaluation.placements import (
    PLACEMENT_COLUMNS,
    Placement,
    draw_placements,
    read_placements,
    write_placements,
)
from servonet.evaluation.report import build_report, plot_report, report_markdown, write_report
from servonet.evaluation.runner import control_for, evaluate, scenario_events, scenario_placements

__all__ = [
    "BASELINE_KINDS",
    "BaselineConfig",
    "DieFeatures",
    "DieMoveConfig",
    "DieMoveEvent",
    "EvaluateConfig",
    "EventsConfig",
    "IBVSConfig",
    "IBVSPolicy",
    "PLACEMENT_COLUMNS",
    "Placement",
    "PushEvent",
    "RegionConfig",
    "SamplingConfig",
    "ScriptedEvents",
    "ScenarioConfig",
    "adaptive_gain",
    "aggregate",
    "build_report",
    "control_for",
    "detect_die",
    "draw_placements",
    "episode_metrics",
    "error_stats",
    "evaluate",
    "plot_report",
    "read_placements",
    "report_markdown",
    "scenario_events",
    "scenario_placements",
    "write_placements",
    "write_report",
]
