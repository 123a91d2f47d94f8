"""``servonet-collect``: grid-scan dataset collection (Hydra app over ``conf/collect.yaml``).

    servonet-collect grid=coarse out=runs/data/coarse
    servonet-collect grid=coarse grid.rows=2 grid.cols=2 grid.speed_mm_s=60 out=DIR

Rerunning the same command resumes an interrupted collection.
"""

from __future__ import annotations

from omegaconf import DictConfig

from servonet.cli.app import hydra_app
from servonet.errors import InterruptedRunError

__all__ = ["main"]


@hydra_app("collect")
def main(cfg: DictConfig) -> None:
    """Collects (or resumes, or confirms) ``cfg.out``; prints where the dataset is."""
    from servonet.data.collect import collect

    try:
        out = collect(cfg)
    except KeyboardInterrupt:
        raise InterruptedRunError(
            f"{cfg.out} keeps every finished trajectory; rerun the same command to resume"
        ) from None
    print(f"dataset: {out}")


if __name__ == "__main__":
    main()
