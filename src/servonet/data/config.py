"""Typed Hydra schemas of the data stage: grid-scan collection, the DataModule, the tools.

Registered by :func:`register` (called from :func:`servonet.schemas.register_all`):

* ``collect_schema`` — root of ``conf/collect.yaml`` (:class:`CollectConfig`),
  with ``grid`` typed as :class:`GridConfig` (``conf/grid/coarse.yaml``,
  ``conf/grid/refine.yaml``);
* ``data/schema`` — first default of ``conf/data/default.yaml``
  (:class:`DataConfig`), so the train app's ``- data: default`` is validated;
* ``data_tools_schema`` — root of ``conf/data_tools.yaml`` (:class:`DataToolsConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.data.distractor_config import DistractorConfig
from servonet.devices import SETTING_RANGES
from servonet.paths import PathsConfig
from servonet.validation import check_length, check_range

__all__ = [
    "GridConfig",
    "CollectConfig",
    "AugmentConfig",
    "DistractorConfig",
    "DataConfig",
    "StatsConfig",
    "DataToolsConfig",
    "register",
]


@dataclass
class GridConfig:
    """One grid scan (thesis §4.1, §6.1–6.2).

    Cell ``(r, c)`` (``r`` = row along base x, ``c`` = column along base y) has its
    centre at ``x = center_x_mm + (r - (rows - 1) / 2) * step_mm`` and
    ``y = center_y_mm + (c - (cols - 1) / 2) * step_mm``.

    Attributes:
        kind: ``coarse`` or ``refine`` (written to meta.json; picks the policy role).
        rows: number of cells along base x.
        cols: number of cells along base y.
        step_mm: cell pitch Δ, mm.
        center_x_mm: grid centre x, mm.
        center_y_mm: grid centre y, mm.
        base_pose: start pose of every approach ``[x, y, z, α, β, γ]`` (mm, deg).
        z_arrival_mm: z_a, TCP height of the hover/arrival pose, mm.
        speed_mm_s: MoveLin speed (SetCartLinVel), mm/s.
        log_period_s: T_l, logging period on the rig's clock, s.
        eta_linear_mm_s: η1, threshold on ||v|| (mm/s).
        eta_angular_deg_s: η2, threshold on ||ω|| (deg/s).
        yaw_range_deg: collection with rotation (issue 12), deg in [0, 45]. 0 (default): every
            pose keeps the base pose's orientation (the thesis's scans, bit for bit). Above 0:
            each trajectory arrives with the fingers parallel to the die's faces (the die's yaw
            folded into [-45, 45) about the base's vertical axis, from the working orientation)
            and starts at the base pose turned by that yaw minus a turn drawn uniformly in
            ±yaw_range_deg (kept where the start lies within ±45° of the working orientation),
            so the approach MoveLin turns the tool by the drawn amount. At most
            45: beyond, the die's 90° symmetry makes the remaining turn ambiguous in the image.
    """

    kind: str = MISSING
    rows: int = MISSING
    cols: int = MISSING
    step_mm: float = MISSING
    center_x_mm: float = MISSING
    center_y_mm: float = MISSING
    base_pose: list[float] = MISSING
    z_arrival_mm: float = MISSING
    speed_mm_s: float = MISSING
    log_period_s: float = MISSING
    eta_linear_mm_s: float = MISSING
    eta_angular_deg_s: float = MISSING
    yaw_range_deg: float = 0.0

    def __post_init__(self) -> None:
        check_range(self, "rows", 1)
        check_range(self, "cols", 1)
        check_range(self, "step_mm", 0.0, lo_open=True)
        check_length(self, "base_pose", 6)
        check_range(self, "speed_mm_s", *SETTING_RANGES["SetCartLinVel"])  # the MoveLin speed the arm is sent
        check_range(self, "log_period_s", 0.001, 1.0)
        check_range(self, "eta_linear_mm_s", 0.0)
        check_range(self, "eta_angular_deg_s", 0.0)
        check_range(self, "yaw_range_deg", 0.0, 45.0)


@dataclass
class CollectConfig:
    """Root of ``servonet-collect``.

    Attributes:
        grid: the scan.
        robot, camera, force_sensor, world: rig nodes (owned and typed by the
            sim/hardware groups), handed to :func:`servonet.rig.open_rig`.
        workspace: what every cell, the base pose and each MoveLin are checked
            against before anything moves (typed by the ``workspace`` group).
        out: dataset folder to create or resume.
        seed: seed of every random choice (yaw jitter, blanks, each trajectory's world seed).
        die_yaw_deg: nominal die yaw at every cell, deg.
        die_yaw_jitter_deg: half-width of the uniform yaw jitter, deg (0 = none).
        die_xy_jitter_mm: half-width of the uniform jitter of each trajectory's die about its
            cell centre, in x and in y, mm, at most half the cell pitch (0 = none: the die and the
            hover/arrival pose at the centre, the thesis's scan). Above 0 the arrivals cover the
            cells' whole area instead of their centres, so a die anywhere in the region is inside
            the data (issue 11: dies between the outer row's centre and the region's edge).
        blank_fraction: extra trajectories with the die absent (zero labels),
            as a fraction of the number of cells (ch. 7); rounded.
        png_compression: PNG zlib level 0–9 (1 = fast).
        png_filter: PNG row filter (``none`` | ``sub`` | ``up`` | ``avg`` | ``paeth`` |
            ``all``); ``none`` encodes sim frames ~2.5x faster than libpng's
            adaptive ``all`` at about the same size. Pixels are identical either way.
        writer_queue: frames buffered between the capture loop and the writer thread.
        fsync: fsync labels.csv each time a finished trajectory is committed.
        workers: recording processes; null = auto (one per available core on a
            simulated rig, 1 on hardware). More than 1 needs a simulated rig.
        move_timeout_s: limit for each MovePose/MoveLin to finish, s.
        progress: show the rich progress bar.
        paths: where servonet writes (``conf/paths``).
    """

    grid: GridConfig = MISSING
    robot: Any = MISSING
    camera: Any = MISSING
    force_sensor: Any = None
    world: Any = None
    workspace: Any = MISSING
    out: str = MISSING
    seed: int = 0
    die_yaw_deg: float = 0.0
    die_yaw_jitter_deg: float = 0.0
    die_xy_jitter_mm: float = 0.0
    blank_fraction: float = 0.0
    png_compression: int = 1
    png_filter: str = "none"
    writer_queue: int = 64
    fsync: bool = True
    workers: int | None = None
    move_timeout_s: float = 120.0
    progress: bool = True
    paths: PathsConfig = MISSING

    def __post_init__(self) -> None:
        check_range(self, "die_yaw_jitter_deg", 0.0, 180.0)
        if isinstance(self.grid, GridConfig):  # the cells tile the region: a die stays in its own
            check_range(self, "die_xy_jitter_mm", 0.0, self.grid.step_mm / 2.0)
        check_range(self, "blank_fraction", 0.0)
        check_range(self, "png_compression", 0, 9)
        check_range(self, "writer_queue", 1)
        check_range(self, "workers", 1, allow_none=True)
        check_range(self, "move_timeout_s", 0.0, lo_open=True)


@dataclass
class AugmentConfig:
    """Train-split augmentation (ch. 7); every part is off when ``enabled`` is false.

    Attributes:
        enabled: master switch.
        brightness: additive brightness offset, uniform in ±brightness (image in [0, 1]).
        contrast: contrast factor, uniform in 1 ± contrast, around the image mean.
        colour_jitter: per-channel gain, uniform in 1 ± colour_jitter (white balance).
        blur_sigma_px: Gaussian blur sigma uniform in [0, blur_sigma_px], px at ``image_hw``.
        shift_px: largest translation, px at ``image_hw`` (edges replicated); the
            fingertips move with the die, as under a camera-mount tilt.
        noise_std: std of additive Gaussian noise (image in [0, 1]).
        distractors: objects drawn onto the frame off the die, before the photometric changes.
        rotate_deg: the sample turned as by a tool yaw uniform in ±rotate_deg about base z, the
            label's x, y part with it (:func:`servonet.data.augment.augment_sample`), deg; 0: never.
            For a loop that turns the tool without a policy trained to (``control.image_yaw``);
            refused for data collected with rotation (its yaw label would not turn).
    """

    enabled: bool = False
    brightness: float = 0.1
    contrast: float = 0.1
    colour_jitter: float = 0.0
    blur_sigma_px: float = 0.0
    shift_px: int = 4
    noise_std: float = 0.01
    distractors: DistractorConfig = field(default_factory=DistractorConfig)
    rotate_deg: float = 0.0

    def __post_init__(self) -> None:
        check_range(self, "rotate_deg", 0.0, 180.0)
        check_range(self, "brightness", 0.0, 1.0)
        check_range(self, "contrast", 0.0, 1.0)
        check_range(self, "colour_jitter", 0.0, 1.0)
        check_range(self, "blur_sigma_px", 0.0, 5.0)
        check_range(self, "shift_px", 0, 64)
        check_range(self, "noise_std", 0.0, 1.0)


@dataclass
class DataConfig:
    """Settings of :class:`servonet.data.VelocityDataModule` (``conf/data/default.yaml``).

    Attributes:
        paths: dataset folders (one kind each; several are concatenated).
        image_hw: network input ``[H, W]`` px; must keep the frames' aspect ratio.
        split: ``cell`` (whole trajectories held out) or ``frame`` (seeded shuffle).
        val_fraction: share of trajectories (``cell``) or frames (``frame``) for validation.
        seed: split seed.
        batch_size: samples per batch.
        num_workers: DataLoader workers.
        cache_dir: where the decoded uint8 caches ``<hash>_<H>x<W>.npy`` live.
        cache_workers: threads decoding PNGs while a cache is built.
        augment: train-split augmentation.
    """

    paths: list[str] = field(default_factory=list)
    image_hw: list[int] = field(default_factory=lambda: [240, 320])
    split: str = "cell"
    val_fraction: float = 0.2
    seed: int = 0
    batch_size: int = 10
    num_workers: int = 0
    cache_dir: str = "runs/cache"
    cache_workers: int = 2
    augment: AugmentConfig = field(default_factory=AugmentConfig)


@dataclass
class StatsConfig:
    """``servonet-data stats`` outputs.

    Attributes:
        out_dir: where the PNGs go; empty = the Hydra run folder.
        sheet_trajectories: trajectories shown in the contact sheet (evenly spread).
        sheet_frames: frames per trajectory in the contact sheet (evenly spread).
        thumb_hw: thumbnail size ``[H, W]`` px.
        bins: histogram bins per label component.
    """

    out_dir: str = ""
    sheet_trajectories: int = 8
    sheet_frames: int = 6
    thumb_hw: list[int] = field(default_factory=lambda: [120, 160])
    bins: int = 41


@dataclass
class DataToolsConfig:
    """Root of ``servonet-data`` (``servonet-data check DIR`` = ``cmd=check dir=DIR``).

    Attributes:
        cmd: ``check`` or ``stats``.
        dir: dataset folder.
        decode: ``check`` decodes every PNG and verifies its CRC (false: headers only).
        stats: ``stats`` outputs.
        paths: where servonet writes (``conf/paths``).
    """

    cmd: str = MISSING
    dir: str = MISSING
    decode: bool = True
    stats: StatsConfig = field(default_factory=StatsConfig)
    paths: PathsConfig = MISSING


def register(cs: ConfigStore) -> None:
    """Stores the data-stage schemas in Hydra's ConfigStore."""
    cs.store(name="collect_schema", node=CollectConfig)
    cs.store(group="data", name="schema", node=DataConfig)
    cs.store(name="data_tools_schema", node=DataToolsConfig)
