"""Typed config schemas of the hardware adapters (Hydra ConfigStore).

One schema per option of the ``robot``, ``camera`` and ``force_sensor`` groups
(pattern (b) of the team contract): ``conf/robot/meca500.yaml`` starts with
``defaults: [meca500_schema, _self_]``, so a mistyped key fails at composition.
"""

from __future__ import annotations

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore

from servonet.devices import SETTING_RANGES
from servonet.validation import check_range

__all__ = ["Meca500Config", "UsbCameraConfig", "BotaConfig", "register"]


@dataclass
class Meca500Config:
    """The Meca500 through mecademicpy.

    Attributes:
        kind: always ``meca500`` (the rig's switch).
        address: robot IP, optionally ``IP:PORT`` for a custom control port
            (the protocol twin); the monitoring port of firmware 8.4.x is fixed at 10001.
        connect_timeout_s: TCP connect timeout, s.
        activate_timeout_s: ActivateRobot completion timeout, s.
        home_timeout_s: Home completion timeout, s.
        command_timeout_s: timeout of every synchronous request (GetRt*, waits), s.
        vel_timeout_s: SetVelTimeout after every activation, s (the robot accepts
            0.001-1 s); None keeps the controller's own default (0.05 s). Not the
            servo loop's watchdog: every servo run sets that at its start from
            ``control.vel_timeout_periods`` x ``control.dt_s``.
        joint_vel_limit_percent: SetJointVelLimit after every activation, % of the
            nominal joint speeds (firmware >= 9.3 only; ignored with a warning before).
        cart_lin_vel_mm_s: SetCartLinVel after every activation, mm/s.
        synchronous_reads: GetRt* ask the robot (True, one round trip each) or
            return the newest cyclic value (False).
        handle_sigint: install a SIGINT handler that stops the arm before the
            KeyboardInterrupt propagates (main thread only).
        confirm_target_placement: the rig's real-robot ``place_target`` waits for
            the operator to press Enter on stdin (False: logs the request and goes on,
            for unattended runs against the protocol twin).
        target_snapshot_dir: where ``place_target`` saves the live view (PNG).
    """

    kind: str = "meca500"
    address: str = "192.168.0.100"
    connect_timeout_s: float = 5.0
    activate_timeout_s: float = 30.0
    home_timeout_s: float = 40.0
    command_timeout_s: float = 5.0
    vel_timeout_s: float | None = None
    joint_vel_limit_percent: float = 100.0
    cart_lin_vel_mm_s: float = 150.0
    synchronous_reads: bool = True
    handle_sigint: bool = True
    confirm_target_placement: bool = True
    target_snapshot_dir: str = "runs/operator"

    def __post_init__(self) -> None:
        for name in ("connect_timeout_s", "activate_timeout_s", "home_timeout_s", "command_timeout_s"):
            check_range(self, name, 0.0, 600.0, lo_open=True)
        check_range(self, "vel_timeout_s", *SETTING_RANGES["SetVelTimeout"], allow_none=True)
        check_range(self, "joint_vel_limit_percent", *SETTING_RANGES["SetJointVelLimit"])  # R3: <= Table 3.1
        check_range(self, "cart_lin_vel_mm_s", *SETTING_RANGES["SetCartLinVel"])


@dataclass
class UsbCameraConfig:
    """A USB (UVC) camera or a network stream through OpenCV.

    Attributes:
        kind: always ``usb``.
        source: device index (``"0"``) or a URL/file path OpenCV opens
            (``http://127.0.0.1:8081/stream.mjpg``).
        width: requested and delivered width, px (frames of another size are resized).
        height: requested and delivered height, px.
        fps: requested frame rate, Hz.
        read_timeout_s: ``read()`` waits at most this long for the first frame, s.
        reconnect_delay_s: pause between reopen attempts after the stream drops, s.
        max_frame_age_s: ``read()`` raises when the newest frame is older than this, s
            (the servo loop's own stale-frame rule is stricter; this catches a dead camera).
        stream_timeout_s: open/read timeout of a network stream (FFmpeg backend), s.
    """

    kind: str = "usb"
    source: str = "0"
    width: int = 640
    height: int = 480
    fps: float = 30.0
    read_timeout_s: float = 5.0
    reconnect_delay_s: float = 0.5
    max_frame_age_s: float = 2.0
    stream_timeout_s: float = 3.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            check_range(self, name, 1, 10000)
        for name in ("fps", "read_timeout_s", "max_frame_age_s", "stream_timeout_s"):
            check_range(self, name, 0.0, 600.0, lo_open=True)
        check_range(self, "reconnect_delay_s", 0.0, 600.0)


@dataclass
class BotaConfig:
    """A Bota Systems force/torque sensor through bota-driver.

    Attributes:
        kind: always ``bota``.
        config_file: the driver's JSON configuration (``driver_config`` with the
            communication interface and sensor operation); a relative path is taken
            from the repository's ``conf/`` folder first, then from the working
            directory. The default is the driver's dummy interface.
        tare_on_start: tare once after configuring, before streaming.
        read_timeout_s: ``read()`` waits at most this long for a frame, s.
        max_frame_age_s: ``read()`` raises when the newest frame is older than this, s.
        poll_period_s: how often the reader thread polls the driver for a new frame, s.
    """

    kind: str = "bota"
    config_file: str = "force_sensor/bota_dummy.json"
    tare_on_start: bool = True
    read_timeout_s: float = 1.0
    max_frame_age_s: float = 0.5
    poll_period_s: float = 0.005

    def __post_init__(self) -> None:
        for name in ("read_timeout_s", "max_frame_age_s", "poll_period_s"):
            check_range(self, name, 0.0, 600.0, lo_open=True)


def register(cs: ConfigStore) -> None:
    """Stores the hardware schemas in their groups (``<kind>_schema``)."""
    cs.store(group="robot", name="meca500_schema", node=Meca500Config)
    cs.store(group="camera", name="usb_schema", node=UsbCameraConfig)
    cs.store(group="force_sensor", name="bota_schema", node=BotaConfig)
