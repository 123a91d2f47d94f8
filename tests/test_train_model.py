"""VelocityCNN / VelocityRegressor / train() on a synthetic DataModule with the data batch contract."""

from __future__ import annotations

import json
from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from torch.utils.data import DataLoader, TensorDataset

from servonet.conf import CONF_DIR
from servonet.errors import ConfigError
from servonet.heads import split_model
from servonet.models import VelocityCNN, VelocityRegressor, linear_direction_angle_deg
from servonet.schemas import register_all
from servonet.training import train

# no MLflow, no progress bar: these tests are about the network and the loop
QUIET = [
    "~logger",
    "~callbacks.progress_bar",
    "trainer.enable_model_summary=false",
    "plots.enabled=false",
    "torch_threads=1",
]


def synthetic_batches(n: int, hw: tuple[int, int], seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(n,3,H,W) images in [0,1] with one bright blob; labels whose linear part points at it."""
    g = torch.Generator().manual_seed(seed)
    pos = torch.rand(n, 2, generator=g) * 0.8 + 0.1
    yy, xx = torch.meshgrid(torch.linspace(0, 1, hw[0]), torch.linspace(0, 1, hw[1]), indexing="ij")
    blob = torch.exp(-((yy - pos[:, :1, None]) ** 2 + (xx - pos[:, 1:, None]) ** 2) / 0.01)
    images = torch.stack([blob, 0.5 * blob, 0.2 + 0.0 * blob], 1)
    lin = torch.stack([pos[:, 0] - 0.5, pos[:, 1] - 0.5, torch.full((n,), -0.6)], 1)
    labels = torch.cat([lin / lin.norm(dim=1, keepdim=True), torch.zeros(n, 3)], 1)
    return images.float(), labels.float()


class SyntheticDataModule(L.LightningDataModule):
    """Same contract as servonet.data.VelocityDataModule: (B,3,H,W) float [0,1], (B,6); meta, dataset_hash."""

    def __init__(self, n: int = 64, hw: tuple[int, int] = (32, 32), batch_size: int = 8):
        super().__init__()
        self.meta = {"kind": "synthetic"}
        self.dataset_hash = "synthetic"
        x, y = synthetic_batches(n, hw, seed=123)
        k = n * 3 // 4
        self.train_set, self.val_set = TensorDataset(x[:k], y[:k]), TensorDataset(x[k:], y[k:])
        self.batch_size = batch_size

    def train_dataloader(self) -> DataLoader:
        return DataLoader(self.train_set, batch_size=self.batch_size, shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.val_set, batch_size=self.batch_size)


class PerturbLastEpoch(L.Callback):
    """Test saboteur: wrecks the weights during the final epoch so its val_loss is the worst."""

    def on_train_epoch_start(self, trainer, pl_module):
        if trainer.current_epoch == trainer.max_epochs - 1:
            with torch.no_grad():
                for p in pl_module.parameters():
                    p.add_(torch.randn_like(p) * 0.5)


def cfg_for(tmp_path: Path, *overrides: str):
    register_all()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=[*QUIET, f"out_dir={tmp_path}", *overrides])


def test_cnn_shapes_and_head_layout():
    net = VelocityCNN([4, 8, 8], 5, 16, 0.2, (40, 56))
    out = net(torch.rand(3, 3, 40, 56))
    assert out.shape == (3, 6) and out.dtype == torch.float32
    assert net.head[1].in_features == (40 // 8) * (56 // 8) * 8  # floor per pool, as Keras "valid" pooling
    assert [m.kernel_size for m in net.features if isinstance(m, torch.nn.Conv2d)] == [(5, 5)] * 3
    assert sum(isinstance(m, torch.nn.MaxPool2d) for m in net.features) == 3
    with pytest.raises(ConfigError, match="image_hw"):
        VelocityCNN([4] * 6, 3, 16, 0.0, (32, 32))  # 6 pools need >= 64 px
    with pytest.raises(ConfigError, match="dropout"):
        VelocityCNN([4], 3, 16, 1.0, (32, 32))


def test_linear_direction_angle():
    label = torch.tensor([[0.0, 0, -1, 0, 0, 0], [1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]])
    pred = torch.tensor([[0.0, 1, -1, 9, 9, 9], [-2, 0, 0, 0, 0, 0], [1, 1, 1, 0, 0, 0]])
    np.testing.assert_allclose(linear_direction_angle_deg(pred, label).numpy(), [45.0, 180.0], atol=1e-4)


@pytest.mark.parametrize("model", ["coarse", "refine", "small"])
def test_fast_dev_run_each_model(tmp_path, model):
    cfg = cfg_for(tmp_path, f"model={model}", "data.image_hw=[64,64]", "trainer.fast_dev_run=true")
    dm = SyntheticDataModule(n=8, hw=(64, 64), batch_size=2)
    loss = train(cfg, datamodule=dm)
    assert np.isfinite(loss) and loss > 0


@pytest.mark.slow  # two trainings
def test_seeded_reruns_give_the_same_val_loss(tmp_path):
    args = ["model=small", "data.image_hw=[32,32]", "trainer.max_epochs=2"]
    a = train(cfg_for(tmp_path / "a", *args, "seed=7"), datamodule=SyntheticDataModule())
    b = train(cfg_for(tmp_path / "b", *args, "seed=7"), datamodule=SyntheticDataModule())
    c = train(cfg_for(tmp_path / "c", *args, "seed=8"), datamodule=SyntheticDataModule())
    assert a == b
    assert abs(a - c) > 1e-6  # the seed does reach the initial weights


@pytest.mark.slow  # a training
def test_best_weights_are_restored_and_checkpoint_is_weights_only(tmp_path):
    cfg = cfg_for(
        tmp_path,
        "model=small",
        "data.image_hw=[32,32]",
        "trainer.max_epochs=4",
        "+callbacks.saboteur._target_=test_train_model.PerturbLastEpoch",
    )
    best = train(cfg, datamodule=SyntheticDataModule())
    record = json.loads((tmp_path / "metrics.json").read_text())
    (ckpt_file,) = (tmp_path / "checkpoints").glob("best-*.ckpt")
    ckpt = torch.load(ckpt_file, map_location="cpu", weights_only=True)
    assert ckpt["epoch"] < 3  # the wrecked last epoch is not the best
    # the returned model is the best one: its val metrics are the checkpoint's, not the last epoch's
    assert record["val"]["val_loss"] == pytest.approx(best, rel=1e-5)
    assert record["best_checkpoint"] == str(ckpt_file)
    hp = ckpt["hyper_parameters"]
    assert hp == {"model": dict(cfg.model), "input_hw": [32, 32], "optim": dict(cfg.optim)}
    net = VelocityCNN(**split_model(hp["model"])[0], input_hw=hp["input_hw"]).eval()
    net.load_state_dict({k[len("net.") :]: v for k, v in ckpt["state_dict"].items() if k.startswith("net.")})
    module = VelocityRegressor.load_from_checkpoint(ckpt_file, map_location="cpu").eval()
    x = torch.rand(2, 3, 32, 32)
    torch.testing.assert_close(net(x), module(x))


@pytest.mark.slow  # two trainings
def test_resume_from_checkpoint_continues_the_epochs(tmp_path):
    first = cfg_for(tmp_path / "first", "model=small", "data.image_hw=[32,32]", "trainer.max_epochs=1")
    train(first, datamodule=SyntheticDataModule())
    (ckpt_file,) = (tmp_path / "first" / "checkpoints").glob("best-*.ckpt")
    resumed = cfg_for(
        tmp_path / "second", "model=small", "data.image_hw=[32,32]", "trainer.max_epochs=2", f"ckpt_path={ckpt_file}"
    )
    train(resumed, datamodule=SyntheticDataModule())
    r1 = json.loads((tmp_path / "first" / "metrics.json").read_text())
    r2 = json.loads((tmp_path / "second" / "metrics.json").read_text())
    assert r1["epochs_run"] == 1 and r2["epochs_run"] == 2
    assert r2["global_step"] == 2 * r1["global_step"]  # one more epoch on top of the restored step count
    with pytest.raises(ConfigError, match="ckpt_path"):
        train(cfg_for(tmp_path / "x", "model=small", "ckpt_path=/nonexistent.ckpt"), datamodule=SyntheticDataModule())
