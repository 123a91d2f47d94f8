"""What one evaluation runs: scenarios, their placements, baselines and the episode of each.

:class:`EpisodePlan` is built from the composed config alone, so the coordinator
and every worker (:mod:`servonet.evaluation.parallel`) name an episode by
``(scenario, baseline label, index)`` and run it the same: on a freshly opened rig,
from the placement's start pose with the die placed (or the table cleared), in the
world drawn from the placement's seed (the scenario's ``vary`` factors; nominal,
with the camera's noise reseeded, when none), scripted events (die moves, pushes)
played by :class:`~servonet.evaluation.events.ScriptedEvents`.
:func:`check_plan` checks every placement against the workspace before anything moves.
Longer than 300 lines because the episode, its preflight and what it drives with (the IBVS
teach and the mount calibration included) are one plan and read together.
"""

from __future__ import annotations

import json
import re
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np
from omegaconf import DictConfig, OmegaConf

from servonet.config_utils import as_schema
from servonet.control import ControlConfig, EpisodeResult, run_episode
from servonet.control.policies import PolicyPair, check_heads
from servonet.control.targets import episode_floor_of, episode_targets
from servonet.errors import ConfigError, PolicyError
from servonet.evaluation.baselines import BASELINE_KINDS, BaselineConfig
from servonet.evaluation.config import SamplingConfig, ScenarioConfig
from servonet.evaluation.events import DieMoveEvent, EventsConfig, ScriptedEvents
from servonet.evaluation.ibvs import IBVSPolicy, teach_poses
from servonet.evaluation.metrics import episode_metrics
from servonet.evaluation.mount_calibration import calibration_targets, calibration_world, episode_mount_correction
from servonet.evaluation.placements import Placement, draw_placements, read_placements
from servonet.evaluation.policy_slots import PolicySlots
from servonet.heads import head_of
from servonet.rig import open_rig
from servonet.sim.variation_config import FACTORS
from servonet.workspace import Preflight, Target, WorkspaceConfig, check_targets

__all__ = [
    "EpisodePlan",
    "named_baselines",
    "check_plan",
    "control_for",
    "ibvs_goal",
    "rig_config_for",
    "scenario_events",
    "scenario_placements",
]


def scenario_placements(cfg: DictConfig, name: str, scenario: ScenarioConfig) -> list[Placement]:
    """The placements of one scenario: the ``placements`` file, or drawn by ``seed`` and the scenario name."""
    if cfg.placements:
        return read_placements(cfg.placements, orientation_deg=scenario.start_poses[0][3:])
    n = scenario.episodes if scenario.episodes is not None else cfg.episodes
    sampling = cast(SamplingConfig, OmegaConf.to_object(cfg.sampling))
    return draw_placements(n, sampling, scenario.start_poses, seed=[int(cfg.seed), zlib.crc32(name.encode())])


def control_for(cfg: DictConfig, scenario: ScenarioConfig, baseline: BaselineConfig | None = None) -> ControlConfig:
    """The control settings of one baseline in one scenario (typed: a bad key is a ConfigError).

    The root ``control``, then the baseline's overrides, then the scenario's (its condition
    holds for every baseline).
    """
    node = cfg.control
    for owner, overrides in (("baseline", baseline.control if baseline else {}), ("scenario", scenario.control)):
        if not overrides:
            continue
        try:
            node = OmegaConf.merge(node, overrides)
        except Exception as exc:  # omegaconf raises several error types
            raise ConfigError(f"{owner} control overrides {overrides} do not fit the control config: {exc}") from exc
    return as_schema(node, ControlConfig)


def rig_config_for(cfg: DictConfig, scenario: ScenarioConfig) -> DictConfig:
    """The rig config of a scenario: ``world.randomize``'s switches set to the scenario's ``vary``.

    Raises:
        ConfigError: the scenario varies the world but the rig has no simulated world.
    """
    if scenario.vary is None:
        return cfg
    factors = FACTORS if "all" in scenario.vary else tuple(scenario.vary)
    if factors and cfg.get("world") is None:
        raise ConfigError(f"scenario vary={list(scenario.vary)} needs the simulated world (world=sim)")
    switches = {f: {"enabled": f in factors} for f in FACTORS}
    return cast(DictConfig, OmegaConf.merge(cfg, {"world": {"randomize": switches}}))


def scenario_events(scenario: ScenarioConfig, placement: Placement, region: Any) -> EventsConfig:
    """The scripted events of one episode (played by :class:`servonet.evaluation.events.ScriptedEvents`).

    Each ``die_moves`` entry becomes a move to the placement's die position plus
    an offset of uniform length in ``distance_mm`` and uniform direction (drawn
    from the placement's seed), clipped into ``region``; pushes pass through.
    """
    rng = np.random.default_rng(placement.seed)
    moves = []
    x, y = placement.die_x_mm, placement.die_y_mm
    for move in scenario.die_moves if scenario.die else []:
        length, angle = rng.uniform(move.distance_mm[0], move.distance_mm[1]), rng.uniform(0.0, 2 * np.pi)
        x = float(np.clip(x + length * np.cos(angle), *region.x_mm))
        y = float(np.clip(y + length * np.sin(angle), *region.y_mm))
        moves.append(DieMoveEvent(t_s=move.t_s, die=[x, y, placement.die_yaw_deg]))
    return EventsConfig(name="evaluate", die_moves=moves, pushes=list(scenario.pushes))


def _predictors(
    label: str, baseline: BaselineConfig, policies: PolicySlots, rig: Any, cfg: DictConfig, control: ControlConfig
) -> Any:
    """What ``run_episode`` drives with: the networks, or the IBVS peer taught on this rig."""
    if baseline.kind == "ibvs":
        return IBVSPolicy.teach(rig, baseline.ibvs, ibvs_goal(cfg, control), settle_s=control.dt_s)
    return policies.predictors(label, baseline.kind)


def _reference_role(baseline: BaselineConfig) -> str:
    """The policy whose reference view the mount calibration matches: the one that ends the approach."""
    return "refine" if baseline.kind == "two_network" else "coarse"


def _calibrates(baseline: BaselineConfig, scenario: ScenarioConfig) -> bool:
    """Whether this baseline runs the mount calibration in this scenario's episodes (network kinds only)."""
    return baseline.kind != "ibvs" and (baseline.calibrate_mount or scenario.calibrate_mount)


def _teaches_under_mount(baseline: BaselineConfig, scenario: ScenarioConfig) -> bool:
    """Whether the IBVS peer is taught under the episode's mount (it calibrates where the networks do)."""
    return baseline.kind == "ibvs" and (baseline.calibrate_mount or scenario.calibrate_mount)


def ibvs_goal(cfg: DictConfig, control: ControlConfig) -> np.ndarray:
    """(6,) where the IBVS peer is taught: the sampling region's centre at z_a, orientation [0, 90, 0]."""
    region = cfg.sampling.region
    return np.array([float(np.mean(region.x_mm)), float(np.mean(region.y_mm)), control.arrival_z_mm, 0.0, 90.0, 0.0])


def check_plan(
    cfg: DictConfig,
    scenarios: Mapping[str, ScenarioConfig],
    plan: Mapping[str, list[Placement]],
    baselines: list[tuple[str, BaselineConfig]],
    calibration_heights_mm: tuple[float, ...] | None = None,
) -> Preflight:
    """Checks every placement of every scenario before the first episode moves the arm.

    Each placement's start pose, the arrival over its die and over every scripted
    die move, the lines from the start to them, the IBVS teach poses (when an
    IBVS baseline runs) and the mount calibration's views at ``calibration_heights_mm``
    (:meth:`EpisodePlan.calibration_heights_mm`; None: no calibration) in the scenarios
    that calibrate go through
    :func:`servonet.workspace.check_targets`.

    Raises:
        ReachabilityError: naming the placements file and row (or the scenario and
            placement), the point, the joint and its range.
    """
    workspace = as_schema(cfg.workspace, WorkspaceConfig)
    targets: list[Target] = []
    for sname, scenario in scenarios.items():
        by_control: dict[str, tuple[ControlConfig, list[BaselineConfig]]] = {}  # baselines sharing overrides
        for _, b in baselines:
            key = json.dumps(b.control, sort_keys=True, default=str)
            by_control.setdefault(key, (control_for(cfg, scenario, b), []))[1].append(b)
        for control, group in by_control.values():
            targets += _scenario_targets(cfg, sname, scenario, plan[sname], control, workspace)
            floor = episode_floor_of(control, workspace)
            ibvs = [b for b in group if b.kind == "ibvs"]
            if ibvs:
                goal = ibvs_goal(cfg, control)
                targets.append(Target("IBVS teach goal", tuple(goal), floor=floor))
                targets += [
                    Target("IBVS teach pose", tuple(p), approach_from=tuple(goal), floor=floor)
                    for p in teach_poses(goal, max(b.ibvs.teach_step_mm for b in ibvs))
                ]
            if calibration_heights_mm is not None and any(_calibrates(b, scenario) for b in group):
                targets += calibration_targets(ibvs_goal(cfg, control), calibration_heights_mm, floor)
    return check_targets(targets, workspace)


def _scenario_targets(
    cfg: DictConfig,
    sname: str,
    scenario: ScenarioConfig,
    placements: list[Placement],
    control: ControlConfig,
    workspace: WorkspaceConfig,
) -> list[Target]:
    """Every placement's start, arrivals (its die and each scripted move) and lines, under ``control``."""
    targets: list[Target] = []
    for i, pl in enumerate(placements):
        prefix = f"placements file {cfg.placements} row {i + 2}: " if cfg.placements else f"{sname} placement {i}: "
        dies = []
        if scenario.die:
            moves = scenario_events(scenario, pl, cfg.sampling.region).die_moves
            dies = [(pl.die_x_mm, pl.die_y_mm)] + [m.die[:2] for m in moves]
        targets += episode_targets(prefix, pl.start_pose, dies, control, workspace)
    return targets


_MLFLOW_NAME = re.compile(r"[\w\-. :/]+", re.ASCII)


def named_baselines(cfg: DictConfig) -> dict[str, tuple[str, BaselineConfig]]:
    """``label -> (config key under baselines, baseline)`` of every selected baseline, kinds checked.

    Raises:
        ConfigError: an unknown kind, no baseline, a label MLflow cannot name, or two baselines with
            one label (one report row each).
    """
    out: dict[str, tuple[str, BaselineConfig]] = {}
    for name, node in cfg.baselines.items():
        b = cast(BaselineConfig, OmegaConf.to_object(node))
        if b.kind not in BASELINE_KINDS:
            raise ConfigError(f"baselines.{name}.kind={b.kind!r} is not one of {list(BASELINE_KINDS)}")
        label = b.label or name
        if not _MLFLOW_NAME.fullmatch(label):  # it names the baseline's MLflow metrics and params
            raise ConfigError(
                f"baselines.{name}.label={label!r}: use letters, digits, spaces and _ - . : / only (MLflow names)"
            )
        if label in out:
            raise ConfigError(
                f"baselines.{name} and baselines.{out[label][0]} share the label {label!r}; give one a label"
            )
        out[label] = (str(name), b)
    if not out:
        raise ConfigError("no baseline selected; use e.g. baseline=two_network or baseline=all")
    return out


class EpisodePlan:
    """Everything one episode needs, built from the composed config alone.

    The coordinator and every worker process (``workers=N``) or Ray actor
    (``ray.address``) build the same plan from the same config, so an episode is
    named by ``(scenario, baseline label, index)`` and runs the same wherever it runs:
    each one on a fresh rig (IBVS taught on it), so its result depends on its
    placement, not on the episodes before it.

    Args:
        cfg: the composed ``evaluate`` config.
    """

    def __init__(self, cfg: DictConfig):
        self.cfg = cfg
        named = named_baselines(cfg)
        self.baselines = {label: b for label, (_, b) in named.items()}
        self.scenarios = {n: cast(ScenarioConfig, OmegaConf.to_object(s)) for n, s in cfg.scenarios.items()}
        if not self.scenarios:
            raise ConfigError("no scenario selected; use e.g. scenario=nominal or scenario=all")
        self.placements = {n: scenario_placements(cfg, n, s) for n, s in self.scenarios.items()}
        self.workspace = as_schema(cfg.workspace, WorkspaceConfig)
        # each scenario's rig config merged once, not per episode
        self.rig_configs = {n: rig_config_for(cfg, s) for n, s in self.scenarios.items()}
        models = Path(cfg.paths.cache_dir) / "models"
        self.policies = PolicySlots(
            cfg.policy, named, int(cfg.control.ort_threads), str(cfg.mlflow.tracking_uri), models
        )

    def tasks(self) -> list[tuple[str, str, int]]:
        """``(scenario, baseline label, index)`` of every episode, in report order."""
        return [
            (sname, label, i)
            for sname in self.scenarios
            for label, baseline in self.baselines.items()
            for i in range(len(self.placements[sname][: baseline.episodes]))
        ]

    def load_policies(self) -> None:
        """Loads (and checks) every policy a selected baseline drives with, before anything moves.

        Each network baseline's pair must be drivable under its control in every scenario (its z_a
        for an offset head: :func:`servonet.control.policies.check_heads`).

        Raises:
            PolicyError: a policy does not load, or a ``calibrate_mount`` baseline's policy has no reference view.
            ConfigError: a policy slot a baseline needs is not set, or holds another role.
        """
        for label, baseline in self.baselines.items():
            loaded = self.policies.predictors(label, baseline.kind)
            for role, policy in loaded.items():
                if baseline.head is not None and head_of(policy).kind != baseline.head:
                    raise PolicyError(
                        f"baseline {label!r} drives {baseline.head}-head policies, but its {role} policy "
                        f"({self.policies.source(role, label)}) has the {head_of(policy).kind} head; "
                        f"set its policy.{role}"
                    )
            if loaded:
                pair = PolicyPair(loaded["coarse"], loaded.get("refine"))
                for scenario in self.scenarios.values():
                    check_heads(pair, control_for(self.cfg, scenario, baseline))
        self.calibration_heights_mm()

    def calibration_heights_mm(self) -> tuple[float, ...] | None:
        """TCP heights of the mount calibration's views (the reference of every baseline that calibrates), mm.

        None when no baseline calibrates. Raises PolicyError when a reference view is missing.
        """
        heights: set[float] = set()
        for label, b in self.baselines.items():
            if any(_calibrates(b, s) for s in self.scenarios.values()):
                heights.update(self.policies.get(_reference_role(b), label).reference_view().heights_mm)
        return tuple(sorted(heights)) if heights else None

    def episode(self, task: tuple[str, str, int]) -> dict:
        """Runs one episode on a fresh rig; returns its report row."""
        sname, label, i = task
        cfg, scenario, baseline = self.cfg, self.scenarios[sname], self.baselines[label]
        pl = self.placements[sname][i]
        control = control_for(cfg, scenario, baseline)
        max_duration = scenario.max_duration_s if scenario.max_duration_s is not None else cfg.max_duration_s
        anchor = (pl.die_x_mm, pl.die_y_mm)
        with open_rig(self.rig_configs[sname]) as rig:
            world = None  # this episode's world, drawn from the placement's seed (sim)
            if rig.world is not None:
                world = rig.world.vary(pl.seed, anchor_xy_mm=anchor)
            correction = None  # the frames' mount correction, in this episode's world (network kinds)
            if baseline.kind == "ibvs":  # its teach is its calibration: under this episode's mount where it calibrates
                with calibration_world(rig, anchor, mount=_teaches_under_mount(baseline, scenario)):
                    predictors = _predictors(label, baseline, self.policies, rig, cfg, control)
            else:
                predictors = _predictors(label, baseline, self.policies, rig, cfg, control)
                calibrates = _calibrates(baseline, scenario)
                reference = self.policies.get(_reference_role(baseline), label).reference_view() if calibrates else None
                goal, timeout_s = ibvs_goal(cfg, control), baseline.ibvs.move_timeout_s
                correction = episode_mount_correction(rig, control, goal, timeout_s, reference, anchor)
            if not scenario.die:
                rig.clear_target()
            events = scenario_events(scenario, pl, cfg.sampling.region)
            result: EpisodeResult = run_episode(
                rig,
                predictors,
                control,
                start_pose=np.array(pl.start_pose),
                die=(pl.die_x_mm, pl.die_y_mm, pl.die_yaw_deg) if scenario.die else None,
                on_tick=ScriptedEvents(events, control.admittance.sensor_to_ee),
                max_duration_s=max_duration,
                start_timeout_s=cfg.move_timeout_s,
                workspace=self.workspace,
                image_correction=None if correction is None else correction.apply,
            )
        m = episode_metrics(result, cfg.success.blank_max_travel_mm, control.switching.refine_below_mm)
        return {"baseline": label, "scenario": sname, "episode": i, **pl.as_row(), **m, "world": json.dumps(world)}
