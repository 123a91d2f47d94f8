"""Closed-loop evaluation: placements, scenarios, baselines (incl. IBVS), metrics, report.

Public API::

    from servonet.evaluation import evaluate

    report = evaluate(cfg)  # cfg = composed conf/evaluate.yaml
    report["success_rate"], report["final_error_mm"]["p95"]

Names are imported on first use, so ``servonet.evaluation.config`` (read by every CLI's
schema registration) does not load the rig, OpenCV or matplotlib.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "BASELINE_KINDS": "servonet.evaluation.baselines",
    "BaselineConfig": "servonet.evaluation.baselines",
    "IBVSConfig": "servonet.evaluation.baselines",
    "PolicyPathsConfig": "servonet.evaluation.baselines",
    "DieMoveConfig": "servonet.evaluation.config",
    "EvaluateConfig": "servonet.evaluation.config",
    "RegionConfig": "servonet.evaluation.config",
    "SamplingConfig": "servonet.evaluation.config",
    "ScenarioConfig": "servonet.evaluation.config",
    "DieMoveEvent": "servonet.evaluation.events",
    "EventsConfig": "servonet.evaluation.events",
    "PushEvent": "servonet.evaluation.events",
    "ScriptedEvents": "servonet.evaluation.events",
    "adaptive_gain": "servonet.evaluation.ibvs",
    "detect_die": "servonet.evaluation.ibvs",
    "DieFeatures": "servonet.evaluation.ibvs",
    "IBVSPolicy": "servonet.evaluation.ibvs",
    "aggregate": "servonet.evaluation.metrics",
    "episode_metrics": "servonet.evaluation.metrics",
    "error_stats": "servonet.evaluation.metrics",
    "draw_placements": "servonet.evaluation.placements",
    "Placement": "servonet.evaluation.placements",
    "PLACEMENT_COLUMNS": "servonet.evaluation.placements",
    "read_placements": "servonet.evaluation.placements",
    "write_placements": "servonet.evaluation.placements",
    "build_report": "servonet.evaluation.report",
    "plot_report": "servonet.evaluation.report",
    "report_markdown": "servonet.evaluation.report",
    "write_report": "servonet.evaluation.report",
    "EpisodePlan": "servonet.evaluation.plan",
    "check_plan": "servonet.evaluation.plan",
    "control_for": "servonet.evaluation.plan",
    "named_baselines": "servonet.evaluation.plan",
    "PolicySlots": "servonet.evaluation.policy_slots",
    "rig_config_for": "servonet.evaluation.plan",
    "scenario_events": "servonet.evaluation.plan",
    "scenario_placements": "servonet.evaluation.plan",
    "evaluate": "servonet.evaluation.runner",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
