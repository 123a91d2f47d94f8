"""The MJCF vocabulary of the simulated cell: element names, units and attribute formatting.

MuJoCo works in metres. :func:`mm_to_m` / :func:`m_to_mm` are the one place
where lengths change unit; every other module calls them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "AMBIENT_LIGHT",
    "ARM_GEOM_GROUP",
    "CLUTTER_SLOTS",
    "DIE_BODY",
    "ENDOSCOPE_BODY",
    "ENDOSCOPE_CAMERA",
    "FLANGE_SITE",
    "HIDDEN_Z_MM",
    "LED_LIGHT",
    "PIP_MESH",
    "SCENE_CAMERA",
    "TABLE_GEOM",
    "TABLE_MATERIAL",
    "TCP_SITE",
    "floats",
    "m_to_mm",
    "mat_to_quat",
    "mm_to_m",
]

_M_PER_MM = 1e-3

DIE_BODY = "die"
TCP_SITE = "tcp"
FLANGE_SITE = "flange"
ENDOSCOPE_CAMERA = "endoscope"
ENDOSCOPE_BODY = "endoscope_body"
TABLE_GEOM = "table"
CLUTTER_SLOTS = 2  # distractor geoms in the model when the clutter factor is on
HIDDEN_Z_MM = -1000.0  # below the table top, out of every view (the absent die, unused clutter)
SCENE_CAMERA = "scene"
LED_LIGHT = "led"
AMBIENT_LIGHT = "ambient"
TABLE_MATERIAL = "table"
PIP_MESH = "pip"

# MJCF geom group of the arm's links and base. They sit behind the endoscope, never in
# its view, so the endoscope renders without this group (saves their vertex work);
# the scene camera shows it (MuJoCo's default visible groups are 0-2).
ARM_GEOM_GROUP = 1


def mm_to_m(value_mm):
    """Lengths mm -> m (the one conversion into MuJoCo units)."""
    return np.asarray(value_mm, dtype=float) * _M_PER_MM


def m_to_mm(value_m):
    """Lengths m -> mm (the one conversion out of MuJoCo units)."""
    return np.asarray(value_m, dtype=float) / _M_PER_MM


def floats(values: ArrayLike) -> str:
    """Numbers as an MJCF attribute value (space-separated, 9 significant digits)."""
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def mat_to_quat(rot: np.ndarray) -> np.ndarray:
    """(3, 3) rotation -> MuJoCo quaternion [w, x, y, z]."""
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).ravel())
    return quat
