"""The exported policies an evaluation drives with, each loaded once.

The root ``policy`` (``policy.coarse``, ``policy.refine``) serves every network baseline that
has no ``policy`` of its own; a baseline with its own (e.g. an offset-head pair beside the
direction pair, issue 12) drives with those. A slot is named by its role (``coarse``) for
the root's, by ``<baseline label>.<role>`` for a baseline's own.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from servonet.errors import ConfigError
from servonet.evaluation.baselines import BaselineConfig

__all__ = ["ROLES_OF_KIND", "PolicySlots"]

ROLES_OF_KIND = {"two_network": ("coarse", "refine"), "coarse_only": ("coarse",), "ibvs": ()}


class PolicySlots:
    """Loads exported policies once, on first use, for the root and for baselines with their own.

    Args:
        root: the root ``policy`` node (``coarse``, ``refine``: folders or ``models:/`` URIs).
        baselines: label -> (config key under ``baselines``, baseline); a role a baseline's
            ``policy`` sets is its own slot, a role it leaves null the root's.
        ort_threads: onnxruntime threads per policy.
        tracking_uri: where ``models:/`` URIs resolve.
        cache_dir: where registry models are downloaded.
    """

    def __init__(
        self,
        root: Mapping[str, Any],
        baselines: Mapping[str, tuple[str, BaselineConfig]],
        ort_threads: int,
        tracking_uri: str,
        cache_dir: Path,
    ):
        # slot -> (where it is set, path): the root's roles, then every role a baseline sets itself
        self._where: dict[str, tuple[str, Any]] = {r: (f"policy.{r}", root.get(r)) for r in ("coarse", "refine")}
        self._own: dict[tuple[str, str], str] = {}  # (baseline label, role) -> its own slot
        for label, (name, b) in baselines.items():
            for role in ("coarse", "refine"):
                path = getattr(b.policy, role)
                if path:
                    slot = f"{label}.{role}"
                    self._own[(label, role)] = slot
                    self._where[slot] = (f"baselines.{name}.policy.{role}", path)
        self.ort_threads = ort_threads
        self.tracking_uri, self.cache_dir = tracking_uri, cache_dir
        self._loaded: dict[str, Any] = {}

    def slot(self, role: str, label: str | None = None) -> str:
        """The slot's name: ``<label>.<role>`` where baseline ``label`` sets that role, else ``role`` (the root's)."""
        return self._own.get((label or "", role), role)

    def source(self, role: str, label: str | None = None) -> str:
        """Where the slot of ``role`` for baseline ``label`` is set and its path, e.g. ``policy.coarse=DIR``."""
        key, path = self._where[self.slot(role, label)]
        return f"{key}={path}"

    def get(self, role: str, label: str | None = None) -> Any:
        """The ``role`` policy of baseline ``label`` (its own, else the root's), loaded and role-checked.

        Raises:
            ConfigError: the slot is not set, or its policy.json has another role.
        """
        slot = self.slot(role, label)
        if slot not in self._loaded:
            key, path = self._where[slot]
            if not path:
                raise ConfigError(f"{key} is not set; give {key}=DIR (an exported policy folder)")
            from servonet.deploy import Policy

            policy = Policy.load(
                str(path), threads=self.ort_threads, tracking_uri=self.tracking_uri, cache_dir=self.cache_dir
            )
            if policy.role != role:
                raise ConfigError(f"{key}={path} is a {policy.role} policy (policy.json role); pass the {role} policy")
            self._loaded[slot] = policy
        return self._loaded[slot]

    def predictors(self, label: str, kind: str) -> dict[str, Any]:
        """``{role: policy}`` that baseline ``label`` of ``kind`` drives with (empty for ``ibvs``)."""
        return {role: self.get(role, label) for role in ROLES_OF_KIND[kind]}

    def sources(self) -> dict[str, str | None]:
        """Slot -> the configured path of every slot (loaded or not), for the run record."""
        return {slot: (str(path) if path else None) for slot, (_, path) in self._where.items()}

    def info(self) -> dict[str, dict]:
        """Slot -> what was loaded.

        Each: ``source``, the resolved registry version (``registered``) and the measured presence gate
        (``presence_threshold``, and the blank-frame norm its release never goes under, ``presence_blank_max``).
        """
        return {
            slot: {
                "source": str(self._where[slot][1]),
                "registered": p.registered and p.registered.as_dict(),
                "presence_threshold": p.presence_threshold,
                "presence_blank_max": p.presence_blank_max,
            }
            for slot, p in self._loaded.items()
        }
