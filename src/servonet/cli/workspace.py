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

import sys

from omegaconf import DictConfig

from servonet.cli.app import hydra_app

__all__ = ["EXIT_DOES_NOT_FIT", "main"]

EXIT_DOES_NOT_FIT = 4


@hydra_app("workspace")
def main(cfg: DictConfig) -> None:
    """Prints the reachable region and the fit; exits :data:`EXIT_DOES_NOT_FIT` when the grid or region does not fit."""
    from servonet.apps.workspace import workspace_report

    report = workspace_report(cfg)
    print("\n".join(report["lines"]))
    if report["grid"]["unreachable"] or not report["region"]["fits"]:
        sys.exit(EXIT_DOES_NOT_FIT)


if __name__ == "__main__":
    main()
