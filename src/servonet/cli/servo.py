"""``servonet-servo``: one closed-loop run with exported policies (Hydra app over ``conf/servo.yaml``).

Examples::

    servonet-servo policy.coarse=runs/policies/coarse policy.refine=runs/policies/refine die=[232,6,0]
    servonet-servo policy.coarse=models:/servonet-coarse@champion start=[255,0,300,0,90,0] dls=false
    servonet-servo policy.coarse=... events=push force_sensor=sim
"""

import sys

from omegaconf import DictConfig

from servonet.cli.app import hydra_app


@hydra_app("servo")
def main(cfg: DictConfig) -> None:
    """Runs the episode, writes the record into ``cfg.out``, prints the summary; exits 3 unless it reached the die."""
    from servonet.apps.servo import exit_code, servo

    code = exit_code(servo(cfg).summary)
    if code:
        sys.exit(code)


if __name__ == "__main__":
    main()
