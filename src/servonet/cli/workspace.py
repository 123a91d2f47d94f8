"""``servonet-workspace``: the reachable arrival region, a grid's cells and the evaluation region.

A Hydra app over ``conf/workspace.yaml``::

    servonet-workspace
    servonet-workspace grid=refine
    servonet-workspace grid.center_x_mm=230 "sampling.region.x_mm=[210,250]"

Prints the largest reachable rectangle and whether the grid and the region fit;
writes ``reachable_region.png`` and ``workspace.json`` into ``out``. Exits 0 when
both fit, 4 when either does not.
"""

from __future__ import annotations

import logging
import sys

import hydra
from omegaconf import DictConfig

from servonet.conf import CONFIG_PATH
from servonet.errors import ServonetError
from servonet.schemas import register_all

__all__ = ["EXIT_DOES_NOT_FIT", "main"]

EXIT_DOES_NOT_FIT = 4
log = logging.getLogger("servonet-workspace")


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="workspace")
def _app(cfg: DictConfig) -> None:
    from servonet.apps.workspace import workspace_report

    try:
        report = workspace_report(cfg)
    except ServonetError as exc:
        log.error("%s", exc)
        sys.exit(1)
    print("\n".join(report["lines"]))
    if report["grid"]["unreachable"] or not report["region"]["fits"]:
        sys.exit(EXIT_DOES_NOT_FIT)


def main() -> None:
    """Console entry point."""
    register_all()
    _app()


if __name__ == "__main__":
    main()
