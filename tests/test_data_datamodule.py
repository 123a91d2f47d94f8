"""VelocityDataModule over real sim datasets: batches, splits, cache, augmentation, failures."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from omegaconf.errors import ConfigKeyError

import servonet.data.image as image_ops
from servonet.data import VelocityDataModule, load_dataset
from servonet.data.format import FRAMES_DIR, LABELS_FILE
from servonet.errors import ConfigError, DatasetError

HW = [60, 80]  # small network input keeps the caches tiny


@pytest.fixture()
def counted_decodes(monkeypatch):
    calls = {"n": 0}
    real = image_ops.decode_png

    def counting(data, where):
        calls["n"] += 1
        return real(data, where)

    monkeypatch.setattr(image_ops, "decode_png", counting)
    return calls


def test_batches_match_pngs_and_labels(tiny_coarse_dataset, tmp_path):
    dm = VelocityDataModule(paths=[str(tiny_coarse_dataset)], cache_dir=str(tmp_path / "cache"))
    dm.setup("fit")
    images, labels = next(iter(dm.val_dataloader()))
    assert images.shape == (10, 3, 240, 320) and images.dtype == torch.float32
    assert labels.shape == (10, 6) and labels.dtype == torch.float32
    assert float(images.min()) >= 0.0 and float(images.max()) <= 1.0 and float(images.std()) > 0.01
    _, table = load_dataset(tiny_coarse_dataset)
    g = int(dm.val_indices[0])  # val loader is in order, unshuffled
    np.testing.assert_array_equal(labels[0].numpy(), table.labels[g])
    png = (tiny_coarse_dataset / FRAMES_DIR / table.names[g]).read_bytes()
    expected = image_ops.preprocess_image(image_ops.decode_png(png, "x"), (240, 320))
    np.testing.assert_allclose(images[0].permute(1, 2, 0).numpy(), expected / 255.0, atol=1e-6)
    assert dm.meta["kind"] == "coarse" and dm.meta["dataset_hash"] == dm.dataset_hash
    assert dm.meta["datasets"][0]["content_hash"] == dm.dataset_hash
    assert dm.meta["split"]["n_train"] + dm.meta["split"]["n_val"] == len(table)


def test_cell_split_holds_out_whole_trajectories(tiny_coarse_dataset, tiny_refine_dataset, tmp_path):
    dm = VelocityDataModule(
        paths=[str(tiny_coarse_dataset), str(tiny_refine_dataset)],
        image_hw=HW,
        cache_dir=str(tmp_path / "cache"),
        val_fraction=0.25,
        seed=1,
    )
    train, val = set(dm.train_indices.tolist()), set(dm.val_indices.tolist())
    assert train.isdisjoint(val) and len(train | val) == dm.meta["n_frames"]
    groups_train = set(dm.groups[dm.train_indices].tolist())
    groups_val = set(dm.groups[dm.val_indices].tolist())
    assert groups_train.isdisjoint(groups_val)
    assert dm.meta["n_trajectories"] == 8 and len(groups_val) == 2  # round(0.25 * 8)
    assert dm.meta["kind"] == "mixed" and len(dm.meta["datasets"]) == 2
    other = VelocityDataModule(
        paths=[str(tiny_coarse_dataset), str(tiny_refine_dataset)],
        image_hw=HW,
        cache_dir=str(tmp_path / "cache"),
        val_fraction=0.25,
        seed=1,
    )
    np.testing.assert_array_equal(other.val_indices, dm.val_indices)


def test_frame_split_is_seeded_80_20(tiny_coarse_dataset, tmp_path):
    kw = dict(paths=[str(tiny_coarse_dataset)], image_hw=HW, cache_dir=str(tmp_path / "c"), split="frame")
    a, b, c = (VelocityDataModule(**kw, seed=s) for s in (0, 0, 1))
    n = a.meta["n_frames"]
    assert set(a.train_indices).isdisjoint(a.val_indices)
    assert len(a.val_indices) == round(0.2 * n) and len(a.train_indices) + len(a.val_indices) == n
    np.testing.assert_array_equal(a.val_indices, b.val_indices)
    assert not np.array_equal(a.val_indices, c.val_indices)
    # a frame shuffle puts frames of every trajectory in both subsets
    assert set(a.groups[a.val_indices]) == set(a.groups[a.train_indices])


def test_cache_is_built_once_then_never_decodes(tiny_refine_dataset, tmp_path, counted_decodes):
    kw = dict(paths=[str(tiny_refine_dataset)], image_hw=HW, cache_dir=str(tmp_path / "cache"))
    first = VelocityDataModule(**kw)
    first.setup("fit")
    n = first.meta["n_frames"]
    assert counted_decodes["n"] == n
    files = list((tmp_path / "cache").iterdir())
    assert [f.name for f in files] == [f"{first.dataset_hash}_{HW[0]}x{HW[1]}.npy"]
    counted_decodes["n"] = 0
    second = VelocityDataModule(**kw)
    second.setup("fit")
    seen = sum(len(x) for x, _ in second.train_dataloader()) + sum(len(x) for x, _ in second.val_dataloader())
    assert seen == n and counted_decodes["n"] == 0
    cached = np.load(files[0], mmap_mode="r")
    assert cached.shape == (n, HW[0], HW[1], 3) and cached.dtype == np.uint8


def test_augmentation_only_on_train_split(tiny_refine_dataset, tmp_path):
    kw = dict(paths=[str(tiny_refine_dataset)], image_hw=HW, cache_dir=str(tmp_path / "cache"))
    plain = VelocityDataModule(**kw)
    aug = VelocityDataModule(**kw, augment={"enabled": True, "brightness": 0.2, "shift_px": 3})
    plain.setup("fit")
    aug.setup("fit")
    torch.manual_seed(0)
    xa, ya = aug.train_set[0]
    xp, yp = plain.train_set[0]
    assert torch.equal(ya, yp)
    assert float((xa - xp).abs().mean()) > 0.005
    assert float(xa.min()) >= 0.0 and float(xa.max()) <= 1.0
    assert torch.equal(aug.val_set[0][0], plain.val_set[0][0])


def test_config_and_dataset_errors_fail_fast(tiny_coarse_dataset, tmp_path):
    with pytest.raises(ConfigError, match="aspect"):
        VelocityDataModule(paths=[str(tiny_coarse_dataset)], image_hw=[240, 240], cache_dir=str(tmp_path)).setup("fit")
    with pytest.raises(ConfigError, match="split"):
        _ = VelocityDataModule(paths=[str(tiny_coarse_dataset)], split="shuffle", cache_dir=str(tmp_path)).meta
    with pytest.raises(ConfigKeyError, match=r"^Key 'batchsize' not in 'DataConfig'"):
        VelocityDataModule(paths=[str(tiny_coarse_dataset)], batchsize=3)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / LABELS_FILE).write_text("")
    with pytest.raises(DatasetError, match=r"labels\.csv"):
        VelocityDataModule(paths=[str(bad)], cache_dir=str(tmp_path)).setup("fit")


def test_colour_jitter_and_blur_augmentations():
    from servonet.data.augment import augment_image
    from servonet.data.config import AugmentConfig

    g = torch.Generator().manual_seed(3)
    flat = torch.full((3, 24, 32), 0.5)
    only = {"brightness": 0.0, "contrast": 0.0, "shift_px": 0, "noise_std": 0.0}
    tinted = augment_image(flat, AugmentConfig(colour_jitter=0.2, **only), g)
    gains = tinted.mean(dim=(1, 2)) / 0.5
    assert torch.all((gains - 1.0).abs() <= 0.2) and float(gains.std()) > 0.01  # one gain per channel
    assert torch.allclose(tinted, tinted[:, :1, :1].expand_as(tinted))  # uniform within a channel
    step = torch.zeros(3, 24, 64)
    step[:, :, 32:] = 1.0
    widths = []
    for _ in range(30):  # sigma uniform in [0, 3] px: 10-90 % edge width 2.563 sigma
        blurred = augment_image(step, AugmentConfig(blur_sigma_px=3.0, **only), g)
        assert torch.allclose(blurred.sum(), step.sum(), rtol=0.01)  # the blur keeps the light
        row = blurred[0, 12].numpy()
        widths.append(np.interp(0.9, row, np.arange(64)) - np.interp(0.1, row, np.arange(64)))
    assert max(widths) <= 2.563 * 3.0 + 0.3 and max(widths) > 2.563 * 2.0 and min(widths) < 2.563 * 1.0
    with pytest.raises(ConfigError, match=r"AugmentConfig.colour_jitter=2.0 is out of range"):
        AugmentConfig(colour_jitter=2.0)
