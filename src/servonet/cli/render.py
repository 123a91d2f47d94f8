"""``servonet-render``: the endoscope (and/or scene) view of a TCP pose and a die.

servonet-render pose=[255,0,190,0,90,0] die=[255,0,0] out=view.png
servonet-render die=null view=both out=runs/look.png   # also writes runs/look_scene.png
"""

from __future__ import annotations

import logging
from pathlib import Path

import imageio.v3 as iio
import numpy as np
from omegaconf import DictConfig

from servonet.cli.app import hydra_app
from servonet.config_utils import as_schema
from servonet.errors import ConfigError, JointLimitError, UnreachableError
from servonet.kinematics import inverse_kinematics

__all__ = ["main", "render"]

log = logging.getLogger(__name__)
_VIEWS = ("endoscope", "scene", "both")


def render(cfg: DictConfig) -> list[Path]:
    """Renders the requested views and writes PNGs; returns the written paths.

    Raises:
        ConfigError: bad ``pose`` / ``die`` / ``view``, or a pose the arm cannot reach.
    """
    from servonet.sim import SimWorld, WorldConfig

    if cfg.view not in _VIEWS:
        raise ConfigError(f"view={cfg.view!r} must be one of {_VIEWS}")
    pose = np.asarray(cfg.pose, dtype=float)
    if pose.shape != (6,):
        raise ConfigError(f"pose must be [x, y, z, alpha, beta, gamma] (mm, deg), got {list(cfg.pose)}")
    try:
        q = inverse_kinematics(pose, np.asarray(cfg.joints_seed_deg, dtype=float))
    except (UnreachableError, JointLimitError) as exc:
        raise ConfigError(f"pose={pose.tolist()} cannot be rendered: {exc}") from exc
    world = SimWorld(as_schema(cfg.world, WorldConfig))
    try:
        world.set_joints(q)
        if cfg.die is not None:
            if len(cfg.die) != 3:
                raise ConfigError(f"die must be [x_mm, y_mm, yaw_deg] or null, got {list(cfg.die)}")
            world.place_die(*[float(v) for v in cfg.die])
        out = Path(cfg.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        written = []
        if cfg.view in ("endoscope", "both"):
            iio.imwrite(out, world.render_endoscope())
            written.append(out)
        if cfg.view in ("scene", "both"):
            scene_out = out
            if cfg.view == "both":
                scene_out = out.with_name(f"{out.stem}_scene{out.suffix}")
            iio.imwrite(scene_out, world.render_scene())
            written.append(scene_out)
    finally:
        world.close()
    for path in written:
        log.info("wrote %s", path)
    return written


@hydra_app("render")
def main(cfg: DictConfig) -> None:
    """Entry point of ``servonet-render``."""
    render(cfg)


if __name__ == "__main__":
    main()
