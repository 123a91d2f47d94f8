"""Coarse/refine network choice by TCP height, with hysteresis (thesis §6.2), and the rise after a push."""

from __future__ import annotations

from dataclasses import dataclass

from servonet.devices import TCP_SPEED_LIMIT_MM_S
from servonet.validation import check_range

__all__ = ["NetworkSwitch", "SwitchingConfig", "COARSE", "REFINE", "RISE"]

COARSE = "coarse"
REFINE = "refine"
RISE = "rise"  # no network: straight up after a push (SwitchingConfig.rise_after_push_to_mm)


@dataclass
class SwitchingConfig:
    """Coarse/refine choice by TCP z (thesis §6.2) with a hysteresis band.

    Attributes:
        refine_below_mm: h; refine takes over once z <= h, mm.
        hysteresis_mm: coarse comes back only once z > h + hysteresis, mm.
        rise_after_push_to_mm: after a push (admittance) that ends at z <= h, the TCP rises
            straight up to this z, mm (> h + hysteresis), before the coarse net drives again: a
            push carries the arm tens of mm aside, out of the refine net's data (~±10 mm) and,
            that low, out of the coarse net's view. Null: the networks resume where the push
            left the arm (the thesis, whose slow approach is still high when pushed). Ours.
        rise_speed_mm_s: the rise's speed, mm/s.
    """

    refine_below_mm: float = 40.0
    hysteresis_mm: float = 5.0
    rise_after_push_to_mm: float | None = None
    rise_speed_mm_s: float = 30.0

    def __post_init__(self) -> None:
        check_range(self, "refine_below_mm")
        check_range(self, "hysteresis_mm", 0.0)
        check_range(self, "rise_speed_mm_s", 0.0, TCP_SPEED_LIMIT_MM_S, lo_open=True)
        top = self.refine_below_mm + self.hysteresis_mm
        check_range(self, "rise_after_push_to_mm", top, lo_open=True, allow_none=True)


class NetworkSwitch:
    """Refine once z <= h; coarse again only once z > h + hysteresis; after a push, maybe a rise first.

    Args:
        cfg: threshold h and hysteresis band, mm.
    """

    def __init__(self, cfg: SwitchingConfig):
        self.cfg = cfg
        self.current: str | None = None

    def reset(self) -> None:
        """Forgets the last choice (the next call decides from z alone)."""
        self.current = None

    def pushed(self, z_mm: float) -> None:
        """A push has just ended with the TCP at ``z_mm``: in the refine range, rise first (if set)."""
        if self.cfg.rise_after_push_to_mm is not None and z_mm <= self.cfg.refine_below_mm:
            self.current = RISE

    def select(self, z_mm: float) -> str:
        """The role for this tick's TCP z (mm): ``"coarse"``, ``"refine"`` or ``"rise"`` (after :meth:`pushed`)."""
        h = self.cfg.refine_below_mm
        if self.current == RISE:
            if z_mm < float(self.cfg.rise_after_push_to_mm or 0.0):
                return RISE
            self.current = COARSE  # above h + hysteresis (checked in the config)
        if self.current is None:
            self.current = REFINE if z_mm <= h else COARSE
        elif self.current == COARSE and z_mm <= h:
            self.current = REFINE
        elif self.current == REFINE and z_mm > h + self.cfg.hysteresis_mm:
            self.current = COARSE
        return self.current
