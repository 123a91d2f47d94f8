"""What a person sees on the endoscope frame: the predicted velocity and the loop's state, drawn on it.

Used by the saved ``endoscope.mp4`` and by the Rerun live view
(:mod:`servonet.apps.live`), so both show the same picture. The camera looks along
+x of the tool with image right = +y_tool and image down = +z_tool (the endoscope
mount of :func:`servonet.sim.parts.endoscope_orientation`, tilt 0): the network's
predicted linear velocity (base frame, ``pred_v1..3`` of the step record) is rotated
into the tool frame with the measured TCP orientation and its in-image part drawn
as an arrow from the image centre; its part along the view axis is printed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from servonet.kinematics import euler_xyz_to_matrix

__all__ = ["image_velocity", "draw_overlay"]

_ARROW_FRACTION = 0.35  # arrow length of a unit in-image velocity, as a fraction of the shorter image side
_GREEN, _RED, _WHITE = (40, 220, 60), (235, 50, 40), (255, 255, 255)


def image_velocity(record: Mapping[str, Any]) -> tuple[np.ndarray, float] | None:
    """(image-plane direction ``(du, dv)`` of unit-normalized length <= 1, axial part) of the predicted velocity.

    Args:
        record: a step record (``pred_v1..3``, ``tcp_alpha_deg``, ``tcp_beta_deg``, ``tcp_gamma_deg``).

    Returns:
        ``((du, dv), axial)``: image right/down components and the component along the
        view axis of the unit linear prediction; None when there is no finite prediction or pose.
    """
    v = np.array([record.get(f"pred_v{k}", np.nan) for k in (1, 2, 3)], dtype=float)
    euler = np.array([record.get(f"tcp_{a}_deg", np.nan) for a in ("alpha", "beta", "gamma")], dtype=float)
    norm = float(np.linalg.norm(v))
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(euler)) and norm > 0.0):
        return None
    v_tool = euler_xyz_to_matrix(euler).T @ (v / norm)
    return np.array([v_tool[1], v_tool[2]]), float(v_tool[0])


def draw_overlay(image: np.ndarray, record: Mapping[str, Any]) -> np.ndarray:
    """A copy of ``image`` (H, W, 3 uint8 RGB) with the predicted-velocity arrow and the state text drawn on it.

    Text: branch/network and TCP height (mm), the largest commanded joint speed over its
    limit, and the safety status (red when anything but ``OK``).
    """
    import cv2

    out = np.ascontiguousarray(image, dtype=np.uint8).copy()
    h, w = out.shape[:2]
    scale = max(0.35, min(h, w) / 800.0)
    thick = max(1, round(min(h, w) / 240))
    centre = (w // 2, h // 2)
    vel = image_velocity(record)
    lines = [f"{record.get('branch', '?')}/{record.get('network') or '-'}  z {record.get('tcp_z_mm', np.nan):.1f} mm"]
    if vel is not None:
        (du, dv), axial = vel
        length = _ARROW_FRACTION * min(h, w)
        tip = (round(centre[0] + du * length), round(centre[1] + dv * length))
        cv2.arrowedLine(out, centre, tip, _GREEN, thick + 1, cv2.LINE_AA, tipLength=0.25)
        lines.append(f"v_pred in view {np.hypot(du, dv):.2f}, along view {axial:+.2f}")
    lines.append(f"max |qdot|/limit {record.get('speed_ratio_cmd', np.nan):.2f}")
    safety = str(record.get("safety", "OK"))
    for i, text in enumerate([*lines, f"safety {safety}"]):
        colour = _RED if i == len(lines) and safety != "OK" else _WHITE
        org = (8, int(18 * scale / 0.5) * (i + 1))
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), thick + 2, cv2.LINE_AA)
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, colour, thick, cv2.LINE_AA)
    return out
