"""The servo loop: network twist -> DLS -> safety -> EMA -> joint velocities.

Public API::

    from servonet.control import ControlConfig, run_episode

    result = run_episode(rig, {"coarse": coarse, "refine": refine}, cfg, start_pose=[255, 0, 190, 0, 90, 0])
    result.summary["reached"], result.summary["final_error_mm"], result.steps  # per-step table
"""

from servonet.control.admittance import AdmittanceBranch, AdmittanceOutput, clip_norm, gate, wrench_to_base
from servonet.control.config import (
    AdmittanceConfig,
    ControlConfig,
    GainConfig,
    GainsConfig,
    SafetyConfig,
    SwitchingConfig,
)
from servonet.control.episode import STOP_REASONS, EpisodeResult, run_episode, summarize
from servonet.control.loop import (
    PolicyPair,
    Predictor,
    ServoController,
    TickResult,
    as_policy_pair,
    twist_to_joint_rates,
)
from servonet.control.record import plot_episode, write_record
from servonet.control.safety import (
    ENDING,
    SafetyStatus,
    SafetySupervisor,
    SafetyVerdict,
    all_finite,
    effective_condition_number,
    joint_limit_violations,
    singularity_scale,
    uniform_speed_scale,
)
from servonet.control.smoothing import EmaFilter
from servonet.control.switching import COARSE, REFINE, NetworkSwitch
from servonet.control.timing import SECTIONS, SectionTimer

__all__ = [
    "AdmittanceBranch",
    "AdmittanceConfig",
    "AdmittanceOutput",
    "COARSE",
    "ControlConfig",
    "ENDING",
    "EmaFilter",
    "EpisodeResult",
    "GainConfig",
    "GainsConfig",
    "NetworkSwitch",
    "PolicyPair",
    "Predictor",
    "REFINE",
    "SECTIONS",
    "STOP_REASONS",
    "SafetyConfig",
    "SafetyStatus",
    "SafetySupervisor",
    "SafetyVerdict",
    "SectionTimer",
    "ServoController",
    "SwitchingConfig",
    "TickResult",
    "all_finite",
    "as_policy_pair",
    "clip_norm",
    "effective_condition_number",
    "gate",
    "joint_limit_violations",
    "plot_episode",
    "run_episode",
    "singularity_scale",
    "summarize",
    "twist_to_joint_rates",
    "uniform_speed_scale",
    "wrench_to_base",
    "write_record",
]
