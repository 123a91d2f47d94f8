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
    from servonet import paths

    paths.register(cs)
    from servonet.sim import config as sim_config

    sim_config.register(cs)
    from servonet.data import config as data_config

    data_config.register(cs)
    from servonet.training import config as train_config

    train_config.register(cs)
    from servonet.evaluation import config as eval_config

    eval_config.register(cs)
    from servonet.hardware import config as hardware_config
    from servonet.twin import config as twin_config

    hardware_config.register(cs)
    twin_config.register(cs)
    from servonet.apps import config as apps_config
    from servonet.control import config as control_config
    from servonet.deploy import config as deploy_config

    control_config.register(cs)
    deploy_config.register(cs)
    apps_config.register(cs)
    from servonet.workspace import config as workspace_config

    workspace_config.register(cs)
    _registered = True
    return cs
