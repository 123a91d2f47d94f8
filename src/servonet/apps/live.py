"""Following a servo run while it happens: progress lines and the Rerun view (live viewer or ``.rrd`` file).

``servonet-servo viewer=rerun`` spawns a Rerun viewer and streams the run to it (as
LeRobot's ``--display_data`` does); ``viewer=rrd`` saves ``<out>/servo.rrd`` and
``viewer=/path/run.rrd`` saves there, to replay with ``rerun <file>.rrd``. Per tick
(timelines ``step`` and ``sim_time``):

* ``endoscope/image`` the frame the tick used with :func:`servonet.apps.overlay.draw_overlay`
  drawn on it, ``endoscope/v_pred`` the predicted velocity as a 2-D arrow;
* ``world/tcp`` the TCP position and ``world/tcp_path`` its path so far (mm), ``world/die``;
* ``status/branch`` (text on change), ``status/z_mm``;
* ``joints/speed_ratio/J1..J6`` |commanded joint speed| / limit, with ``joints/speed_ratio/limit`` = 1;
* ``safety/status`` (text on change, WARN unless ``OK``) and ``safety/bits``.

rerun-sdk is the optional extra ``servonet[viewer]``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from servonet.apps.overlay import draw_overlay, image_velocity
from servonet.errors import ConfigError

__all__ = ["Recorders", "RerunView", "ServoProgress", "open_view"]

APP_ID = "servonet-servo"
_JOINTS = range(1, 7)


class Recorders:
    """Several ``run_episode`` recorders as one (``add`` to each, ``close`` each)."""

    def __init__(self, *recorders: Any):
        self.recorders = [r for r in recorders if r is not None]

    def add(self, frame: Any, rig: Any, record: dict) -> None:
        """Passes the tick to every recorder."""
        for r in self.recorders:
            r.add(frame, rig, record)

    def close(self) -> None:
        """Closes every recorder that has ``close``."""
        for r in self.recorders:
            close = getattr(r, "close", None)
            if close is not None:
                close()


class ServoProgress:
    """Prints one line every ``every_s`` of wall time: step, rig time, z, branch, speed ratio, safety.

    Args:
        every_s: wall-time period of the lines, s.
        print_fn: where lines go (default ``print`` with flush).
    """

    def __init__(self, every_s: float, print_fn: Any = None):
        self.every_s = float(every_s)
        self._print = print_fn or (lambda text: print(text, flush=True))
        self._last = -np.inf

    def add(self, frame: Any, rig: Any, record: dict) -> None:
        """Prints a line when ``every_s`` has passed since the last."""
        now = time.monotonic()
        if now - self._last < self.every_s:
            return
        self._last = now
        self._print(
            f"servo step {record['step']}  t {record['t_s']:.2f} s  z {record.get('tcp_z_mm', np.nan):.1f} mm  "
            f"{record.get('branch')}/{record.get('network') or '-'}  max |qdot|/limit "
            f"{record.get('speed_ratio_cmd', np.nan):.2f}  safety {record.get('safety', 'OK')}"
        )


class RerunView:
    """Logs each tick of an episode to a Rerun recording stream (see the module docstring for the entities).

    Args:
        stream: an ``rerun.RecordingStream`` with its sink set (viewer or file).
        speed_limits_deg_s: (6,) joint speed limits, deg/s (the ratios' denominators, also logged once as text).
        jpeg_quality: endoscope frames are stored JPEG-compressed at this quality.
    """

    def __init__(self, stream: Any, speed_limits_deg_s: np.ndarray, jpeg_quality: int = 80):
        import rerun as rr

        self.rr = rr
        self.stream = stream
        self.jpeg_quality = int(jpeg_quality)
        self._path: list[list[float]] = []
        self._branch: str | None = None
        self._safety: str | None = None
        self.limits_deg_s = np.asarray(speed_limits_deg_s, dtype=float)
        limits = ", ".join(f"J{j} {v:g}" for j, v in zip(_JOINTS, speed_limits_deg_s, strict=True))
        stream.log("joints/limits_deg_s", rr.TextDocument(f"joint speed limits (deg/s): {limits}"), static=True)

    def add(self, frame: Any, rig: Any, record: dict) -> None:
        """Logs one tick."""
        rr, log = self.rr, self.stream.log
        self.stream.set_time("step", sequence=int(record["step"]))
        self.stream.set_time("sim_time", duration=float(record["t_s"]))
        if frame is not None:
            image = draw_overlay(frame.image, record)
            log("endoscope/image", rr.Image(image).compress(jpeg_quality=self.jpeg_quality))
            vel = image_velocity(record)
            if vel is not None:
                h, w = image.shape[:2]
                vec = vel[0] * 0.35 * min(h, w)
                log("endoscope/v_pred", rr.Arrows2D(origins=[[w / 2, h / 2]], vectors=[vec.tolist()]))
        tcp = [record.get(f"tcp_{a}_mm", np.nan) for a in ("x", "y", "z")]
        if np.all(np.isfinite(tcp)):
            self._path.append([float(v) for v in tcp])
            log("world/tcp", rr.Points3D([self._path[-1]], radii=1.5))
            log("world/tcp_path", rr.LineStrips3D([self._path]))
            log("status/z_mm", rr.Scalars(self._path[-1][2]))
        world = getattr(rig, "world", None)
        target = None if world is None else world.die_xy_mm()
        if target is not None:
            log("world/die", rr.Points3D([[float(target[0]), float(target[1]), 0.0]], radii=4.0))
        branch = f"{record.get('branch')}/{record.get('network') or '-'}"
        if branch != self._branch:
            self._branch = branch
            log("status/branch", rr.TextLog(branch, level=rr.TextLogLevel.INFO))
        for j in _JOINTS:
            log(f"joints/speed_ratio/J{j}", rr.Scalars(abs(float(record[f"qdot_cmd{j}"])) / self.limits_deg_s[j - 1]))
        log("joints/speed_ratio/limit", rr.Scalars(1.0))
        safety = str(record.get("safety", "OK"))
        log("safety/bits", rr.Scalars(float(record.get("safety_status", 0))))
        if safety != self._safety:
            self._safety = safety
            level = rr.TextLogLevel.INFO if safety == "OK" else rr.TextLogLevel.WARN
            log("safety/status", rr.TextLog(safety, level=level))

    def close(self) -> None:
        """Flushes the stream (the file is complete after this)."""
        self.stream.flush()
        self.stream.disconnect()


def open_view(viewer: str | None, out: Path, speed_limits_deg_s: np.ndarray) -> tuple[RerunView | None, Path | None]:
    """The Rerun view of ``viewer`` (``null`` | ``rerun`` | ``rrd`` | ``<path>.rrd``).

    Returns:
        ``(view or None, the .rrd file or None)``.

    Raises:
        ConfigError: another value, or rerun-sdk is not installed.
    """
    if not viewer:
        return None, None
    if viewer != "rerun" and viewer != "rrd" and not str(viewer).endswith(".rrd"):
        raise ConfigError(f"viewer={viewer!r}: use rerun (live viewer), rrd (<out>/servo.rrd) or a path ending in .rrd")
    try:
        import rerun as rr
    except ImportError:
        raise ConfigError(f"viewer={viewer}: rerun-sdk is not installed; pip install 'servonet[viewer]'") from None
    stream = rr.RecordingStream(APP_ID)
    path = None
    if viewer == "rerun":
        stream.spawn()
    else:
        path = out / "servo.rrd" if viewer == "rrd" else Path(viewer)
        path.parent.mkdir(parents=True, exist_ok=True)
        stream.save(str(path))
    return RerunView(stream, speed_limits_deg_s), path
