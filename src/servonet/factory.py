"""The contract between :func:`servonet.rig.open_rig` and the device factories.

A factory builds one device from its config node: ``factory(node, ctx)``.
:class:`RigContext` is what the factories of one rig share: the whole config,
the exit stack that closes every device, and (in simulation) the one world and
clock every simulated device lives in. The factories live with their devices
(:mod:`servonet.sim.factories`, :mod:`servonet.hardware.factories`); the table
of kinds lives in :mod:`servonet.rig`.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig

from servonet.devices import Camera

__all__ = ["Factory", "RigContext", "config_node"]

Factory = Callable[[Any, "RigContext"], Any]
"""``factory(node, ctx) -> device``: builds one device and registers its ``close`` on ``ctx.stack``."""


def config_node(cfg: Any, key: str) -> Any:
    """``cfg[key]`` of a dict, DictConfig or dataclass config; None when absent."""
    return cfg.get(key) if isinstance(cfg, (dict, DictConfig)) else getattr(cfg, key, None)


@dataclass
class RigContext:
    """What factories share while a rig is opened.

    Attributes:
        cfg: the whole config (nodes robot, camera, force_sensor, world).
        stack: closes devices in reverse order when the rig closes.
        world, clock: the shared simulated world and clock (None without sim devices).
        make_prompt: set by real robots: builds the operator prompt from the rig's camera.
    """

    cfg: Any
    stack: ExitStack
    world: Any = None
    clock: Any = None
    make_prompt: Callable[[Camera], Callable[[str], Any]] | None = None
