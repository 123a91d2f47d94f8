"""Typed settings of ``servonet-servo`` (``conf/servo.yaml``): policies, rig, events, recording.

The loop's own settings are :class:`servonet.control.config.ControlConfig`, the
scripted events :class:`servonet.evaluation.config.EventsConfig`; this root
adds what the application does around the loop (which policies, where to
start, what to record).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.control.config import ControlConfig
from servonet.evaluation.config import EventsConfig
from servonet.paths import PathsConfig
from servonet.validation import check_length, check_range
from servonet.workspace.config import WorkspaceConfig

__all__ = ["CalibrateConfig", "PolicyPathsConfig", "ServoConfig", "ServoRecordConfig", "register"]


@dataclass
class PolicyPathsConfig:
    """Exported policy folders or ``models:/servonet-<role>@<alias>`` URIs (refine optional)."""

    coarse: str = MISSING
    refine: str | None = None


@dataclass
class ServoRecordConfig:
    """What ``servonet-servo`` records besides the table and summary.

    Attributes:
        video: endoscope video (``endoscope.mp4``).
        scene_video: external view (``scene.mp4``, sim only).
        video_every: keep one tick in this many in the videos.
        overlay: draw the predicted velocity and the loop's state on the endoscope video
            (:func:`servonet.apps.overlay.draw_overlay`).
        plots: PNG plots.
        mlflow: log the run (params, summary metrics, the record folder).
        tracking_uri: MLflow tracking URI (``${paths.mlflow_uri}``).
        experiment: MLflow experiment name.
    """

    video: bool = True
    scene_video: bool = True
    video_every: int = 1
    overlay: bool = True
    plots: bool = True
    mlflow: bool = True
    tracking_uri: str = MISSING
    experiment: str = "servonet-servo"

    def __post_init__(self) -> None:
        check_range(self, "video_every", 1)


@dataclass
class ServoConfig:
    """Root of ``servonet-servo``.

    Attributes:
        robot, camera, force_sensor, world: device groups (sim or hardware options).
        control: the loop (``conf/control``).
        workspace: what the start, the die placement and the approach are checked against
            before anything moves, and the table plane of the safety floor (``conf/workspace``).
        events: scripted events (``conf/events``).
        policy: coarse and optional refine policies.
        die: die placement ``[x_mm, y_mm, yaw_deg]`` (null: leave the scene as is).
        start: start TCP pose ``[x, y, z, a, b, g]`` mm/deg (null: start where the arm is).
        out: record folder.
        dls: damped least squares (false: plain inverse, §6.3.3); sets ``control.dls``.
        start_timeout_s: time allowed for the move to the start pose, s.
        record: recording options.
        viewer: Rerun view of the run (:mod:`servonet.apps.live`): null = none, ``rerun`` = stream
            to a spawned viewer, ``rrd`` = save ``<out>/servo.rrd``, a path ending in ``.rrd`` = save there.
        progress_s: print a progress line every this many seconds of wall time; null/0 = quiet.
        paths: where servonet writes (``conf/paths``).
    """

    robot: Any = MISSING
    camera: Any = MISSING
    force_sensor: Any = MISSING
    world: Any = None
    control: ControlConfig = MISSING
    workspace: WorkspaceConfig = MISSING
    events: EventsConfig = MISSING
    policy: PolicyPathsConfig = field(default_factory=PolicyPathsConfig)
    die: list[float] | None = field(default_factory=lambda: [255.0, 0.0, 0.0])
    start: list[float] | None = field(default_factory=lambda: [255.0, 0.0, 190.0, 0.0, 90.0, 0.0])
    out: str = MISSING
    dls: bool = True
    start_timeout_s: float = 60.0
    record: ServoRecordConfig = field(default_factory=ServoRecordConfig)
    viewer: str | None = None
    progress_s: float | None = 2.0
    paths: PathsConfig = MISSING

    def __post_init__(self) -> None:
        check_range(self, "start_timeout_s", 0.0, lo_open=True)


@dataclass
class CalibrateConfig:
    """Root of ``servonet-calibrate``: the mount calibration, written as JSON for ``control.mount_correction``.

    Attributes:
        robot, camera, force_sensor, world: device groups (sim or hardware options).
        control: the loop's settings (z_a, the settle time ``dt_s``; ``conf/control``).
        workspace: what the calibration's poses are checked against before anything moves.
        policy: the exported policy whose reference view is matched (the refine policy of a
            two-network pair: it ends the approach); folder or ``models:/`` URI.
        die_xy_mm: where the die is placed for the calibration (under the TCP), ``[x, y]`` mm.
        orientation_deg: the TCP orientation of every view, ``[a, b, g]`` deg.
        move_timeout_s: limit of each move, s.
        out: the JSON file written.
        paths: where servonet writes (``conf/paths``).
    """

    robot: Any = MISSING
    camera: Any = MISSING
    force_sensor: Any = None
    world: Any = None
    control: ControlConfig = MISSING
    workspace: WorkspaceConfig = MISSING
    policy: str = MISSING
    die_xy_mm: list[float] = field(default_factory=lambda: [255.0, 0.0])
    orientation_deg: list[float] = field(default_factory=lambda: [0.0, 90.0, 0.0])
    move_timeout_s: float = 30.0
    out: str = MISSING
    paths: PathsConfig = MISSING

    def __post_init__(self) -> None:
        check_length(self, "die_xy_mm", 2)
        check_length(self, "orientation_deg", 3)
        check_range(self, "move_timeout_s", 0.0, lo_open=True)


def register(cs: ConfigStore) -> None:
    """Stores ``servo_schema`` and ``calibrate_schema``."""
    cs.store(name="servo_schema", node=ServoConfig)
    cs.store(name="calibrate_schema", node=CalibrateConfig)
