"""``servonet-train``: fits the velocity CNN (Hydra app over ``conf/train.yaml``).

Examples::

    servonet-train data.paths=[runs/data/coarse] model=coarse
    servonet-train -m data.paths=[DIR] model=small model.dense_units=16,32
    servonet-train -m data.paths=[DIR] hparams_search=capacity
"""

import logging

from omegaconf import DictConfig

from servonet.cli.app import hydra_app


def _log_lightning_through_hydra() -> None:
    """Drops the console handler the ``lightning`` package adds to its own logger at import.

    Its records also propagate to the root logger that Hydra configured (console
    and the job's log file), so with both every Lightning line printed twice.
    """
    lightning_logger = logging.getLogger("lightning")
    if logging.getLogger().handlers:
        for handler in list(lightning_logger.handlers):
            if type(handler) is logging.StreamHandler:
                lightning_logger.removeHandler(handler)


@hydra_app("train")
def main(cfg: DictConfig) -> float:
    """Trains one configuration; returns the best val_loss (what sweepers minimise)."""
    from servonet.training import train

    _log_lightning_through_hydra()
    return train(cfg)


if __name__ == "__main__":
    main()
