"""The training data: :class:`VelocityDataModule` over one or more dataset folders.

Batches are ``(images, labels)``: images float32 (B, 3, H, W) RGB in [0, 1]
at ``image_hw``, labels float32 (B, 6): the head's targets (:mod:`servonet.heads`):
normalized twists (``direction``) or the offset to the arrival pose over the head's
scales (``offset``, :mod:`servonet.data.offset`). Every folder is
validated as ``servonet-data check`` does (PNG headers and tails; decoding and
CRCs are checked while the cache is built) and the DataModule fails fast with
a DatasetError. Frames come from the memory-mapped caches of
:mod:`servonet.data.cache`, so no PNG is decoded once a cache exists.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import lightning.pytorch as pl
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader, Dataset

from servonet.data.augment import augment_sample, check_turnable
from servonet.data.cache import open_cache
from servonet.data.check import LabelTable, load_dataset
from servonet.data.config import AugmentConfig, DataConfig
from servonet.data.format import content_hash
from servonet.data.frame_view import FrameViews, frame_views
from servonet.data.image import check_aspect
from servonet.data.offset import offset_labels
from servonet.errors import ConfigError, DatasetError
from servonet.heads import DIRECTION, HeadSpec

__all__ = ["FrameDataset", "VelocityDataModule", "image_tensor", "split_indices"]

SPLITS = ("cell", "frame")


def image_tensor(rgb: np.ndarray) -> torch.Tensor:
    """(H, W, 3) uint8 RGB -> (3, H, W) float32 in [0, 1].

    Done in numpy (one pass, no torch intra-op threads: on a busy CPU those
    make a per-item conversion ~20x slower).
    """
    out = np.empty((3, *rgb.shape[:2]), np.float32)
    np.multiply(rgb.transpose(2, 0, 1), np.float32(1.0 / 255.0), out=out)
    return torch.from_numpy(out)


def split_indices(groups: np.ndarray, mode: str, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Train/val indices (sorted) of N samples.

    Args:
        groups: (N,) trajectory key of every sample (unique across folders).
        mode: ``cell`` holds whole trajectories out (``round(val_fraction * n_traj)``
            of them, at least one when there are two or more); ``frame`` is the
            thesis's seeded shuffle then split (``round(val_fraction * N)`` frames).
        val_fraction: share for validation, in [0, 1).
        seed: permutation seed.
    """
    if mode not in SPLITS:
        raise ConfigError(f"data.split={mode!r}; use one of {list(SPLITS)}")
    if not 0.0 <= val_fraction < 1.0:
        raise ConfigError(f"data.val_fraction={val_fraction}; must be in [0, 1)")
    rng = np.random.default_rng(seed)
    n = len(groups)
    if mode == "frame":
        perm = rng.permutation(n)
        n_val = round(val_fraction * n)
        return np.sort(perm[n_val:]), np.sort(perm[:n_val])
    keys = np.unique(groups)
    n_val = round(val_fraction * len(keys))
    if val_fraction > 0 and len(keys) >= 2:
        n_val = min(max(n_val, 1), len(keys) - 1)
    val_keys = rng.permutation(keys)[:n_val]
    is_val = np.isin(groups, val_keys)
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


class FrameDataset(Dataset):
    """Samples ``(image (3,H,W) float32 [0,1], label (6,) float32)`` from caches.

    Args:
        cache_paths: one ``(N_k, H, W, 3)`` uint8 ``.npy`` per folder.
        labels: (N, 6) float32, all folders concatenated.
        indices: global sample indices this dataset serves.
        augment: augmentation ranges, or None for none.
        views: every row's camera and die (all folders concatenated), needed when
            ``augment.distractors.enabled`` (:mod:`servonet.data.distractors`).
    """

    def __init__(
        self,
        cache_paths: list[Path],
        labels: np.ndarray,
        indices: np.ndarray,
        augment: AugmentConfig | None = None,
        views: FrameViews | None = None,
    ):
        self.cache_paths = [Path(p) for p in cache_paths]
        self.labels = labels
        self.indices = np.asarray(indices, dtype=np.int64)
        self.augment = augment
        if augment is not None and augment.distractors.enabled and views is None:
            raise ValueError("augment.distractors is enabled but no frame views were given")
        self.views = views
        self._arrays: list[np.ndarray] | None = None
        sizes = [int(np.load(p, mmap_mode="r").shape[0]) for p in self.cache_paths]
        self._starts = np.concatenate([[0], np.cumsum(sizes)])

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_arrays"] = None  # each worker maps the files itself
        return state

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        if self._arrays is None:
            self._arrays = [np.load(p, mmap_mode="r") for p in self.cache_paths]
        g = int(self.indices[k])
        f = int(np.searchsorted(self._starts, g, side="right") - 1)
        image = image_tensor(self._arrays[f][g - self._starts[f]])
        label = self.labels[g]
        if self.augment is not None:
            image, label = augment_sample(image, label, self.augment, views=self.views, row=g)
        return image, torch.from_numpy(np.array(label, dtype=np.float32, copy=True))


class VelocityDataModule(pl.LightningDataModule):
    """Dataset folders -> train/val DataLoaders of ``(images, labels)``.

    Args:
        cfg: a :class:`DataConfig`, the ``data`` node of a composed config, or a
            mapping of its keys; merged onto the schema, so unknown keys fail.
        head: which labels the batches carry (default: the direction head's).
        **overrides: individual keys (e.g. ``paths=[...]``) applied on top.

    Attributes (after :meth:`setup`, or lazily for the first three):
        meta: merged meta dicts (``kind``, ``dataset_hash``, ``image_hw``,
            ``source_image_hw``, ``n_frames``, ``n_trajectories``, ``split``,
            ``head``, ``arrival_z_mm`` (offset head: the one z_a of every folder), ``yaw``
            (every folder collected with rotation, ``grid.yaw_range_deg`` > 0),
            ``datasets``: each folder's meta.json plus ``path``).
        dataset_hash: content hash over all folders (one folder: its own hash).
        train_indices, val_indices: sorted global sample indices.
    """

    def __init__(
        self, cfg: DataConfig | Mapping | DictConfig | None = None, *, head: HeadSpec | None = None, **overrides: Any
    ):
        super().__init__()
        self.head = head or HeadSpec()
        if isinstance(cfg, DictConfig):  # resolve ${paths.cache_dir} against the whole config, where it sits
            cfg = cast(dict[str, Any], OmegaConf.to_container(cfg, resolve=True))
        merged = OmegaConf.merge(OmegaConf.structured(DataConfig), cfg or {}, overrides)
        self.cfg = cast(DataConfig, OmegaConf.to_object(merged))
        if not self.cfg.paths:
            raise ConfigError("data.paths is empty; give one or more dataset folders (data.paths=[DIR,...])")
        if self.cfg.batch_size < 1:
            raise ConfigError(f"data.batch_size={self.cfg.batch_size}; must be >= 1")
        self.image_hw = (int(self.cfg.image_hw[0]), int(self.cfg.image_hw[1]))
        self._loaded = False
        self._cache_paths: list[Path] | None = None
        self.train_set: FrameDataset | None = None
        self.val_set: FrameDataset | None = None

    # -- loading (cheap: CSV, meta, PNG headers) -------------------------------------------
    def _load(self) -> None:
        if self._loaded:
            return
        metas, tables, hashes = [], [], []
        for p in self.cfg.paths:
            folder = Path(p)
            meta, table = load_dataset(folder)
            h = content_hash(folder)
            check_aspect(tuple(meta["image_hw"]), self.image_hw)
            metas.append({**meta, "path": str(folder)})
            tables.append(table)
            hashes.append(h)
        self._folders = [Path(p) for p in self.cfg.paths]
        self._tables: list[LabelTable] = tables
        self._metas = metas
        self._hashes = hashes
        self.labels = self._targets(metas, tables).astype(np.float32)
        groups = np.concatenate([t.ints["trajectory"] + (k << 32) for k, t in enumerate(tables)])
        self.groups = groups
        self.train_indices, self.val_indices = split_indices(
            groups, self.cfg.split, self.cfg.val_fraction, self.cfg.seed
        )
        if len(self.train_indices) == 0:
            raise DatasetError(f"no training samples in {self.cfg.paths} with split={self.cfg.split}")
        self.dataset_hash = (
            hashes[0] if len(hashes) == 1 else hashlib.sha256("+".join(hashes).encode()).hexdigest()[:16]
        )
        kinds = sorted({m.get("kind", "unknown") for m in metas})
        self.meta = {
            "kind": kinds[0] if len(kinds) == 1 else "mixed",
            "dataset_hash": self.dataset_hash,
            "image_hw": list(self.image_hw),
            "source_image_hw": [list(m["image_hw"]) for m in metas],
            "n_frames": len(self.labels),
            "n_trajectories": len(np.unique(groups)),
            "split": {
                "mode": self.cfg.split,
                "val_fraction": self.cfg.val_fraction,
                "seed": self.cfg.seed,
                "n_train": len(self.train_indices),
                "n_val": len(self.val_indices),
            },
            "head": self.head.kind,
            "yaw": self._yaw(metas),
            "datasets": metas,
        }
        if self.head.kind != DIRECTION:
            self.meta["arrival_z_mm"] = self._arrival_z_mm(metas)
        self._loaded = True

    def _targets(self, metas: list[dict], tables: list[LabelTable]) -> np.ndarray:
        """(N, 6) network targets of every folder's rows, for this head."""
        if self.head.kind == DIRECTION:
            return np.concatenate([t.labels for t in tables])
        return np.concatenate(
            [self.head.to_target(offset_labels(m, t, Path(m["path"]))) for m, t in zip(metas, tables, strict=True)]
        )

    def _yaw(self, metas: list[dict]) -> bool:
        """Whether every folder was collected with rotation (a mix is refused: its angular labels disagree)."""
        turned = {float((m.get("grid") or {}).get("yaw_range_deg", 0.0)) > 0 for m in metas}
        if len(turned) != 1:
            with_yaw = [m["path"] for m in metas if float((m.get("grid") or {}).get("yaw_range_deg", 0.0)) > 0]
            raise DatasetError(
                f"data.paths={self.cfg.paths}: only {with_yaw} were collected with rotation (grid.yaw_range_deg > 0); "
                "the others' angular labels are 0 at any die yaw: train on folders collected alike"
            )
        yaw = turned.pop()
        check_turnable(self.cfg.augment, yaw, self.cfg.paths)
        return yaw

    def _arrival_z_mm(self, metas: list[dict]) -> float:
        """The arrival height every folder's offsets point to (one for all: the policy servoes to it)."""
        heights = {float(m["grid"]["z_arrival_mm"]) for m in metas}
        if len(heights) != 1:
            raise DatasetError(
                f"data.paths={self.cfg.paths}: arrival heights {sorted(heights)} mm differ; an offset head "
                "servoes to one z_a: train it on folders collected with the same grid.z_arrival_mm"
            )
        return heights.pop()

    def __getattr__(self, name: str) -> Any:
        if name in ("meta", "dataset_hash", "train_indices", "val_indices", "labels", "groups"):
            self._load()
            return self.__dict__[name]
        raise AttributeError(name)

    # -- Lightning hooks ---------------------------------------------------------------------
    def setup(self, stage: str | None = None) -> None:
        """Validates the folders, builds/opens the caches and the split datasets (idempotent)."""
        self._load()
        if self._cache_paths is None:
            self._cache_paths = [
                open_cache(f, t, h, self.image_hw, Path(self.cfg.cache_dir), self.cfg.cache_workers)
                for f, t, h in zip(self._folders, self._tables, self._hashes, strict=True)
            ]
        augment = self.cfg.augment if self.cfg.augment.enabled else None
        views = None
        if augment is not None and augment.distractors.enabled:
            views = FrameViews.concatenate(
                [frame_views(m, t, f) for m, t, f in zip(self._metas, self._tables, self._folders, strict=True)]
            )
        self.train_set = FrameDataset(self._cache_paths, self.labels, self.train_indices, augment, views)
        self.val_set = FrameDataset(self._cache_paths, self.labels, self.val_indices, None)

    def _loader(self, dataset: FrameDataset, shuffle: bool) -> DataLoader:
        return DataLoader(
            dataset,
            batch_size=self.cfg.batch_size,
            shuffle=shuffle,
            num_workers=self.cfg.num_workers,
            persistent_workers=self.cfg.num_workers > 0,
            generator=torch.Generator().manual_seed(self.cfg.seed) if shuffle else None,
        )

    def train_dataloader(self) -> DataLoader:
        """Shuffled (seeded) batches of the train split, augmented if enabled."""
        if self.train_set is None:
            self.setup("fit")
        assert self.train_set is not None  # setup("fit") builds both splits
        return self._loader(self.train_set, shuffle=True)

    def val_dataloader(self) -> DataLoader | list:
        """Batches of the val split in order (empty list when val_fraction is 0)."""
        if self.val_set is None:
            self.setup("fit")
        assert self.val_set is not None  # setup("fit") builds both splits
        return self._loader(self.val_set, shuffle=False) if len(self.val_set) else []
