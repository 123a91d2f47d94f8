"""Where each recorded frame's camera was, and where the die lies in it (pinhole model).

Used by the distractor augmentation (:mod:`servonet.data.distractors`) to keep what it
draws off the die. Everything comes from what a dataset folder already stores:

* the endoscope pose in the base frame, per row: the measured TCP pose (labels.csv
  ``tcp_*``, mm and Mecademic mobile XYZ Euler deg) composed with the mount in meta.json
  (``config.world.endoscope``: ``offset_tool_mm`` in the tool frame, ``tilt_deg`` about
  tool y); the camera looks along +x_tool with image right = +y_tool (as
  :func:`servonet.sim.parts.endoscope_orientation` builds it);
* the pinhole intrinsics at the recorded size (meta.json ``camera.intrinsics``, px, OpenCV
  convention: pixel centres at integers);
* the die's centre on the table (meta.json ``trajectories[k].die_x_mm / die_y_mm``, the
  table at z = 0) and its edge (``config.world.die.size_mm``).

A per-trajectory mount error of the varied world (``world_variation[k].mount``) is not
modelled: the keep-out margin around the die has to cover it where it is on.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from servonet.data.check import LabelTable
from servonet.data.format import META_FILE, POSE_COLUMNS
from servonet.errors import DatasetError
from servonet.kinematics import euler_xyz_to_matrix

__all__ = ["FrameViews", "camera_axes_in_tool", "frame_views", "project_points"]


def camera_axes_in_tool(tilt_deg: float) -> np.ndarray:
    """(3, 3) camera axes (columns: x right, y up, z back, MuJoCo's) in the tool frame.

    The optical axis (-z_cam) is +x_tool, image right +y_tool, turned by ``tilt_deg`` about tool y.
    """
    base = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
    return np.asarray(euler_xyz_to_matrix([0.0, -float(tilt_deg), 0.0]) @ base)


@dataclass
class FrameViews:
    """The camera and the die of every row of one or more dataset folders.

    Attributes:
        cam_rot: (N, 3, 3) camera axes in the base frame (columns x right, y up, z back).
        cam_pos_mm: (N, 3) camera centre in the base frame, mm.
        die_mm: (N, 3) die centre in the base frame, mm (z = half its edge: it rests on the table).
        die_size_mm: (N,) the die's nominal edge, mm.
        blank: (N,) True where the die is absent (blank trajectory).
        intrinsics: (N, 4) ``fx, fy, cx, cy`` at the recorded size, px.
        size_hw: (N, 2) recorded frame size ``H, W``, px.
    """

    cam_rot: np.ndarray
    cam_pos_mm: np.ndarray
    die_mm: np.ndarray
    die_size_mm: np.ndarray
    blank: np.ndarray
    intrinsics: np.ndarray
    size_hw: np.ndarray

    def __len__(self) -> int:
        return len(self.cam_pos_mm)

    @classmethod
    def concatenate(cls, views: list[FrameViews]) -> FrameViews:
        """The rows of several folders, in order (as the DataModule concatenates their labels)."""
        return cls(*(np.concatenate([getattr(v, f.name) for v in views]) for f in fields(cls)))

    def scaled_intrinsics(self, k: int, image_hw: tuple[int, int]) -> tuple[float, float, float, float]:
        """Row ``k``'s ``(fx, fy, cx, cy)`` at ``image_hw`` (a plain resize of the recorded frame), px."""
        fx, fy, cx, cy = (float(v) for v in self.intrinsics[k])
        sy, sx = image_hw[0] / float(self.size_hw[k, 0]), image_hw[1] / float(self.size_hw[k, 1])
        return fx * sx, fy * sy, (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5


def _world(meta: Mapping[str, Any], key: str, where: Path) -> Mapping[str, Any]:
    node = ((meta.get("config") or {}).get("world") or {}).get(key)
    if not isinstance(node, Mapping):
        raise DatasetError(f"{where}: no config.world.{key} recorded; the frames' camera/die geometry is unknown")
    return node


def frame_views(meta: Mapping[str, Any], table: LabelTable, folder: Path) -> FrameViews:
    """The per-row camera poses and die positions of one folder.

    Args:
        meta: the folder's meta.json.
        table: its parsed labels.csv.
        folder: the folder (for messages).

    Raises:
        DatasetError: meta.json lacks the intrinsics, the mount, the die or a row's trajectory.
    """
    where = Path(folder) / META_FILE
    intr = (meta.get("camera") or {}).get("intrinsics")
    if not isinstance(intr, Mapping) or not {"fx", "fy", "cx", "cy", "width", "height"} <= set(intr):
        raise DatasetError(f"{where}: no camera.intrinsics recorded; the frames' pinhole model is unknown")
    endo, die = _world(meta, "endoscope", where), _world(meta, "die", where)
    trajs = {int(t["trajectory"]): t for t in meta.get("trajectories") or [] if "trajectory" in t}
    index = table.ints["trajectory"]
    unknown = [int(k) for k in np.unique(index) if int(k) not in trajs]
    if unknown:
        raise DatasetError(f"{where}: trajectories {unknown[:5]} of labels.csv are not in its plan")
    size = float(die["size_mm"])
    pose = np.column_stack([table.floats[c] for c in POSE_COLUMNS])
    r_tool = np.stack([euler_xyz_to_matrix(e) for e in pose[:, 3:]]) if len(pose) else np.zeros((0, 3, 3))
    offset = np.asarray(endo.get("offset_tool_mm", [0.0, 0.0, 0.0]), float)
    cam_rot = r_tool @ camera_axes_in_tool(float(endo.get("tilt_deg", 0.0)))
    cam_pos = pose[:, :3] + r_tool @ offset
    die_xy = np.array([[float(trajs[int(k)]["die_x_mm"]), float(trajs[int(k)]["die_y_mm"])] for k in index])
    die_mm = np.column_stack([die_xy.reshape(-1, 2), np.full(len(index), size / 2.0)])
    blank = np.array([bool(trajs[int(k)].get("blank", False)) for k in index], bool)
    n = len(index)
    return FrameViews(
        cam_rot=cam_rot,
        cam_pos_mm=cam_pos,
        die_mm=die_mm,
        die_size_mm=np.full(n, size),
        blank=blank,
        intrinsics=np.tile([float(intr[c]) for c in ("fx", "fy", "cx", "cy")], (n, 1)),
        size_hw=np.tile([int(intr["height"]), int(intr["width"])], (n, 1)),
    )


def project_points(
    points_mm: np.ndarray, cam_rot: np.ndarray, cam_pos_mm: np.ndarray, intrinsics: tuple[float, float, float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection of base-frame points.

    Args:
        points_mm: (..., 3) points, base frame, mm.
        cam_rot: (3, 3) camera axes in the base frame (x right, y up, z back).
        cam_pos_mm: (3,) camera centre, mm.
        intrinsics: ``(fx, fy, cx, cy)``, px.

    Returns:
        ``(uv, depth)``: (..., 2) pixel coordinates (u right, v down), px, and (...,) depth
        along the optical axis, mm (not positive: behind the camera).
    """
    fx, fy, cx, cy = intrinsics
    local = (np.asarray(points_mm, float) - cam_pos_mm) @ cam_rot  # (..., 3) in camera axes
    depth = -local[..., 2]
    safe = np.where(depth > 1e-9, depth, np.nan)
    uv = np.stack([cx + fx * local[..., 0] / safe, cy - fy * local[..., 1] / safe], axis=-1)
    return uv, depth
