"""Datasets: grid-scan collection, the folder format, validation, cache and DataModule.

Public API::

    from servonet.data import VelocityDataModule, check_dataset, load_dataset

    dm = VelocityDataModule(paths=["runs/data/coarse"])  # or VelocityDataModule(cfg.data)
    dm.setup("fit")
    images, labels = next(iter(dm.train_dataloader()))

Names are imported on first use, so ``servonet.data.config`` (read by every CLI's schema
registration) loads neither OpenCV nor torch.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    **{name: "servonet.data.check" for name in ("LabelTable", "Problem", "check_dataset", "load_dataset")},
    **{name: "servonet.data.config" for name in ("AugmentConfig", "CollectConfig", "DataConfig", "GridConfig")},
    "DistractorConfig": "servonet.data.distractor_config",
    **{name: "servonet.data.frame_view" for name in ("FrameViews", "frame_views", "project_points")},
    "paste_distractors": "servonet.data.distractors",
    **{name: "servonet.data.format" for name in ("HEADER", "LABEL_COLUMNS", "content_hash", "frame_name", "read_meta")},
    **{name: "servonet.data.image" for name in ("decode_png", "encode_png", "preprocess_image")},
    **{
        name: "servonet.data.datamodule"
        for name in ("FrameDataset", "VelocityDataModule", "image_tensor", "split_indices")
    },
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
