"""Typed config of ``servonet-twin`` (root schema ``twin_schema``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.devices import SETTING_RANGES
from servonet.paths import PathsConfig
from servonet.validation import check_range

__all__ = ["TwinConfig", "register"]


@dataclass
class TwinConfig:
    """The Meca500 protocol twin (``conf/twin.yaml``).

    Attributes:
        host: address the servers listen on (loopback only by design).
        port: control port, the ``IP:PORT`` that mecademicpy's ``Connect`` gets (0: a free port).
        monitor_port: monitoring port for firmware < 9 (mecademicpy hard-codes 10001).
        firmware_version: advertised version ``X.Y.Z`` (8.4.x: real-time data on the
            monitoring port; >= 9.0 on the control port; >= 11.1.5 is refused because
            mecademicpy would switch to its JSON API).
        serial: advertised serial number.
        monitoring_interval_s: period of the cyclic real-time stream, s.
        mjpeg_port: port of the MJPEG endoscope stream (null: no stream, 0: a free port).
        mjpeg_fps: rate at which endoscope frames are rendered and served, Hz.
        jpeg_quality: JPEG quality of the stream, 1-100.
        die: die placement ``[x_mm, y_mm, yaw_deg]`` at start, or null for none; its arrival
            pose (xy at ``arrival_z_mm``, ``arrival_orientation_deg``) is checked against the
            workspace before the twin serves.
        arrival_z_mm: z_a of the clients' servo loop, mm: the height at which the die must be reachable.
        arrival_orientation_deg: ``[alpha, beta, gamma]`` of the clients' arrival pose, deg.
        duration_s: stop after this many wall seconds (null: until SIGINT/SIGTERM).
        world: the simulated world (group ``world``).
        robot: the simulated arm behind the protocol (group ``robot``, ``sim``).
        camera: the simulated endoscope (group ``camera``, ``sim``).
        paths: where servonet writes (``conf/paths``).
        workspace: what the die placement is checked against (group ``workspace``).
    """

    host: str = "127.0.0.1"
    port: int = 10000
    monitor_port: int = 10001
    firmware_version: str = "9.3.0"
    serial: str = "M500-TWIN-0001"
    monitoring_interval_s: float = 0.015
    mjpeg_port: int | None = 8081
    mjpeg_fps: float = 30.0
    jpeg_quality: int = 90
    die: list[float] | None = field(default_factory=lambda: [255.0, 0.0, 0.0])
    arrival_z_mm: float = 17.0
    arrival_orientation_deg: list[float] = field(default_factory=lambda: [0.0, 90.0, 0.0])
    duration_s: float | None = None
    world: Any = MISSING
    robot: Any = MISSING
    camera: Any = MISSING
    paths: PathsConfig = MISSING
    workspace: Any = MISSING

    def __post_init__(self) -> None:
        check_range(self, "port", 0, 65535)
        check_range(self, "monitor_port", 1, 65535)
        check_range(self, "mjpeg_port", 0, 65535, allow_none=True)
        check_range(self, "monitoring_interval_s", *SETTING_RANGES["SetMonitoringInterval"])
        check_range(self, "mjpeg_fps", 0.0, 120.0, lo_open=True)
        check_range(self, "jpeg_quality", 1, 100)
        check_range(self, "duration_s", 0.0, lo_open=True, allow_none=True)


def register(cs: ConfigStore) -> None:
    """Stores ``twin_schema``."""
    cs.store(name="twin_schema", node=TwinConfig)
