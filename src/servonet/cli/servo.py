"""``servonet-servo``: one closed-loop run with exported policies (Hydra app over ``conf/servo.yaml``).

Examples::

    servonet-servo policy.coarse=runs/policies/coarse policy.refine=runs/policies/refine die=[232,6,0]
    servonet-servo policy.coarse=models:/servonet-coarse@champion start=[255,0,300,0,90,0] dls=false
    servonet-servo policy.coarse=... events=push force_sensor=sim
"""

from omegaconf import DictConfig

from servonet.cli.app import hydra_app


@hydra_app("servo")
def main(cfg: DictConfig) -> None:
    """Runs the episode, writes the record into ``cfg.out`` and prints the summary."""
    from servonet.apps.servo import servo

    servo(cfg)


if __name__ == "__main__":
    main()
