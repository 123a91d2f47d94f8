"""``servonet-export``: checkpoint -> policy folder with parity check (Hydra app over ``conf/export.yaml``).

Examples::

    servonet-export checkpoint=runs/hydra/train/.../checkpoints/best-....ckpt out=runs/policies/coarse
    servonet-export checkpoint=... out=runs/policies/refine role=refine register=true registry.alias=champion
"""

from pathlib import Path

from omegaconf import DictConfig

from servonet.cli.app import hydra_app


@hydra_app("export")
def main(cfg: DictConfig) -> None:
    """Exports, checks parity, optionally registers; prints where the policy is."""
    from servonet.config_utils import as_schema
    from servonet.deploy.config import PresenceConfig
    from servonet.deploy.export import export_policy
    from servonet.deploy.registry import log_policy, register_policy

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
        presence=as_schema(cfg.presence, PresenceConfig),
    )
    print(f"policy ({meta['role']}, input {meta['input_hw']}) written to {cfg.out}")
    reg = cfg.registry
    if cfg.register:
        info = register_policy(
            Path(cfg.out), meta["role"], reg.alias, reg.tracking_uri, reg.experiment, meta["training"]["run_id"]
        )
        print(
            f"registered {info['name']} version {info['version']} as {info['alias_uri']} "
            f"(MLflow model {info['model_id']} of run {info['run_id']}, store {reg.tracking_uri})"
        )
    elif cfg.log_model:
        model_id, run_id = log_policy(Path(cfg.out), reg.tracking_uri, reg.experiment, meta["training"]["run_id"])
        print(f"logged as MLflow model models:/{model_id} of run {run_id} (store {reg.tracking_uri})")


if __name__ == "__main__":
    main()
