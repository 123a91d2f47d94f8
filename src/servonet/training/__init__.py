"""Training of the velocity CNN: ``train(cfg)``, its config schema, MLflow bookkeeping and plots.

Names are imported on first use (PEP 562), so ``servonet.training.config`` (read by
every CLI through :func:`servonet.schemas.register_all`) does not pull in torch.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "OptimConfig": "servonet.training.config",
    "PlotConfig": "servonet.training.config",
    "TrainConfig": "servonet.training.config",
    "EpochHistory": "servonet.training.history",
    "ProgressLines": "servonet.training.progress",
    "build_logger": "servonet.training.mlflow_logging",
    "git_commit": "servonet.training.mlflow_logging",
    "plot_learning_curves": "servonet.training.plots",
    "plot_predictions": "servonet.training.plots",
    "load_best_weights": "servonet.training.fit",
    "predict_dataloader": "servonet.training.fit",
    "summary_metrics": "servonet.training.fit",
    "train": "servonet.training.fit",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
