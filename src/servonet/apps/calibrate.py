"""``servonet-calibrate``: the mount calibration on a rig, written for ``control.mount_correction``.

Run it after every (re)mount of the endoscope, with the policy the approach ends with:
the poses are checked against the workspace, the policy's reference view is read, the
die is placed under the TCP at z_a (sim: placed; real arm: the operator is asked) and
:func:`servonet.evaluation.mount_calibration.calibrate_mount` measures the correction.
"""

from __future__ import annotations

from pathlib import Path
from typing import cast

import numpy as np
from omegaconf import DictConfig, OmegaConf

from servonet.apps.config import CalibrateConfig
from servonet.control.targets import episode_floor_of
from servonet.errors import ConfigError
from servonet.vision.mount import MountCorrection

__all__ = ["calibrate"]


def calibrate(cfg: DictConfig) -> MountCorrection:
    """Calibrates on the rig of ``cfg`` (``conf/calibrate.yaml``) and writes ``cfg.out``.

    Raises:
        PolicyError: the policy has no reference view, or the die is not seen (the arm stops there).
        ReachabilityError: a calibration pose is outside the workspace (before the arm moves).
        ConfigError: the camera's frame size differs from the reference's (before the arm moves).
    """
    from servonet.deploy.policy import Policy
    from servonet.evaluation.mount_calibration import calibrate_mount, calibration_targets
    from servonet.rig import open_rig
    from servonet.workspace import check_targets

    app = cast(CalibrateConfig, OmegaConf.to_object(cfg))
    control, workspace = app.control, app.workspace
    reference = Policy.load(app.policy, cache_dir=Path(cfg.paths.cache_dir) / "models").reference_view()
    goal = np.array([*app.die_xy_mm, control.arrival_z_mm, *app.orientation_deg], dtype=float)
    check_targets(calibration_targets(goal, reference.heights_mm, episode_floor_of(control, workspace)), workspace)
    with open_rig(cfg) as rig:
        size_hw = tuple(int(v) for v in rig.camera.size_hw)
        if size_hw != tuple(reference.image_hw):
            raise ConfigError(
                f"policy={app.policy}: its reference view is of {reference.image_hw[1]}x{reference.image_hw[0]} "
                f"frames, the camera gives {size_hw[1]}x{size_hw[0]}; use the camera the policy was trained with"
            )
        correction = calibrate_mount(rig, reference, goal, control.dt_s, app.move_timeout_s)
    correction.save(app.out)
    du, dv = correction.shift_px(control.arrival_z_mm)
    print(
        f"mount correction: shift = a + b / (z + {correction.depth_offset_mm:.1f} mm), "
        f"a = ({correction.a_px[0]:.2f}, {correction.a_px[1]:.2f}) px, "
        f"b = ({correction.b_px_mm[0]:.1f}, {correction.b_px_mm[1]:.1f}) px mm; at z_a: ({du:.2f}, {dv:.2f}) px, "
        f"fit residual {correction.residual_px:.2f} px; written to {app.out}"
    )
    print(f"  servo with control.mount_correction={app.out}")
    return correction
