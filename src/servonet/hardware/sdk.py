"""The error for a missing vendor SDK, saying how to install it.

mecademicpy and bota-driver are the optional ``servonet[hardware]`` extra: the
simulated world, the twin and the data tools work without them. The adapters
import their SDK at the top and turn an ImportError into this error::

    try:
        import bota_driver as bd
    except ImportError as exc:
        raise missing_sdk("bota-driver", "force_sensor=bota") from exc
"""

from __future__ import annotations

from servonet.errors import HardwareError

__all__ = ["HARDWARE_EXTRA", "missing_sdk"]

HARDWARE_EXTRA = "pip install 'servonet[hardware]'  (in a clone: pip install -e '.[hardware]')"


def missing_sdk(distribution: str, used_by: str) -> HardwareError:
    """The error to raise when a vendor SDK cannot be imported.

    Args:
        distribution: the PyPI package that provides it (e.g. ``mecademicpy``).
        used_by: what needs it, as the user selects it (e.g. ``robot=meca500``).
    """
    return HardwareError(f"{used_by} needs {distribution}, which is not installed; install the extra: {HARDWARE_EXTRA}")
