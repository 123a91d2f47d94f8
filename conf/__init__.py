"""servonet's Hydra configs, shipped as the package ``servonet.conf``.

``pyproject.toml`` maps the package ``servonet.conf`` to this folder, so an
editable install reads the repository's ``conf/`` and a wheel carries its own
copy; nothing looks for the repository around the code.

Attributes:
    CONFIG_PATH: ``config_path`` of every Hydra app (``pkg://servonet.conf``).
    CONF_DIR: the folder itself (``initialize_config_dir`` in tests and
        scripts, files named relative to it such as the Bota driver JSON).
"""

from pathlib import Path

__all__ = ["CONFIG_PATH", "CONF_DIR"]

CONFIG_PATH = f"pkg://{__name__}"
CONF_DIR = Path(__file__).resolve().parent
