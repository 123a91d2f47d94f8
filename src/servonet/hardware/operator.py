"""The operator's part of a real rig: placing and removing the die by hand.

:class:`OperatorPrompt` is the real rig's ``Rig.prompt``: it saves the live
endoscope view to a PNG (so the operator can check the die is in view), prints
the request with the file's path and waits for Enter on stdin, or only logs the
request when confirmation is off or stdin is closed (unattended runs against the
protocol twin, where the twin's own ``die=`` placed the die).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import imageio.v3 as iio

from servonet.devices import Camera

__all__ = ["OperatorPrompt"]

log = logging.getLogger(__name__)


class OperatorPrompt:
    """Callable ``prompt(message)`` for real rigs.

    Args:
        camera: the live camera (its newest frame is saved before asking).
        snapshot_dir: folder of the saved views (created on demand).
        confirm: wait for Enter on stdin (True) or only log (False).
        read_line: how to wait for the operator (the builtin ``input`` by default).
    """

    def __init__(self, camera: Camera, snapshot_dir: str, confirm: bool, read_line: Callable[[str], str] | None = None):
        self._camera = camera
        self._dir = Path(snapshot_dir)
        self._confirm = confirm
        self._read_line = read_line
        self._count = 0

    def __call__(self, message: str) -> str:
        """Saves the live view, shows ``message`` and waits (if confirming); returns the PNG path."""
        self._dir.mkdir(parents=True, exist_ok=True)
        path = self._dir / f"live_view_{time.strftime('%Y%m%d-%H%M%S')}_{self._count:03d}.png"
        self._count += 1
        iio.imwrite(path, self._camera.read().image)
        text = f"{message} [live view saved to {path}]"
        if self._confirm:
            try:
                (self._read_line or input)(text + " ")
            except EOFError:  # no operator on stdin (closed / /dev/null): nobody to wait for
                log.warning("operator request, stdin closed so not waiting: %s", text)
        else:
            log.warning("operator request (robot.confirm_target_placement=false, not waiting): %s", text)
        return str(path)
