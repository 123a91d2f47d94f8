"""``servonet-collect``: grid-scan dataset collection (Hydra app over ``conf/collect.yaml``).

    servonet-collect grid=coarse out=runs/data/coarse
    servonet-collect grid=coarse grid.rows=2 grid.cols=2 grid.speed_mm_s=60 out=DIR

Rerunning the same command resumes an interrupted collection.
"""

from __future__ import annotations

import logging
import sys

import hydra
from omegaconf import DictConfig

from servonet.conf import CONFIG_PATH
from servonet.errors import ServonetError
from servonet.schemas import register_all

__all__ = ["main"]

log = logging.getLogger("servonet-collect")


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="collect")
def _app(cfg: DictConfig) -> None:
    from servonet.data.collect import collect

    try:
        out = collect(cfg)
    except ServonetError as exc:
        log.error("%s", exc)
        sys.exit(1)
    except KeyboardInterrupt:
        log.error("interrupted: %s keeps every finished trajectory; rerun the same command to resume", cfg.out)
        sys.exit(130)
    print(f"dataset: {out}")


def main() -> None:
    """Console entry point."""
    register_all()
    _app()


if __name__ == "__main__":
    main()
