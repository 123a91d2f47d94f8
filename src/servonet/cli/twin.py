"""``servonet-twin``: the simulated Meca500 behind its TCP protocol, in real time.

    servonet-twin port=10000
    servonet-twin port=10100 firmware_version=8.4.4 mjpeg_port=null duration_s=60

Serves until Ctrl-C / SIGTERM (or ``duration_s``). Prints one ``servonet-twin ready:``
line with the control address and the endoscope URL once everything listens.
"""

from __future__ import annotations

import logging
import signal
import threading

from omegaconf import DictConfig

from servonet.cli.app import hydra_app
from servonet.twin.runner import open_twin

__all__ = ["main", "serve"]

log = logging.getLogger(__name__)


def serve(cfg: DictConfig, stop: threading.Event) -> None:
    """Runs the twin until ``stop`` is set or ``cfg.duration_s`` passes."""
    with open_twin(cfg) as twin:
        print(
            f"servonet-twin ready: control {twin.address}"
            f"{f' monitor {twin.server.host}:{twin.server.monitor_port}' if twin.server.monitor_port else ''}"
            f"{f' endoscope {twin.stream_url}' if twin.stream_url else ''}",
            flush=True,
        )
        stop.wait(cfg.duration_s)


@hydra_app("twin")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``servonet-twin``."""
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    serve(cfg, stop)


if __name__ == "__main__":
    main()
