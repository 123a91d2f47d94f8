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
from servonet.errors import ConfigError
from servonet.evaluation.config import BASELINE_KINDS, BaselineConfig, SamplingConfig, ScenarioConfig
from servonet.evaluation.events import DieMoveEvent, EventsConfig, ScriptedEvents
from servonet.evaluation.ibvs import IBVSPolicy, teach_poses
from servonet.evaluation.metrics import episode_metrics
from servonet.evaluation.mount_calibration import calibration_targets, calibration_world, episode_mount_correction
from servonet.evaluation.placements import Placement, draw_placements, read_placements
from servonet.rig import open_rig
from servonet.sim.variation_config import FACTORS
from servonet.workspace import Preflight, Target, WorkspaceConfig, check_targets

__all__ = [
    "EpisodePlan",
    "baselines_of",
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


def control_for(cfg: DictConfig, scenario: ScenarioConfig) -> ControlConfig:
    """The control settings with the scenario's overrides merged (typed: a bad key is a ConfigError)."""
    try:
        node = OmegaConf.merge(cfg.control, scenario.control) if scenario.control else cfg.control
    except Exception as exc:  # omegaconf raises several error types
        raise ConfigError(
            f"scenario control overrides {scenario.control} do not fit the control config: {exc}"
        ) from exc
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


class _Policies:
    """Loads exported policies once, on first use."""

    def __init__(self, paths: DictConfig, ort_threads: int, tracking_uri: str, cache_dir: Path):
        self.paths = paths
        self.ort_threads = ort_threads
        self.tracking_uri, self.cache_dir = tracking_uri, cache_dir  # where models:/ URIs resolve and download
        self._loaded: dict[str, Any] = {}

    def get(self, role: str) -> Any:
        if role not in self._loaded:
            path = self.paths.get(role)
            if not path:
                raise ConfigError(f"policy.{role} is not set; give policy.{role}=DIR (an exported policy folder)")
            from servonet.deploy import Policy

            policy = Policy.load(
                str(path), threads=self.ort_threads, tracking_uri=self.tracking_uri, cache_dir=self.cache_dir
            )
            if policy.role != role:
                raise ConfigError(
                    f"policy.{role}={path} is a {policy.role} policy (policy.json role); pass the {role} policy"
                )
            self._loaded[role] = policy
        return self._loaded[role]

    def info(self) -> dict[str, dict]:
        """Slot -> what was loaded.

        Each: ``source``, the resolved registry version (``registered``) and the measured presence gate
        (``presence_threshold``).
        """
        return {
            role: {
                "source": str(self.paths.get(role)),
                "registered": p.registered and p.registered.as_dict(),
                "presence_threshold": p.presence_threshold,
            }
            for role, p in self._loaded.items()
        }


def _predictors(
    baseline: BaselineConfig, policies: _Policies, rig: Any, cfg: DictConfig, control: ControlConfig
) -> Any:
    """What ``run_episode`` drives with: the networks, or the IBVS peer taught on this rig."""
    if baseline.kind == "two_network":
        return {"coarse": policies.get("coarse"), "refine": policies.get("refine")}
    if baseline.kind == "coarse_only":
        return {"coarse": policies.get("coarse")}
    return IBVSPolicy.teach(rig, baseline.ibvs, ibvs_goal(cfg, control), settle_s=control.dt_s)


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
        control = control_for(cfg, scenario)
        for i, pl in enumerate(plan[sname]):
            prefix = f"placements file {cfg.placements} row {i + 2}: " if cfg.placements else f"{sname} placement {i}: "
            dies = []
            if scenario.die:
                moves = scenario_events(scenario, pl, cfg.sampling.region).die_moves
                dies = [(pl.die_x_mm, pl.die_y_mm)] + [m.die[:2] for m in moves]
            targets += episode_targets(prefix, pl.start_pose, dies, control, workspace)
        if any(b.kind == "ibvs" for _, b in baselines):
            goal, floor = ibvs_goal(cfg, control), episode_floor_of(control, workspace)
            step = max(b.ibvs.teach_step_mm for _, b in baselines if b.kind == "ibvs")
            targets.append(Target("IBVS teach goal", tuple(goal), floor=floor))
            targets += [
                Target("IBVS teach pose", tuple(p), approach_from=tuple(goal), floor=floor)
                for p in teach_poses(goal, step)
            ]
        if calibration_heights_mm is not None and any(_calibrates(b, scenario) for _, b in baselines):
            floor = episode_floor_of(control, workspace)
            targets += calibration_targets(ibvs_goal(cfg, control), calibration_heights_mm, floor)
    return check_targets(targets, workspace)


def baselines_of(cfg: DictConfig) -> list[tuple[str, BaselineConfig]]:
    """``(label, baseline)`` of every selected baseline, kinds checked."""
    out = []
    for name, node in cfg.baselines.items():
        b = cast(BaselineConfig, OmegaConf.to_object(node))
        if b.kind not in BASELINE_KINDS:
            raise ConfigError(f"baselines.{name}.kind={b.kind!r} is not one of {list(BASELINE_KINDS)}")
        out.append((b.label or name, b))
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
        self.baselines = dict(baselines_of(cfg))
        self.scenarios = {n: cast(ScenarioConfig, OmegaConf.to_object(s)) for n, s in cfg.scenarios.items()}
        if not self.scenarios:
            raise ConfigError("no scenario selected; use e.g. scenario=nominal or scenario=all")
        self.placements = {n: scenario_placements(cfg, n, s) for n, s in self.scenarios.items()}
        self.workspace = as_schema(cfg.workspace, WorkspaceConfig)
        models = Path(cfg.paths.cache_dir) / "models"
        self.policies = _Policies(cfg.policy, int(cfg.control.ort_threads), str(cfg.mlflow.tracking_uri), models)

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

        Raises:
            PolicyError: a policy does not load, or a ``calibrate_mount`` baseline's policy has no reference view.
        """
        kinds = {b.kind for b in self.baselines.values()}
        roles = (["coarse"] if kinds & {"two_network", "coarse_only"} else []) + (
            ["refine"] if "two_network" in kinds else []
        )
        loaded = {role: self.policies.get(role) for role in roles}
        if loaded:
            pair = PolicyPair(loaded["coarse"], loaded.get("refine"))
            for scenario in self.scenarios.values():  # each scenario's control (its z_a) must drive the heads
                check_heads(pair, control_for(self.cfg, scenario))
        self.calibration_heights_mm()

    def calibration_heights_mm(self) -> tuple[float, ...] | None:
        """TCP heights of the mount calibration's views (the reference of every baseline that calibrates), mm.

        None when no baseline calibrates. Raises PolicyError when a reference view is missing.
        """
        heights: set[float] = set()
        for b in self.baselines.values():
            if any(_calibrates(b, s) for s in self.scenarios.values()):
                heights.update(self.policies.get(_reference_role(b)).reference_view().heights_mm)
        return tuple(sorted(heights)) if heights else None

    def episode(self, task: tuple[str, str, int]) -> dict:
        """Runs one episode on a fresh rig; returns its report row."""
        sname, label, i = task
        cfg, scenario, baseline = self.cfg, self.scenarios[sname], self.baselines[label]
        pl = self.placements[sname][i]
        control = control_for(cfg, scenario)
        max_duration = scenario.max_duration_s if scenario.max_duration_s is not None else cfg.max_duration_s
        anchor = (pl.die_x_mm, pl.die_y_mm)
        with open_rig(rig_config_for(cfg, scenario)) as rig:
            world = None  # this episode's world, drawn from the placement's seed (sim)
            if rig.world is not None:
                world = rig.world.vary(pl.seed, anchor_xy_mm=anchor)
            correction = None  # the frames' mount correction, in this episode's world (network kinds)
            if baseline.kind == "ibvs":  # its teach is its calibration: under this episode's mount where it calibrates
                with calibration_world(rig, anchor, mount=_teaches_under_mount(baseline, scenario)):
                    predictors = _predictors(baseline, self.policies, rig, cfg, control)
            else:
                predictors = _predictors(baseline, self.policies, rig, cfg, control)
                calibrates = _calibrates(baseline, scenario)
                reference = self.policies.get(_reference_role(baseline)).reference_view() if calibrates else None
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
