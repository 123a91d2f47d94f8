"""Typed Hydra schemas of ``servonet-evaluate`` (thesis §6.3).

Registered by :func:`register` (called from :func:`servonet.schemas.register_all`):

* ``evaluate_schema`` — root of ``conf/evaluate.yaml`` (:class:`EvaluateConfig`).
  Scenarios (``conf/scenario/*.yaml``) and baselines (``conf/baseline/*.yaml``)
  are config groups whose options land under ``scenarios.<name>`` and
  ``baselines.<name>``, so ``scenario=[nominal,start_y]`` or ``baseline=ibvs``
  selects one or several; each node is typed (:class:`ScenarioConfig`,
  :class:`~servonet.evaluation.baselines.BaselineConfig`), so a mistyped key fails at composition.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.evaluation.baselines import BaselineConfig, PolicyPathsConfig
from servonet.evaluation.events import EventsConfig, PushEvent
from servonet.paths import PathsConfig
from servonet.sim.variation_config import FACTORS
from servonet.validation import check_each_choice

__all__ = [
    "RegionConfig",
    "SamplingConfig",
    "DieMoveConfig",
    "ScenarioConfig",
    "SuccessConfig",
    "MlflowConfig",
    "RayConfig",
    "EvaluateConfig",
    "register",
]


@dataclass
class RegionConfig:
    """An axis-aligned rectangle on the table, base frame.

    Attributes:
        x_mm: ``[lo, hi]`` along base x, mm.
        y_mm: ``[lo, hi]`` along base y, mm.
    """

    x_mm: list[float] = field(default_factory=lambda: [235.0, 275.0])
    y_mm: list[float] = field(default_factory=lambda: [-60.0, 60.0])


@dataclass
class SamplingConfig:
    """How seeded placements are drawn (when no ``placements`` file is given).

    The die is drawn uniformly in ``region`` intersected with the start pose's
    xy plus ``relative`` (so the die sits where the coarse grid put it relative
    to the camera: a start at y = -60 sees the die only within its own window).

    Attributes:
        region: absolute table region of the die (default: the coarse grid's
            cells, 4 x 13 cells of 10 mm around (255, 0): x in [235, 275]).
        relative: die offset window from the start pose's xy, mm.
        die_yaw_deg: ``[lo, hi]`` uniform die yaw, deg.
    """

    region: RegionConfig = field(default_factory=RegionConfig)
    relative: RegionConfig = field(default_factory=lambda: RegionConfig(x_mm=[-20.0, 20.0], y_mm=[-60.0, 60.0]))
    die_yaw_deg: list[float] = field(default_factory=lambda: [0.0, 0.0])


@dataclass
class DieMoveConfig:
    """The die is displaced during the approach (§6.3.1), by a random offset per episode.

    Attributes:
        t_s: time of the move after the loop's first tick, s.
        distance_mm: ``[lo, hi]`` uniform displacement length, mm (direction
            uniform, both from the placement's seed; the new position is
            clipped into the sampling region).
    """

    t_s: float = 3.0
    distance_mm: list[float] = field(default_factory=lambda: [10.0, 25.0])


@dataclass
class ScenarioConfig:
    """One §6.3 test condition.

    Attributes:
        description: one line for the report.
        start_poses: TCP start poses ``[x, y, z, α, β, γ]`` (mm, deg); episode
            ``i`` starts from ``start_poses[i % len]``. Ignored for the start
            position when a ``placements`` file gives it.
        die: false = blank table (no die; the arm must not wander).
        die_moves: displacements of the die during the approach.
        pushes: operator pushes (:class:`~servonet.evaluation.events.PushEvent`; ``force_sensor=sim``).
        control: overrides merged into the control config (e.g. ``{dls: false}``).
        episodes: episodes of this scenario (null: the root ``episodes``).
        max_duration_s: episode time limit on the rig's clock (null: root value).
        vary: the ``world.randomize`` factors (or ``all``) drawn per episode from the placement's
            seed, in place of those ``enabled`` switches; null: the switches as set.
        calibrate_mount: every baseline calibrates under the episode's mount (:attr:`BaselineConfig.calibrate_mount`).
    """

    description: str = ""
    start_poses: list[list[float]] = field(default_factory=lambda: [[255.0, 0.0, 190.0, 0.0, 90.0, 0.0]])
    die: bool = True
    die_moves: list[DieMoveConfig] = field(default_factory=list)
    pushes: list[PushEvent] = field(default_factory=list)
    control: dict[str, Any] = field(default_factory=dict)
    episodes: int | None = None
    max_duration_s: float | None = None
    vary: list[str] | None = None
    calibrate_mount: bool = False

    def __post_init__(self) -> None:
        if self.vary:
            check_each_choice(self, "vary", (*FACTORS, "all"))


@dataclass
class SuccessConfig:
    """What counts as a success besides the episode's own rule.

    A die episode succeeds when it ``reached`` the die: stopped at z_a within
    ``control.success_threshold_mm`` (the one home of that threshold, shared
    with ``servonet-servo``).

    Attributes:
        blank_max_travel_mm: blank table: largest TCP displacement from the
            start allowed, mm.
    """

    blank_max_travel_mm: float = 5.0


@dataclass
class MlflowConfig:
    """Where the evaluation run is logged.

    Attributes:
        enabled: log an MLflow run.
        tracking_uri: MLflow tracking URI (``${paths.mlflow_uri}``).
        experiment: experiment name.
        run_name: run name (empty: MLflow picks one).
    """

    enabled: bool = True
    tracking_uri: str = MISSING
    experiment: str = "servonet-evaluate"
    run_name: str = ""


@dataclass
class RayConfig:
    """A Ray cluster for the episodes (``servonet.evaluation.parallel``).

    Attributes:
        address: null = no Ray; ``local`` = start one on this machine; ``auto`` or
            ``ray://head:10001`` = an existing cluster (every node needs servonet installed).
        num_cpus: cores a ``local`` Ray may use (null: all).
        cpus_per_worker: cores each episode actor reserves (``workers`` actors).
    """

    address: str | None = None
    num_cpus: int | None = None
    cpus_per_worker: float = 1.0


@dataclass
class EvaluateConfig:
    """Root of ``servonet-evaluate``.

    Attributes:
        policy: exported policies.
        baselines: the compared controllers (``baseline=`` group).
        scenarios: the §6.3 conditions (``scenario=`` group).
        episodes: episodes per scenario and baseline.
        seed: seed of the drawn placements and of each episode's events.
        placements: CSV file of placements (``die_x, die_y, die_yaw, start_x,
            start_y, start_z``, optional ``seed``); null = draw by ``seed``.
        sampling: how placements are drawn (group ``sampling``, shared with
            ``servonet-workspace``, which draws its region).
        success: success criteria besides ``control.success_threshold_mm``.
        max_duration_s: default episode time limit on the rig's clock, s.
        move_timeout_s: limit of each reset move (MovePose to the start), s.
        out: output folder (report.json, report.md, plots, episodes.csv).
        progress: show the progress (a bar on a terminal, lines when piped).
        workers: processes running episodes in parallel (simulated rig only; null = one per core);
            with ``ray.address`` the number of Ray actors. Same rows as serial.
        ray: a Ray cluster for the episodes.
        mlflow: MLflow logging.
        robot, camera, force_sensor, world: rig nodes for
            :func:`servonet.rig.open_rig` (typed by their own groups).
        control: servo-loop settings (typed by the control group).
        paths: where servonet writes (``conf/paths``).
        workspace: what every placement, start pose and die move is checked against
            before the first episode moves the arm (typed by the workspace group).
    """

    policy: PolicyPathsConfig = field(default_factory=PolicyPathsConfig)
    baselines: dict[str, BaselineConfig] = field(default_factory=dict)
    scenarios: dict[str, ScenarioConfig] = field(default_factory=dict)
    episodes: int = 50
    seed: int = 0
    placements: str | None = None
    sampling: SamplingConfig = MISSING
    success: SuccessConfig = field(default_factory=SuccessConfig)
    max_duration_s: float = 60.0
    move_timeout_s: float = 60.0
    out: str = MISSING
    progress: bool = True
    workers: int | None = 1
    ray: RayConfig = field(default_factory=RayConfig)
    mlflow: MlflowConfig = field(default_factory=MlflowConfig)
    robot: Any = MISSING
    camera: Any = MISSING
    force_sensor: Any = None
    world: Any = None
    control: Any = MISSING
    paths: PathsConfig = MISSING
    workspace: Any = MISSING


def register(cs: ConfigStore) -> None:
    """Stores ``evaluate_schema``, ``sampling/default_schema`` and ``events/schema`` in Hydra's ConfigStore."""
    cs.store(name="evaluate_schema", node=EvaluateConfig)
    cs.store(group="sampling", name="default_schema", node=SamplingConfig)
    cs.store(group="events", name="schema", node=EventsConfig)
