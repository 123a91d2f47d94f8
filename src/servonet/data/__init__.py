"""Datasets: grid-scan collection, the folder format, validation, cache and DataModule.

Public API::

    from servonet.data import VelocityDataModule, check_dataset, load_dataset

    dm = VelocityDataModule(paths=["runs/data/coarse"])  # or VelocityDataModule(cfg.data)
    dm.setup("fit")
    images, labels = next(iter(dm.train_dataloader()))
"""

from servonet._lazy import lazy_exports
from servonet.data.check import LabelTable, Problem, check_dataset, load_dataset
from servonet.data.config import AugmentConfig, CollectConfig, DataConfig, GridConfig
from servonet.data.format import HEADER, LABEL_COLUMNS, content_hash, frame_name, read_meta
from servonet.data.image import decode_png, encode_png, preprocess_image

# These import torch/lightning, so they load on first use.
_lazy_names, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        name: "servonet.data.datamodule"
        for name in ("FrameDataset", "VelocityDataModule", "image_tensor", "split_indices")
    },
)

__all__ = sorted(
    [
        "AugmentConfig",
        "CollectConfig",
        "DataConfig",
        "GridConfig",
        "HEADER",
        "LABEL_COLUMNS",
        "LabelTable",
        "Problem",
        "check_dataset",
        "content_hash",
        "decode_png",
        "encode_png",
        "frame_name",
        "load_dataset",
        "preprocess_image",
        "read_meta",
        *_lazy_names,
    ]
)
