"""Datasets: grid-scan collection, the folder format, validation, cache and DataModule.

Public API::

    from servonet.data import VelocityDataModule, check_dataset, load_dataset
    dm = VelocityDataModule(paths=["runs/data/coarse"])   # or VelocityDataModule(cfg.data)
    dm.setup("fit"); images, labels = next(iter(dm.train_dataloader()))
"""

from servonet.data.check import LabelTable, Problem, check_dataset, load_dataset
from servonet.data.config import AugmentConfig, CollectConfig, DataConfig, GridConfig
from servonet.data.format import HEADER, LABEL_COLUMNS, content_hash, frame_name, read_meta
from servonet.data.image import decode_png, encode_png, preprocess_image

_LAZY = {"FrameDataset", "VelocityDataModule", "image_tensor", "split_indices"}  # import torch/lightning on first use

__all__ = [
    "AugmentConfig",
    "CollectConfig",
    "DataConfig",
    "GridConfig",
    "FrameDataset",
    "HEADER",
    "LABEL_COLUMNS",
    "LabelTable",
    "Problem",
    "VelocityDataModule",
    "check_dataset",
    "content_hash",
    "decode_png",
    "encode_png",
    "frame_name",
    "image_tensor",
    "load_dataset",
    "preprocess_image",
    "read_meta",
    "split_indices",
]


def __getattr__(name: str):
    if name in _LAZY:
        from servonet.data import datamodule

        return getattr(datamodule, name)
    raise AttributeError(f"module 'servonet.data' has no attribute {name!r}")
