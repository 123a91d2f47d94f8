"""The servo loop: network twist -> DLS -> safety -> EMA -> joint velocities.

Public API::

    from servonet.control import ControlConfig, run_episode

    result = run_episode(rig, {"coarse": coarse, "refine": refine}, cfg, start_pose=[255, 0, 190, 0, 90, 0])
    result.summary["reached"], result.summary["final_error_mm"], result.steps  # per-step table

Names are imported on first use, so ``servonet.control.config`` (read by every CLI's schema
registration) does not load pandas and the loop.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "AdmittanceBranch": "servonet.control.admittance",
    "AdmittanceOutput": "servonet.control.admittance",
    "gate": "servonet.control.admittance",
    "wrench_to_base": "servonet.control.admittance",
    "AdmittanceConfig": "servonet.control.config",
    "ControlConfig": "servonet.control.config",
    "GainConfig": "servonet.control.config",
    "GainsConfig": "servonet.control.config",
    "SafetyConfig": "servonet.control.config",
    "SwitchingConfig": "servonet.control.switching",
    "OffsetLawConfig": "servonet.control.offset_law",
    "offset_twist": "servonet.control.offset_law",
    "check_heads": "servonet.control.policies",
    "PresenceLatch": "servonet.control.presence",
    "period_stats": "servonet.control.timing",
    "EpisodeResult": "servonet.control.episode",
    "run_episode": "servonet.control.episode",
    "STOP_REASONS": "servonet.control.summary",
    "summarize": "servonet.control.summary",
    "arrival_outcome": "servonet.control.summary",
    "ARRIVED": "servonet.control.summary",
    "as_policy_pair": "servonet.control.policies",
    "PolicyPair": "servonet.control.policies",
    "Predictor": "servonet.control.policies",
    "ServoController": "servonet.control.loop",
    "TickResult": "servonet.control.loop",
    "StepDecision": "servonet.control.step",
    "step_record": "servonet.control.step",
    "twist_to_joint_rates": "servonet.control.joint_rates",
    "plot_episode": "servonet.control.record",
    "write_record": "servonet.control.record",
    "all_finite": "servonet.control.safety",
    "effective_condition_number": "servonet.control.safety",
    "ENDING": "servonet.control.safety",
    "joint_limit_violations": "servonet.control.safety",
    "SafetyStatus": "servonet.control.safety",
    "SafetySupervisor": "servonet.control.safety",
    "SafetyVerdict": "servonet.control.safety",
    "singularity_scale": "servonet.control.safety",
    "uniform_speed_scale": "servonet.control.safety",
    "EmaFilter": "servonet.control.smoothing",
    "COARSE": "servonet.control.switching",
    "NetworkSwitch": "servonet.control.switching",
    "REFINE": "servonet.control.switching",
    "SECTIONS": "servonet.control.timing",
    "SectionTimer": "servonet.control.timing",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
