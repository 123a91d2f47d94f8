"""Coarse/refine network choice by TCP height, with hysteresis (thesis §6.2)."""

from __future__ import annotations

from servonet.control.config import SwitchingConfig

__all__ = ["NetworkSwitch", "COARSE", "REFINE"]

COARSE = "coarse"
REFINE = "refine"


class NetworkSwitch:
    """Refine once z <= h; coarse again only once z > h + hysteresis.

    Args:
        cfg: threshold h and hysteresis band, mm.
    """

    def __init__(self, cfg: SwitchingConfig):
        self.cfg = cfg
        self.current: str | None = None

    def reset(self) -> None:
        """Forgets the last choice (the next call decides from z alone)."""
        self.current = None

    def select(self, z_mm: float) -> str:
        """The network role for this tick's TCP z (mm): ``"coarse"`` or ``"refine"``."""
        h = self.cfg.refine_below_mm
        if self.current is None:
            self.current = REFINE if z_mm <= h else COARSE
        elif self.current == COARSE and z_mm <= h:
            self.current = REFINE
        elif self.current == REFINE and z_mm > h + self.cfg.hysteresis_mm:
            self.current = COARSE
        return self.current
