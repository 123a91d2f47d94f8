"""Command-line apps (Hydra): ``servonet-render``, ``-collect``, ``-data``, ``-train``,
``-export``, ``-servo``, ``-evaluate``, ``-twin``; each module has a ``main()``.

:data:`CONF_DIR` is the repository's ``conf/`` folder every app composes from.
"""

from pathlib import Path

__all__ = ["CONF_DIR"]

CONF_DIR = str(Path(__file__).resolve().parents[3] / "conf")
