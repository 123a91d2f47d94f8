"""Registers every typed config schema with Hydra's ConfigStore.

Each subpackage keeps its dataclass schemas in its own ``config.py`` with a
``register(cs)`` function; CLI apps call :func:`register_all` before composing,
so a mistyped key fails at composition time with Hydra's own message.
"""

from hydra.core.config_store import ConfigStore

__all__ = ["register_all"]

_registered = False


def register_all() -> ConfigStore:
    """Stores all schemas once; returns the ConfigStore."""
    global _registered
    cs = ConfigStore.instance()
    if _registered:
        return cs
    from servonet.sim import config as sim_config

    sim_config.register(cs)
    _registered = True
    return cs
