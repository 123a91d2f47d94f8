"""``servonet-servo``: one closed-loop run with exported policies (Hydra app over ``conf/servo.yaml``).

Examples::

    servonet-servo policy.coarse=runs/policies/coarse policy.refine=runs/policies/refine die=[232,6,0]
    servonet-servo policy.coarse=models:/servonet-coarse@champion start=[255,0,300,0,90,0] dls=false
    servonet-servo policy.coarse=... events=push force_sensor=sim
"""

import sys

import hydra
from omegaconf import DictConfig

from servonet.conf import CONFIG_PATH
from servonet.schemas import register_all

register_all()


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="servo")
def main(cfg: DictConfig) -> None:
    """Runs the episode, writes the record into ``cfg.out``, prints the summary; exits 3 unless it reached the die."""
    from servonet.apps.servo import exit_code, servo

    code = exit_code(servo(cfg).summary)
    if code:
        sys.exit(code)


if __name__ == "__main__":
    main()
