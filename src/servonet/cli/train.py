"""``servonet-train``: fits the velocity CNN (Hydra app over ``conf/train.yaml``).

Examples::

    servonet-train data.paths=[runs/datasets/coarse] model=coarse
    servonet-train -m data.paths=[DIR] model=small model.dense_units=16,32
    servonet-train -m data.paths=[DIR] hparams_search=capacity
"""

from pathlib import Path

import hydra
from omegaconf import DictConfig

from servonet.schemas import register_all

CONF_DIR = str(Path(__file__).resolve().parents[3] / "conf")

register_all()


@hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="train")
def main(cfg: DictConfig) -> float:
    """Trains one configuration; returns the best val_loss (what sweepers minimise)."""
    from servonet.training import train

    return train(cfg)


if __name__ == "__main__":
    main()
