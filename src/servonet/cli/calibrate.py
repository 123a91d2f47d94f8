"""``servonet-calibrate``: the endoscope-mount calibration (Hydra app over ``conf/calibrate.yaml``).

Run after every (re)mount of the endoscope; servo with the file it writes::

    servonet-calibrate policy=runs/policies/refine out=runs/calibration/mount.json
    servonet-calibrate robot=meca500 camera=usb ~world policy=... out=...      # the real arm
    servonet-servo ... control.mount_correction=runs/calibration/mount.json
"""

from omegaconf import DictConfig

from servonet.cli.app import hydra_app


@hydra_app("calibrate")
def main(cfg: DictConfig) -> None:
    """Calibrates, writes ``cfg.out`` and prints the correction."""
    from servonet.apps.calibrate import calibrate

    calibrate(cfg)


if __name__ == "__main__":
    main()
