"""The whole twin: the simulated rig in real time, the protocol server and the MJPEG stream.

:func:`open_twin` opens the sim rig (``robot=sim``, ``camera=sim``, ``world``),
advances the world's clock at wall rate from a thread, serves the
robot behind the Meca500 protocol and, when ``mjpeg_port`` is set, renders the
endoscope at ``mjpeg_fps`` from a thread and serves it as MJPEG::

    with open_twin(cfg) as twin:
        robot = mecademicpy.robot.Robot()
        robot.Connect(twin.address)
        cap = cv2.VideoCapture(twin.stream_url)
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass

from omegaconf import DictConfig

from servonet.config_utils import as_schema, validate_config
from servonet.errors import ConfigError
from servonet.rig import Rig, open_rig
from servonet.sim import SimClock, SimRobotConfig
from servonet.twin.mjpeg import MjpegServer
from servonet.twin.server import TwinServer
from servonet.workspace import Target, WorkspaceConfig, check_arrival_height, check_targets, table_floor

__all__ = ["Twin", "open_twin"]

log = logging.getLogger(__name__)

_MAX_CATCH_UP_S = 0.05  # s of simulated time one clock tick may replay after a stall


@dataclass
class Twin:
    """A running twin.

    Attributes:
        rig: the simulated rig underneath (``rig.world``, ``rig.robot``, ``rig.clock``).
        server: the protocol server.
        mjpeg: the endoscope stream, or None when ``mjpeg_port`` is null.
    """

    rig: Rig
    server: TwinServer
    mjpeg: MjpegServer | None

    @property
    def address(self) -> str:
        """``IP:PORT`` for mecademicpy's ``Connect``."""
        return f"{self.server.host}:{self.server.port}"

    @property
    def stream_url(self) -> str | None:
        """The MJPEG URL for ``cv2.VideoCapture`` (None without a stream)."""
        return None if self.mjpeg is None else self.mjpeg.url


@contextmanager
def open_twin(cfg: DictConfig) -> Iterator[Twin]:
    """Starts the twin from a ``twin`` config (see :class:`~servonet.twin.TwinConfig`).

    ``port: 0`` / ``mjpeg_port: 0`` pick free ports (read them from the Twin).

    Raises:
        ConfigError: a setting out of range, a non-simulated robot/camera, a busy port, a bad
            firmware version.
        ReachabilityError: the die's arrival pose is outside the workspace (before anything opens).
    """
    validate_config(cfg)
    if cfg.robot.kind != "sim" or cfg.camera.kind != "sim":
        raise ConfigError(
            f"servonet-twin serves the simulated arm: robot.kind={cfg.robot.kind!r} and "
            f"camera.kind={cfg.camera.kind!r} must both be 'sim'"
        )
    if cfg.die is not None:
        if len(cfg.die) != 3:
            raise ConfigError(f"die must be [x_mm, y_mm, yaw_deg] or null, got {list(cfg.die)}")
        _check_die(cfg)
    with ExitStack() as stack:
        rig = stack.enter_context(open_rig(cfg))
        if cfg.die is not None:
            rig.place_target(*[float(v) for v in cfg.die])
        server = TwinServer(
            rig.robot,
            rig.world.lock,
            host=cfg.host,
            port=cfg.port,
            monitor_port=cfg.monitor_port,
            firmware_version=str(cfg.firmware_version),
            serial=cfg.serial,
            monitoring_interval_s=cfg.monitoring_interval_s,
        )
        stack.callback(server.close)
        stop_clock = threading.Event()
        clock_thread = threading.Thread(target=_run_clock, args=(rig.clock, stop_clock), name="twin-clock", daemon=True)
        clock_thread.start()
        stack.callback(clock_thread.join, 5.0)
        stack.callback(stop_clock.set)
        server.start()
        mjpeg = None
        if cfg.mjpeg_port is not None:
            mjpeg = MjpegServer(cfg.host, cfg.mjpeg_port, cfg.jpeg_quality)
            stack.callback(mjpeg.close)
            stop = threading.Event()
            thread = threading.Thread(
                target=_serve_frames, args=(rig, mjpeg, cfg.mjpeg_fps, stop), name="twin-frames", daemon=True
            )
            thread.start()
            stack.callback(thread.join, 5.0)
            stack.callback(stop.set)
        log.info(
            "twin: Meca500 v%s on %s:%d%s%s",
            cfg.firmware_version,
            server.host,
            server.port,
            f", monitoring {server.monitor_port}" if server.monitor_port else "",
            f", endoscope {mjpeg.url}" if mjpeg else "",
        )
        yield Twin(rig=rig, server=server, mjpeg=mjpeg)


def _check_die(cfg: DictConfig) -> None:
    """The die's arrival pose must be usable from where the arm starts (workspace margins, floor)."""
    workspace = as_schema(cfg.workspace, WorkspaceConfig)
    check_arrival_height(cfg.arrival_z_mm, workspace, key="arrival_z_mm")
    pose = (float(cfg.die[0]), float(cfg.die[1]), float(cfg.arrival_z_mm), *map(float, cfg.arrival_orientation_deg))
    seed = as_schema(cfg.robot, SimRobotConfig).initial_joints_deg
    check_targets([Target("twin die arrival", pose, floor=table_floor(workspace))], workspace, seed_deg=seed)


def _run_clock(clock: SimClock, stop: threading.Event) -> None:
    """Advances the simulated clock by the elapsed wall time, in its substeps.

    Unlike ``SimClock.start_background`` it never catches up more than
    ``_MAX_CATCH_UP_S`` at once: when this thread was starved (a loaded machine), the
    world loses that time instead of replaying it in a burst, so a velocity timeout
    never lasts less wall time than it should.
    """
    last = time.monotonic()
    while not stop.wait(clock.substep_s):
        now = time.monotonic()
        clock.advance(min(now - last, _MAX_CATCH_UP_S))
        last = now


def _serve_frames(rig: Rig, mjpeg: MjpegServer, fps: float, stop: threading.Event) -> None:
    """Renders the endoscope at ``fps`` (Hz) and publishes each frame."""
    period_s = 1.0 / fps
    while not stop.wait(period_s):
        mjpeg.publish(rig.camera.read().image)
