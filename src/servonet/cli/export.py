"""``servonet-export``: checkpoint -> policy folder with parity check (Hydra app over ``conf/export.yaml``).

Examples::

    servonet-export checkpoint=runs/hydra/train/.../checkpoints/best-....ckpt out=runs/policies/coarse
    servonet-export checkpoint=... out=runs/policies/refine role=refine register=true registry.alias=champion
"""

from pathlib import Path

import hydra
from omegaconf import DictConfig

from servonet.conf import CONFIG_PATH
from servonet.schemas import register_all

register_all()


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="export")
def main(cfg: DictConfig) -> None:
    """Exports, checks parity, optionally registers; prints where the policy is."""
    from servonet.deploy.export import export_policy
    from servonet.deploy.registry import register_policy

    meta = export_policy(
        cfg.checkpoint,
        cfg.out,
        role=cfg.role,
        run_id=cfg.run_id,
        dataset=cfg.parity.dataset,
        frames=cfg.parity.frames,
        tolerance=cfg.parity.tolerance,
        opset=cfg.opset,
        threads=cfg.threads,
    )
    print(f"policy ({meta['role']}, input {meta['input_hw']}) written to {cfg.out}")
    if cfg.register:
        reg = register_policy(
            Path(cfg.out),
            meta["role"],
            cfg.registry.alias,
            cfg.registry.tracking_uri,
            cfg.registry.experiment,
            meta["training"]["run_id"],
        )
        print(f"registered {reg['name']} version {reg['version']} as {reg['uri']}")


if __name__ == "__main__":
    main()
